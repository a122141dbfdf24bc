"""`inhand track --output F.mcap` read by independent readers: the Python `rosbags` (0.11.9)
and `mcap` + `mcap-ros2-support` packages.

A short `inhand simulate --record` run is tracked; the ROS file must be a conforming ros2-profile
bag (cdr / ros2msg channels with `offered_qos_profiles`, the `rosbag2` metadata record) that
both readers open and decode whole, with the message definitions the file carries; its
`/inhand/pose` must equal `/inhand/estimate` and the JSON lines' pose, and its covariance the
JSON lines' `covariance` through the documented mapping (`inhand::io::scene::ros_covariance`:
`J Σ Jᵀ`, `J = diag(R, R)`, `R` the rotation of the JSON line's `mean`). The Foxglove scene
beside it (`F.scene.mcap`) must hold JSON channels with JSON schemas only.

Needs the release binary (`cargo build --release`; `INHAND_BIN` overrides its path) and
`pip install rosbags==0.11.9 mcap mcap-ros2-support pytest numpy pyyaml`.
"""

import json
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.highlevel import AnyReader

ROOT = Path(__file__).resolve().parents[2]
BIN = Path(os.environ.get("INHAND_BIN", ROOT / "target" / "release" / "inhand"))
ROS_TOPICS = {
    "/inhand/pose": "geometry_msgs/msg/PoseWithCovarianceStamped",
    "/inhand/estimate": "geometry_msgs/msg/PoseStamped",
    "/inhand/particle_cloud": "geometry_msgs/msg/PoseArray",
    "/tf": "tf2_msgs/msg/TFMessage",
}
SCENE_SCHEMAS = {
    "/inhand/scene": "foxglove.SceneUpdate",
    "/inhand/transforms": "foxglove.FrameTransforms",
    "/inhand/particles": "foxglove.PointCloud",
}
PARTICLES = 40


def run(args, cwd):
    done = subprocess.run([str(BIN), *args], cwd=cwd, capture_output=True, text=True)
    assert done.returncode == 0, f"inhand {' '.join(args)}:\n{done.stderr}"
    return done


@pytest.fixture(scope="module")
def output(tmp_path_factory):
    """A 2 s simulated recording tracked into out.mcap, out.scene.mcap and est.jsonl."""
    assert BIN.exists(), f"{BIN} is missing: run `cargo build --release` first"
    d = tmp_path_factory.mktemp("ros_output")
    run(["simulate", "--runs", "1", "--seconds", "2", "--particles", "30",
         "--record", "run.mcap"], d)
    run(["track", "--hand", str(ROOT / "assets/hands/inhand_hand/inhand_hand.urdf"),
         "--object", str(ROOT / "assets/objects/bottle.obj"), "--input", "run.mcap",
         "--config", "run.tracker.json", "--particles", str(PARTICLES), "--sensors", "skin",
         "--rate", "0", "--tactile-prefix", "/tactile", "--world-frame", "world",
         "--output", "est.jsonl", "--output", "out.mcap"], d)
    lines = [json.loads(l) for l in (d / "est.jsonl").read_text().splitlines()]
    assert len(lines) == 41
    return d, lines


def rotation(q):
    """The rotation matrix of a quaternion [x, y, z, w]."""
    x, y, z, w = np.asarray(q, dtype=float) / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def ros_covariance(line):
    """The documented mapping of a JSON line's covariance to ROS's world-axis one."""
    r = rotation(line["mean"]["q"])
    j = np.zeros((6, 6))
    j[:3, :3] = r
    j[3:, 3:] = r
    return j @ np.asarray(line["covariance"], dtype=float) @ j.T


def stamp_ns(header):
    return header.stamp.sec * 1_000_000_000 + header.stamp.nanosec


