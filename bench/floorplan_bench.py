"""Benchmark of the floor-plan pipeline (issue #6): time and peak memory per cloud size.

For each size a seeded synthetic scan of a floor with 10+ offices along a corridor
(``kg.synthetic.scan``) is generated in one subprocess and saved as ``.npy``; a fresh
subprocess then loads it and runs ``extract_floor_plan``, so its peak RSS (``ru_maxrss``) is the
pipeline's own (plus the loaded array), not the generator's. Accuracy against the ground truth
is printed too. Targets (issue #6, this 2-core machine): <= 10 s and <= 2 GiB for 1 M points,
scaling no worse than linear.

    python bench/floorplan_bench.py [--sizes 1000000,5000000] [--seed 0] [--rooms 12]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

_GENERATE = """
import sys, numpy as np
from kg.synthetic.scan import layout_rooms, make_building_scan
points, _ = make_building_scan(int(sys.argv[2]), layout=layout_rooms(int(sys.argv[4])),
                               n_points=int(sys.argv[3]))
np.save(sys.argv[1], points)
"""

_MEASURE = """
import json, resource, sys, time
import numpy as np
points = np.load(sys.argv[1])
rss_loaded = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
from perception.floorplan.pipeline import extract_floor_plan
from perception.floorplan.evaluation import evaluate
from kg.synthetic.scan import ground_truth, layout_rooms
import open3d, sklearn  # imported before the clock starts: import time is not pipeline time
t0 = time.perf_counter()
plan = extract_floor_plan(points)
seconds = time.perf_counter() - t0
peak_kib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
score = evaluate(plan, ground_truth(layout_rooms(int(sys.argv[2]))))
print(json.dumps(dict(
    seconds=seconds, peak_mib=peak_kib / 1024, loaded_mib=rss_loaded / 1024,
    structures=len(plan.structures), openings=len(plan.openings),
    wall_cm=score.mean_wall_error_cm, min_iou=score.min_iou,
    connectivity=score.connectivity_exact, targets=score.meets_targets(),
    timings=plan.meta.get("timings_s", {}),
)))
"""


def run(size: int, seed: int, rooms: int, workdir: Path) -> dict:
    path = workdir / f"scan_{size}.npy"
    env = dict(os.environ)
    subprocess.run(
        [sys.executable, "-c", _GENERATE, str(path), str(seed), str(size), str(rooms)],
        check=True,
        env=env,
    )
    out = subprocess.run(
        [sys.executable, "-c", _MEASURE, str(path), str(rooms)],
        check=True,
        capture_output=True,
        text=True,
        env=env,
    )
    path.unlink()
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--sizes", default="1000000,5000000")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--rooms", type=int, default=12, help="offices on the floor (>= 10)")
    args = parser.parse_args()
    sizes = [int(float(s)) for s in args.sizes.split(",")]
    print(
        f"floor-plan pipeline, {os.cpu_count()} cores, seed {args.seed}, "
        f"{args.rooms} offices + 1 corridor"
    )
    print(
        f"{'points':>10} {'time s':>7} {'s/M pts':>8} {'peak MiB':>9} {'walls cm':>9} "
        f"{'min IoU':>8} {'conn':>5} {'targets':>8}  stage times (cumulative s)"
    )
    results = []
    with tempfile.TemporaryDirectory() as tmp:
        for size in sizes:
            r = run(size, args.seed, args.rooms, Path(tmp))
            results.append((size, r))
            print(
                f"{size:>10} {r['seconds']:>7.2f} {r['seconds'] / size * 1e6:>8.2f} "
                f"{r['peak_mib']:>9.0f} {r['wall_cm']:>9.2f} {r['min_iou']:>8.3f} "
                f"{'exact' if r['connectivity'] else 'no':>5} "
                f"{'met' if r['targets'] else 'NOT met':>8}  {r['timings']}"
            )
    if len(results) > 1:
        (n0, r0), (n1, r1) = results[0], results[-1]
        ratio = (r1["seconds"] / r0["seconds"]) / (n1 / n0)
        print(
            f"time scaling {n0} -> {n1}: {r1['seconds'] / r0['seconds']:.2f}x for "
            f"{n1 / n0:.1f}x the points ({ratio:.2f} of linear; <= 1 is linear or better)"
        )


if __name__ == "__main__":
    main()
