"""The piece-overlap measurement of the simulation on a set of scenes, with exact mesh booleans.

For each scene: `icefall sim SCENE --no-render --export-dae` (the default parameters), then
tools/overlap_volume.py on every frame from 0.25 s after the impact on, and one line: the largest
share of the ice volume inside two pieces over those frames and the largest share of the smaller
piece of any pair. Scenes: the shipped ones, `icefall fracture --cube 0.3` cubes of 8, 64 and
1,000 cells dropped from 1.5 m, and the Blender-written cracked cubes of tools/equal_time/.

    python tools/overlap_scenes.py [--icefall target/release/icefall] [--work DIR] [--seconds S]

Needs `pip install manifold3d numpy`. The 1,000-cell cube is measured every 6th frame (each frame
intersects thousands of pairs)."""
import argparse
import json
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, HERE)
from overlap_volume import overlap  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--icefall", default=os.path.join(ROOT, "target", "release", "icefall"))
    ap.add_argument("--work", default="/tmp/icefall_overlap")
    ap.add_argument("--seconds", type=float, default=5.0, help="simulated time after the start")
    ap.add_argument("--only", help="measure only the scenes whose name contains this")
    args = ap.parse_args()
    os.makedirs(args.work, exist_ok=True)
    # (name, scene, measure every k-th frame, extra arguments of the run)
    scenes = [(name, os.path.join(ROOT, "fractures", name + ".dae"), 1, [])
              for name in ("cube_cracked", "melting_cracked", "cornell_ice_water")]
    for cells in (8, 64, 1000):
        path = os.path.join(args.work, f"fracture_{cells}.dae")
        if not os.path.exists(path):
            subprocess.run([args.icefall, "fracture", "--cube", "0.3", "--pieces", str(cells),
                            "--seed", "1", "-o", path], check=True, stdout=subprocess.DEVNULL)
        # The cube is cut centred on the origin: dropped from 1.5 m onto a floor below it.
        scenes.append((f"fracture_{cells}", path, 6 if cells >= 1000 else 1, ["--floor", "-1.65"]))
    scenes += [(name, os.path.join(HERE, "equal_time", name + ".dae"), 1, [])
               for name in ("cornell_ice8", "cornell_ice12")]
    print(f"{'scene':20s} {'pieces':>6s} {'frames':>6s} {'% of ice in two pieces':>23s} {'worst pair %':>13s}")
    for name, path, every, extra in scenes:
        if args.only and args.only not in name:
            continue
        out = os.path.join(args.work, name)
        frames = round(args.seconds * 24)
        subprocess.run([args.icefall, "sim", path, "--frames", str(frames), "--no-render", "--quiet",
                        "--out", out, "--export-dae", os.path.join(out, "dae"), *extra], check=True)
        summary = json.load(open(os.path.join(out, "summary.json")))
        impact = summary.get("impact")
        if impact is None:
            print(f"{name:20s} no impact")
            continue
        first = impact["frame"] + round(0.25 * summary["fps"]) + 1
        inside = worst = 0.0
        count = 0
        for frame in range(first, summary["frames"] + 1, every):
            total, overlap_volume, share, _ = overlap(os.path.join(out, "dae", f"frame_{frame:04d}.dae"))
            inside, worst = max(inside, overlap_volume / total), max(worst, share)
            count += 1
        pieces = len(summary["pieces"])
        print(f"{name:20s} {pieces:6d} {count:6d} {100 * inside:23.3f} {100 * worst:13.2f}", flush=True)


if __name__ == "__main__":
    main()
