"""`inhand.Tracker` against `inhand track`: the same estimates on the same recording, the
cloud as numpy arrays, the GIL released during a step."""

import json
import math
import sys
import threading
import time

import numpy as np
import pytest

import inhand
from conftest import BOTTLE, HAND, step_line

# Estimate keys that are inputs echoed back rather than estimates (the recording's truth is
# not an input of `step`).
NOT_ESTIMATES = {"truth"}


def tracker_for(recording, **overrides):
    config = json.loads(recording.config.read_text())
    config.update(overrides)
    return inhand.Tracker.from_files(HAND, BOTTLE, config=config, sensors=recording.sensors)


def test_recording_fed_line_by_line_gives_track_estimates(recording, cli_estimates):
    tracker = inhand.Tracker.from_files(
        HAND, BOTTLE, config=recording.config.read_text(), sensors=recording.sensors
    )
    lines = [json.loads(text) for text in recording.lines()]
    assert len(cli_estimates) == len(lines)
    moved = 0
    for line, want in zip(lines, cli_estimates):
        got = step_line(tracker, line)
        want = {k: v for k, v in want.items() if k not in NOT_ESTIMATES}
        assert set(got) == set(want), (sorted(got), sorted(want))
        # Bit-identical: pose, covariance, flags, every other field.
        assert got == want, f"line {line['t']}: {got} != {want}"
        moved += got["pose"] != cli_estimates[0]["pose"]
    # The comparison is worth something only if the estimates change along the run.
    assert moved > len(lines) // 2
    assert any(e["acquired"] for e in cli_estimates)


def test_joints_as_array_in_joint_names_order_equal_joints_by_name(recording):
    by_name, by_array = tracker_for(recording), tracker_for(recording)
    names = by_array.joint_names
    assert len(names) == len(set(names)) > 0
    for text in recording.lines()[:10]:
        line = json.loads(text)
        a = step_line(by_name, line)
        array = np.array([line["joints"][n] for n in names])
        b = by_array.step(line["t"], array, palm=line.get("palm"), tactile=line.get("tactile"))
        assert a == b


def test_sensor_names_follow_the_sensors_choice():
    hand_only = inhand.Tracker.from_files(HAND, BOTTLE, init=[0, 0, 0.1, 0, 0, 0, 1])
    skin = inhand.Tracker.from_files(HAND, BOTTLE, sensors="skin", init=[0, 0, 0.1, 0, 0, 0, 1])
    assert 0 < len(hand_only.sensor_names) < len(skin.sensor_names)
    assert hand_only.joint_names == skin.joint_names


def test_particles_and_log_weights_are_the_weighed_cloud_row_by_row(recording):
    tracker = tracker_for(recording, particles=300)
    before = tracker.particles()
    assert before.shape == (300, 7) and before.dtype == np.float64
    assert np.array_equal(tracker.log_weights(), np.zeros(300))
    lines = [json.loads(text) for text in recording.lines()]
    for line in lines[:25]:
        estimate = step_line(tracker, line)
    particles, log_weights = tracker.particles(), tracker.log_weights()
    assert particles.shape == (300, 7) and log_weights.shape == (300,)
    assert np.allclose(np.linalg.norm(particles[:, 3:], axis=1), 1.0, atol=1e-5)
    assert np.all(np.isfinite(log_weights)) and np.ptp(log_weights) > 0
    # Aligned: the estimate's weighted mean position and ESS are those of these rows.
    w = np.exp(log_weights - log_weights.max())
    w /= w.sum()
    mean = (w[:, None] * particles[:, :3]).sum(axis=0)
    assert np.allclose(mean, estimate["mean"]["p"], atol=2e-5), (mean, estimate["mean"])
    assert math.isclose(1.0 / (w**2).sum(), estimate["ess"], rel_tol=1e-3)
    # Shuffling the weights against the rows breaks it (the check can fail).
    shuffled = np.roll(w, 1)
    assert not np.allclose((shuffled[:, None] * particles[:, :3]).sum(axis=0), mean, atol=1e-9)
    # Copies: writing into one does not change the tracker.
    particles[:] = 0.0
    log_weights[:] = 0.0
    assert not np.array_equal(tracker.particles(), particles)
    assert not np.array_equal(tracker.log_weights(), log_weights)


def test_a_python_thread_advances_while_step_runs(recording):
    tracker = tracker_for(recording, particles=2000)
    lines = [json.loads(text) for text in recording.lines()]
    step_line(tracker, lines[0])
    count = 0
    running = True

    def spin():
        nonlocal count
        while running:
            count += 1
            time.sleep(0)  # hands the GIL back at once when the main thread wants it

    # No forced switches within the test: the spinning thread can take the GIL from the main
    # thread only where the main thread lets it go. Between the two reads of `count` around
    # a step, that is only inside `step`, if it releases the GIL.
    interval = sys.getswitchinterval()
    sys.setswitchinterval(30.0)
    thread = threading.Thread(target=spin)
    thread.start()
    try:
        time.sleep(0.05)
        advanced = []
        for line in lines[1:6]:
            before = count
            step_line(tracker, line)
            advanced.append(count - before)
    finally:
        running = False
        thread.join()
        sys.setswitchinterval(interval)
    assert all(n > 10 for n in advanced), advanced


def test_simulate_returns_the_cli_json(tmp_path):
    flags = dict(seconds=1, particles=50, runs=1, seed=3)
    got = inhand.simulate(**flags)
    out = __import__("conftest").run_cli(
        "simulate", "--seconds", "1", "--particles", "50", "--runs", "1", "--seed", "3", "--json"
    )
    want = json.loads(out.stdout)
    assert without_timing(got) == without_timing(want)
    assert got["particles"] == 50 and got["seed"] == 3


def test_evaluate_returns_the_cli_json():
    flags = dict(
        hands=[HAND], objects=[BOTTLE], conditions="perfect", runs=1, seconds=1, particles=30
    )
    got = inhand.evaluate(**flags)
    out = __import__("conftest").run_cli(
        "evaluate", "--hands", HAND, "--objects", BOTTLE, "--conditions", "perfect",
        "--runs", "1", "--seconds", "1", "--particles", "30", "--json",
    )
    assert without_timing(got) == without_timing(json.loads(out.stdout))


TIMING_KEYS = {
    "steps_per_second", "real_time_factor", "min_real_time_factor", "wall_seconds",
    "truth_seconds",
}


def without_timing(value):
    """As tests/cpu/unchanged.rs compares: timing fields left out."""
    if isinstance(value, dict):
        return {k: without_timing(v) for k, v in value.items() if k not in TIMING_KEYS}
    if isinstance(value, list):
        return [without_timing(v) for v in value]
    return value
