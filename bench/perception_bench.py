"""Perception benchmark (issue #5): skeleton parsing, tabletop segmentation, and a 10-minute
recording through perception → grounding → graph.

Parts, each printed with its target:

1. skeleton parsing, frames/s — the real NTU RGB+D samples (when ``../shared/data`` is there)
   and a 10-minute, 6-person synthetic recording written as an NTU file
   (``bench/perception_skeleton_bench.py``); target >= 20,000 frames/s;
2. tabletop segmentation, median ms per 640×480 frame, alone and with identity tracking
   (``bench/perception_tabletop_bench.py``); target <= 100 ms;
3. end to end: a generated 10-minute recording (6 persons, 30 Hz skeletons, point clouds at
   ``--cloud-rate``) through ``kg.pipeline.recording.ground_recording`` into the embedded store,
   run in a fresh process so that its peak memory is its own; targets <= 60 s, <= 4 GiB.

Figures are from one run on a shared machine: the load average is printed with them.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import perception_skeleton_bench
import perception_tabletop_bench

TARGET_S, TARGET_MIB = 60.0, 4096.0

_CHILD = """
import json, resource, sys, time
from kg.base.runtime import tune_memory
tune_memory()  # as the scenekg command does
from kg.stores.embedded import OxigraphStore
from kg.pipeline.recording import ground_recording, open_recording
t0 = time.perf_counter()
rec = open_recording(sys.argv[1])
result = ground_recording(OxigraphStore(), rec)
dt = time.perf_counter() - t0
print(json.dumps({
    "seconds": dt,
    "peak_rss_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
    "frames": result.report.frames,
    "persons": len(result.report.persons),
    "objects": len(result.report.objects),
    "clouds_used": result.report.clouds_used,
    "triples": result.episode.triples,
    "occurrences": result.occurrences,
}))
"""


def end_to_end(minutes: float, persons: int, cloud_rate_hz: float) -> dict:
    from kg.synthetic.rgbd import write_synthetic_recording

    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        truth = write_synthetic_recording(
            Path(tmp) / "rec",
            scene="long",
            duration_s=60.0 * minutes,
            n_persons=persons,
            cloud_rate_hz=cloud_rate_hz,
            with_clouds=cloud_rate_hz > 0,
        )
        gen_s = time.perf_counter() - t0
        out = subprocess.run(
            [sys.executable, "-c", _CHILD, str(Path(tmp) / "rec")],
            check=True,
            capture_output=True,
            text=True,
        )
    result = json.loads(out.stdout.strip().splitlines()[-1])
    result["scripted"] = dict(Counter(i["type"] for i in truth.interactions))
    result["generation_s"] = gen_s
    result["recording_s"] = 60.0 * minutes
    return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--minutes", type=float, default=10.0)
    parser.add_argument("--persons", type=int, default=6)
    parser.add_argument("--cloud-rate", type=float, default=1.0, help="Hz; 0 = skeletons only")
    parser.add_argument("--skip", nargs="*", default=[], choices=["skeletons", "tabletop", "e2e"])
    args = parser.parse_args()
    from kg.base.runtime import tune_memory

    memory_note = tune_memory()
    print(
        f"perception benchmark: {os.cpu_count()} cores, load average "
        f"{os.getloadavg()[0]:.1f} at start; {memory_note}"
    )
    if "skeletons" not in args.skip:
        r = perception_skeleton_bench.run(minutes=args.minutes, persons=args.persons)
        print(json.dumps(r, indent=2, default=str))
    if "tabletop" not in args.skip:
        r = perception_tabletop_bench.run()
        print(json.dumps(r, indent=2, default=str))
    if "e2e" not in args.skip:
        r = end_to_end(args.minutes, args.persons, args.cloud_rate)
        ok_t, ok_m = r["seconds"] <= TARGET_S, r["peak_rss_mib"] <= TARGET_MIB
        print(
            f"  end to end: {r['recording_s']:.0f} s recording ({r['frames']:,} frames, "
            f"{r['persons']} persons, {r['objects']} objects, {r['clouds_used']} clouds) → "
            f"{r['triples']:,} triples in {r['seconds']:.1f} s "
            f"(target <= {TARGET_S:.0f} s: {'ok' if ok_t else 'MISS'}); peak RSS "
            f"{r['peak_rss_mib']:,.0f} MiB (target <= {TARGET_MIB:,.0f}: "
            f"{'ok' if ok_m else 'MISS'}); generation {r['generation_s']:.1f} s not counted"
        )
        print(f"    occurrences: {r['occurrences']}; scripted: {r['scripted']}")
    print(f"  load average at end: {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
