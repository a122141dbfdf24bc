"""Shared fixtures of the binding's tests: the repository, the `inhand` binary (the CLI the
binding must agree with) and one simulated recording."""

import json
import os
import shutil
import subprocess
from pathlib import Path

import pytest

import inhand

ROOT = Path(__file__).resolve().parents[2]
HAND = ROOT / "assets/hands/inhand_hand/inhand_hand.urdf"
BOTTLE = ROOT / "assets/objects/bottle.obj"


def inhand_binary() -> Path:
    """The CLI built by `cargo build --release` (or `cargo test --release`): $INHAND_BIN,
    else $CARGO_TARGET_DIR/release/inhand, else target/release/inhand of the repository."""
    candidates = []
    if os.environ.get("INHAND_BIN"):
        candidates.append(Path(os.environ["INHAND_BIN"]))
    if os.environ.get("CARGO_TARGET_DIR"):
        candidates.append(Path(os.environ["CARGO_TARGET_DIR"]) / "release/inhand")
    candidates.append(ROOT / "target/release/inhand")
    for path in candidates:
        if path.is_file():
            return path
    pytest.fail(
        "the inhand binary is needed to compare with the CLI: run `cargo build --release` "
        f"first or set INHAND_BIN (looked at {', '.join(map(str, candidates))})"
    )


def run_cli(*args, cwd=ROOT) -> subprocess.CompletedProcess:
    """`inhand ARGS`, checked; stdout and stderr as text."""
    out = subprocess.run(
        [str(inhand_binary()), *map(str, args)], cwd=cwd, capture_output=True, text=True
    )
    assert out.returncode == 0, f"inhand {' '.join(map(str, args))}: {out.stderr}"
    return out


class Recording:
    """A `simulate --record` run: its JSON lines and its tracker configuration."""

    def __init__(self, directory: Path, sensors: str):
        self.jsonl = directory / "run.jsonl"
        self.config = directory / "run.tracker.json"
        self.sensors = sensors

    def lines(self):
        return [line for line in self.jsonl.read_text().splitlines() if line.strip()]

    def track(self, *extra) -> list:
        """`inhand track`'s estimate lines on the recording (its printed replay command)."""
        out = run_cli(
            "track", "--hand", HAND, "--object", BOTTLE, "--input", self.jsonl,
            "--config", self.config, "--sensors", self.sensors, "--rate", "0", *extra,
        )
        return [json.loads(line) for line in out.stdout.splitlines()]


@pytest.fixture(scope="session")
def recording(tmp_path_factory) -> Recording:
    """3 s of the default scenario, 200 particles, recorded through the binding's
    `simulate` (the recording `inhand simulate --record` writes)."""
    directory = tmp_path_factory.mktemp("recording")
    report = inhand.simulate(
        hand=HAND, object=BOTTLE, seconds=3, particles=200, runs=1,
        record=directory / "run.jsonl",
    )
    assert report["runs"], report
    rec = Recording(directory, "skin")
    assert len(rec.lines()) > 30 and rec.config.is_file()
    return rec


@pytest.fixture(scope="session")
def cli_estimates(recording) -> list:
    return recording.track()


def step_line(tracker, line: dict) -> dict:
    """Feeds one recorded JSON line to `Tracker.step` (its `truth` is not an input)."""
    return tracker.step(
        line["t"], line["joints"], palm=line.get("palm"), tactile=line.get("tactile")
    )


__all__ = ["ROOT", "HAND", "BOTTLE", "run_cli", "step_line", "shutil"]
