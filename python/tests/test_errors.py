"""Bad input through the binding: always a ValueError with the CLI's message, never a Rust
panic (PanicException derives from BaseException: `pytest.raises(ValueError)` and the
corpus loop below let it through as a failure)."""

import json
import math
from pathlib import Path

import numpy as np
import pytest

import inhand
from conftest import BOTTLE, HAND, ROOT

INIT = [0.05, 0.0, 0.06, 0.7071068, 0.0, 0.0, 0.7071068]
CORPUS = ROOT / "tests/fuzz_corpus"


def corpus(kind):
    files = sorted(p for p in (CORPUS / kind).rglob("*") if p.is_file())
    assert files, f"no corpus files under {CORPUS / kind}"
    return files


def accepted_or_value_error(call):
    """Runs `call`; True when it worked, False when it raised ValueError (anything else,
    a PanicException included, propagates and fails the test)."""
    try:
        call()
        return True
    except ValueError as error:
        assert str(error), "a refusal says why"
        return False


def test_hostile_urdfs_meshes_and_configs_raise_only_value_errors():
    outcomes = {}
    for path in corpus("urdf"):
        outcomes[path] = accepted_or_value_error(
            lambda: inhand.Tracker.from_files(path, BOTTLE, init=INIT, config={"particles": 8})
        )
    for path in corpus("obj") + corpus("stl"):
        outcomes[path] = accepted_or_value_error(
            lambda: inhand.Tracker.from_files(HAND, path, init=INIT, config={"particles": 8})
        )
    for path in corpus("tracker_config"):
        text = path.read_bytes().decode("utf-8", errors="replace")
        outcomes[path] = accepted_or_value_error(
            lambda: inhand.Tracker.from_files(HAND, BOTTLE, config=text, init=INIT)
        )
        try:
            value = json.loads(text)
        except ValueError:
            continue
        if isinstance(value, dict):
            accepted_or_value_error(
                lambda: inhand.Tracker.from_files(HAND, BOTTLE, config=value, init=INIT)
            )
    # The corpus holds both: files the loaders refuse and files they accept.
    assert not all(outcomes.values()) and any(outcomes.values()), outcomes


def test_config_as_a_path_is_refused_saying_so(tmp_path):
    path = tmp_path / "tracker.json"
    path.write_text('{"particles": 10}')
    for config in (path, str(path)):
        with pytest.raises(ValueError, match="not a path"):
            inhand.Tracker.from_files(HAND, BOTTLE, config=config, init=INIT)
    # Its text is accepted.
    inhand.Tracker.from_files(HAND, BOTTLE, config=path.read_text(), init=INIT)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(sensors="fingers"), "possible values: skin, hand"),
        (dict(backend="tpu"), "possible values"),
        (dict(init=[0, 0, 0]), "expected 7 numbers"),
        (dict(init=[0, 0, 0, 0, 0, 0, 2]), "norm 1"),
        (dict(init="0 0 0 0 0 0 1"), "init: expected seven numbers"),
        (dict(init=None), "--init: is required"),
        (dict(config='{"particles": "many"}'), "--config"),
        (dict(config={"no_such_field": 1}), "no_such_field"),
        (dict(config={"particles": 0}), "particles"),
        (dict(config={"particles": math.nan}), "not a finite number"),
        (dict(config=42), "expected JSON text or a dict"),
        (dict(hand=ROOT / "no/such.urdf"), "cannot read"),
        (dict(object=ROOT / "README.md"), "README.md"),
        (dict(hand=3.5), "hand: expected a path"),
    ],
)
def test_bad_tracker_arguments_raise_value_errors(kwargs, message):
    args = dict(hand=HAND, object=BOTTLE, init=INIT)
    args.update(kwargs)
    with pytest.raises(ValueError, match=message):
        inhand.Tracker.from_files(**args)


GOOD_JOINTS = {}


@pytest.fixture(autouse=True)
def recorded_joints(recording):
    """Joint angles within the hand's limits: the recording's first line."""
    GOOD_JOINTS.update(json.loads(recording.lines()[0])["joints"])


def good_joints(tracker):
    assert sorted(GOOD_JOINTS) == sorted(tracker.joint_names)
    return dict(GOOD_JOINTS)


