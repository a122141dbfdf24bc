"""Track a simulated recording from Python, step by step, as `inhand track` would.

    python python/examples/track_recording.py [--seconds 5] [--particles 500]

Records a run with `inhand.simulate(record=...)` (the JSON lines of `inhand track`'s input
and the tracker configuration beside them), then feeds the lines one by one to
`Tracker.step` and prints the estimate against the truth, and the particle cloud's spread.
"""

import argparse
import json
import tempfile
from pathlib import Path

import numpy as np

import inhand

ROOT = Path(__file__).resolve().parents[2]
HAND = ROOT / "assets/hands/inhand_hand/inhand_hand.urdf"
BOTTLE = ROOT / "assets/objects/bottle.obj"


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=5.0)
    parser.add_argument("--particles", type=int, default=500)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as directory:
        run = Path(directory) / "run.jsonl"
        report = inhand.simulate(hand=HAND, object=BOTTLE, seconds=args.seconds, runs=1, record=run)
        print(f"simulated {report['steps']} steps; the CLI's RMS error {report['rms_position_mm']:.2f} mm")
        config = json.loads(run.with_suffix(".tracker.json").read_text())
        config["particles"] = args.particles
        # `inhand simulate` gives the hand a tactile skin (one sensor per phalanx).
        tracker = inhand.Tracker.from_files(HAND, BOTTLE, config=config, sensors="skin")
        print(f"{len(tracker.joint_names)} joints: {', '.join(tracker.joint_names)}")
        errors = []
        for text in run.read_text().splitlines():
            line = json.loads(text)
            estimate = tracker.step(
                line["t"], line["joints"], palm=line.get("palm"), tactile=line.get("tactile")
            )
            error_mm = 1e3 * np.linalg.norm(
                np.subtract(estimate["pose"]["p"], line["truth"]["p"])
            )
            errors.append(error_mm)
            if estimate["line"] % 20 == 1:
                cloud = tracker.particles()
                spread_mm = 1e3 * cloud[:, :3].std(axis=0).mean()
                print(
                    f"t {estimate['t']:5.2f} s  error {error_mm:6.2f} mm  ess {estimate['ess']:7.1f}"
                    f"  spread {spread_mm:5.2f} mm  acquired {estimate['acquired']}"
                )
        print(f"RMS position error from Python: {np.sqrt(np.mean(np.square(errors))):.2f} mm")


if __name__ == "__main__":
    main()