def test_rosbags_opens_and_decodes_every_message(output):
    d, lines = output
    by_stamp = {l["stamp_ns"]: l for l in lines}
    seen = {}
    poses, estimates = {}, {}
    # No typestore given: rosbags builds the types from the definitions the file carries.
    with AnyReader([d / "out.mcap"]) as reader:
        assert {c.topic: c.msgtype for c in reader.connections} == ROS_TOPICS
        for c in reader.connections:
            (qos,) = c.ext.offered_qos_profiles
            assert qos.reliability.name == "RELIABLE" and qos.durability.name == "VOLATILE"
        for connection, log_time, raw in reader.messages():
            msg = reader.deserialize(raw, connection.msgtype)
            seen[connection.topic] = seen.get(connection.topic, 0) + 1
            if connection.topic == "/inhand/pose":
                assert msg.header.frame_id == "world"
                assert stamp_ns(msg.header) == log_time
                poses[log_time] = msg.pose
            elif connection.topic == "/inhand/estimate":
                estimates[log_time] = msg.pose
            elif connection.topic == "/inhand/particle_cloud":
                assert len(msg.poses) == PARTICLES
                for p in msg.poses:
                    q = [p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w]
                    assert abs(np.linalg.norm(q) - 1) < 1e-5
            else:
                t = msg.transforms[0]
                assert (t.header.frame_id, t.child_frame_id) == ("world", "inhand/estimate")
                assert [f.child_frame_id for f in msg.transforms[1:]] == ["inhand/truth"]
                line = by_stamp[log_time]
                got = [t.transform.translation.x, t.transform.translation.y,
                       t.transform.translation.z]
                np.testing.assert_allclose(got, line["pose"]["p"], rtol=0, atol=1e-7)
    assert seen == {topic: len(lines) for topic in ROS_TOPICS}
    assert sorted(poses) == sorted(by_stamp)
    for stamp, with_covariance in poses.items():
        line = by_stamp[stamp]
        pose = with_covariance.pose
        est = estimates[stamp]
        got = [pose.position.x, pose.position.y, pose.position.z, pose.orientation.x,
               pose.orientation.y, pose.orientation.z, pose.orientation.w]
        same = [est.position.x, est.position.y, est.position.z, est.orientation.x,
                est.orientation.y, est.orientation.z, est.orientation.w]
        assert got == same, "/inhand/pose equals /inhand/estimate"
        np.testing.assert_allclose(got, line["pose"]["p"] + line["pose"]["q"], rtol=0,
                                   atol=1e-7)
        cov = np.asarray(with_covariance.covariance).reshape(6, 6)
        want = ros_covariance(line)
        # The JSON numbers are f32 printed shortest: agree to 1e-5 of each entry's scale
        # sqrt(var_a var_b) (small correlations lose relative digits to cancellation).
        scale = np.sqrt(np.outer(np.diag(want), np.diag(want)))
        assert np.all(np.abs(cov - want) <= 1e-5 * scale), (cov - want) / scale
        assert np.allclose(cov, cov.T) and np.all(np.diag(cov) > 0)


def test_mcap_reader_sees_a_conforming_ros2_bag(output):
    d, lines = output
    counts = {}
    with open(d / "out.mcap", "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        assert reader.get_header().profile == "ros2"
        summary = reader.get_summary()
        for channel in summary.channels.values():
            schema = summary.schemas[channel.schema_id]
            assert channel.message_encoding == "cdr"
            assert schema.encoding == "ros2msg"
            assert ROS_TOPICS[channel.topic] == schema.name
            (qos,) = yaml.safe_load(channel.metadata["offered_qos_profiles"])
            assert qos["reliability"] == 1 and qos["durability"] == 2
        # mcap-ros2-support decodes every message with the file's own definitions.
        for _, channel, message, decoded in reader.iter_decoded_messages():
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            if channel.topic == "/inhand/pose":
                assert len(decoded.pose.covariance) == 36
        (record,) = [m for m in reader.iter_metadata() if m.name == "rosbag2"]
    assert counts == {topic: len(lines) for topic in ROS_TOPICS}
    assert record.metadata["ROS_DISTRO"] == "humble"
    info = yaml.safe_load(record.metadata["serialized_metadata"])
    assert info["storage_identifier"] == "mcap"
    assert info["relative_file_paths"] == ["out.mcap"]
    assert info["message_count"] == sum(counts.values())
    assert info["starting_time"]["nanoseconds_since_epoch"] == lines[0]["stamp_ns"]
    assert info["duration"]["nanoseconds"] == lines[-1]["stamp_ns"] - lines[0]["stamp_ns"]
    listed = {t["topic_metadata"]["name"]: (t["topic_metadata"]["type"], t["message_count"])
              for t in info["topics_with_message_count"]}
    assert listed == {topic: (kind, counts[topic]) for topic, kind in ROS_TOPICS.items()}
    for t in info["topics_with_message_count"]:
        (qos,) = yaml.safe_load(t["topic_metadata"]["offered_qos_profiles"])
        assert qos["history"] == 3


def test_the_scene_file_holds_foxglove_json(output):
    d, lines = output
    counts = {}
    with open(d / "out.scene.mcap", "rb") as f:
        reader = make_reader(f)
        assert reader.get_header().profile == ""
        for schema, channel, message in reader.iter_messages():
            assert channel.message_encoding == "json"
            assert schema.encoding == "jsonschema"
            assert SCENE_SCHEMAS[channel.topic] == schema.name
            assert json.loads(schema.data)["type"] == "object"
            value = json.loads(message.data)
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            if channel.topic == "/inhand/transforms":
                frames = {t["child_frame_id"] for t in value["transforms"]}
                assert {"inhand/estimate", "inhand/truth"} <= frames
    assert counts == {"/inhand/scene": 2, "/inhand/transforms": len(lines),
                      "/inhand/particles": len(lines)}