@pytest.mark.parametrize(
    "mutate, message",
    [
        (lambda tr, a: a.update(joints={**a["joints"], "no_joint": 0.1}), "is not a joint"),
        (lambda tr, a: a.update(joints=np.zeros(len(tr.joint_names) + 1)), "expected"),
        (lambda tr, a: a.update(joints=[0.0] * (len(tr.joint_names) - 1)), "expected"),
        (lambda tr, a: a.update(joints=np.full(len(tr.joint_names), np.nan)), "not a finite"),
        (lambda tr, a: a.update(joints={**a["joints"], tr.joint_names[0]: math.nan}), "not a finite"),
        (lambda tr, a: a.update(joints="open"), "joints"),
        (lambda tr, a: a.update(joints={n: "x" for n in tr.joint_names}), "expected a number"),
        (lambda tr, a: a.update(t=-1.0), "time went back"),
        (lambda tr, a: a.update(t=math.inf), "not a finite number"),
        (lambda tr, a: a.update(palm={"p": [0, 0, 0], "q": [0, 0, 0, 3]}), "norm"),
        (lambda tr, a: a.update(palm={"p": [0, 0], "q": [0, 0, 0, 1]}), "palm.p"),
        (lambda tr, a: a.update(tactile={"no_sensor": True}), "is not a tactile sensor"),
        (lambda tr, a: a.update(tactile={tr.sensor_names[0]: "yes"}), "true/false"),
        (lambda tr, a: a.update(vision={"pose": INIT}), "vision"),
        (lambda tr, a: a.update(joints={n: 50.0 for n in tr.joint_names}), "outside its limits"),
    ],
)
def test_bad_steps_raise_value_errors_and_leave_the_tracker_as_it_was(mutate, message):
    def fresh():
        return inhand.Tracker.from_files(HAND, BOTTLE, init=INIT, config={"particles": 40})

    tracker, reference = fresh(), fresh()
    first = dict(t=0.0, joints=good_joints(tracker))
    tracker.step(**first)
    reference.step(**first)
    bad = dict(t=0.05, joints=good_joints(tracker))
    mutate(tracker, bad)
    with pytest.raises(ValueError, match=message):
        tracker.step(**bad)
    after = dict(t=0.1, joints=good_joints(tracker))
    got, want = tracker.step(**after), reference.step(**after)
    assert got.pop("line") == 3 and want.pop("line") == 2
    assert got == want


@pytest.mark.parametrize(
    "run, flags, message",
    [
        (inhand.simulate, dict(particles="many"), "invalid value 'many'"),
        (inhand.simulate, dict(no_such_flag=1), "unexpected argument '--no-such-flag"),
        (inhand.simulate, dict(seconds=-1), "seconds"),
        (inhand.simulate, dict(tracker_config=ROOT / "no/such.json"), "cannot read"),
        (inhand.evaluate, dict(conditions="no-such-condition", runs=1), "no-such-condition"),
        (inhand.evaluate, dict(list_conditions=True), "wrote no --json object"),
    ],
)
def test_bad_flags_raise_value_errors(run, flags, message):
    with pytest.raises(ValueError, match=message):
        run(**flags)


def test_hostile_step_inputs_raise_only_value_errors():
    tracker = inhand.Tracker.from_files(HAND, BOTTLE, init=INIT, config={"particles": 16})
    hostile = [
        {"t": 1e308, "joints": good_joints(tracker)},
        {"t": 0.0, "joints": {n: 1e39 for n in tracker.joint_names}},
        {"t": 0.0, "joints": good_joints(tracker), "palm": {"p": [1e30, 0, 0], "q": [0, 0, 0, 1]}},
        {"t": 0.0, "joints": good_joints(tracker), "palm": {"q": [0, 0, 0, 1]}},
        {"t": 0.0, "joints": good_joints(tracker), "tactile": [True]},
        {"t": 0.0, "joints": {n: [[[[0.0]]]] for n in tracker.joint_names}},
        {"t": "soon", "joints": good_joints(tracker)},
        {"t": 0.0, "joints": {1: 0.0}},
    ]
    deep = 0.0
    for _ in range(100):
        deep = [deep]
    hostile.append({"t": 0.0, "joints": {tracker.joint_names[0]: deep}})
    refused = sum(not accepted_or_value_error(lambda: tracker.step(**line)) for line in hostile)
    assert refused >= len(hostile) - 1
