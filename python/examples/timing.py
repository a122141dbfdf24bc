"""A step from Python vs `inhand track`'s own "ms per step", at 2,000 particles.

    python python/examples/timing.py [--particles 2000] [--seconds 5] [--repeats 3]

Records one run, then alternates (3 times) `inhand track` on it (its stderr line "... ms per
step": the time inside the filter's step) and the same recording fed line by line to
`Tracker.step` (the whole call: converting the arguments, the step, the estimate dict), and
compares the medians. Needs the CLI built (`cargo build --release`, or INHAND_BIN). Not a
test: timings depend on the machine's load.
"""

import argparse
import json
import os
import re
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

import inhand

ROOT = Path(__file__).resolve().parents[2]
HAND = ROOT / "assets/hands/inhand_hand/inhand_hand.urdf"
BOTTLE = ROOT / "assets/objects/bottle.obj"


def binary() -> str:
    if os.environ.get("INHAND_BIN"):
        return os.environ["INHAND_BIN"]
    target = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    return str(target / "release/inhand")


def cli_ms_per_step(run: Path, config: Path, particles: int) -> float:
    out = subprocess.run(
        [binary(), "track", "--hand", HAND, "--object", BOTTLE, "--input", run, "--config",
         config, "--sensors", "skin", "--rate", "0", "--particles", str(particles),
         "--output", os.devnull],
        capture_output=True, text=True, check=True,
    )
    match = re.search(r"([0-9.]+) ms per step", out.stderr)
    assert match, out.stderr
    return float(match.group(1))


def python_ms_per_step(run: Path, config: Path, particles: int) -> float:
    settings = json.loads(config.read_text())
    settings["particles"] = particles
    tracker = inhand.Tracker.from_files(HAND, BOTTLE, config=settings, sensors="skin")
    lines = [json.loads(text) for text in run.read_text().splitlines() if text.strip()]
    spent = 0.0
    for line in lines:
        start = time.perf_counter()
        tracker.step(line["t"], line["joints"], palm=line.get("palm"), tactile=line.get("tactile"))
        spent += time.perf_counter() - start
    return 1e3 * spent / len(lines)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--particles", type=int, default=2000)
    parser.add_argument("--seconds", type=float, default=5.0)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as directory:
        run = Path(directory) / "run.jsonl"
        inhand.simulate(hand=HAND, object=BOTTLE, seconds=args.seconds, runs=1, record=run)
        config = run.with_suffix(".tracker.json")
        cli, python = [], []
        for repeat in range(args.repeats):
            cli.append(cli_ms_per_step(run, config, args.particles))
            python.append(python_ms_per_step(run, config, args.particles))
            print(f"run {repeat + 1}: track {cli[-1]:.3f} ms per step, Python {python[-1]:.3f} ms per step")
        a, b = statistics.median(cli), statistics.median(python)
        print(
            f"{args.particles} particles, {args.seconds:g} s recording: median track {a:.3f} ms, "
            f"median Python {b:.3f} ms per step: Python / track = {b / a:.3f} ({100 * (b / a - 1):+.1f} %)"
        )


if __name__ == "__main__":
    main()
