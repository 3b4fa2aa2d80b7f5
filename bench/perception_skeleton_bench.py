"""Skeleton parsing benchmark: NTU RGB+D samples and a 10-minute, 6-person synthetic recording.

Prints frames/s (a frame = one sensor frame with all its bodies), skeletons/s (one body in one
frame), MB/s, the peak RSS and the core count, against the target of 20,000 frames/s. The
synthetic recording is generated (seeded), written once as an NTU ``.skeleton`` file to a temp
directory, and parsed ``repeats`` times (best time reported). ``run() -> dict`` is what
``bench/perception_bench.py`` imports.

    python bench/perception_skeleton_bench.py [--minutes 10] [--persons 6] [--repeats 3]
"""

from __future__ import annotations

import argparse
import os
import resource
import sys
import tempfile
import time
from pathlib import Path

TARGET_FRAMES_PER_S = 20_000
NTU_DIR = (
    Path(__file__).resolve().parents[1].parent / "shared" / "data" / "ntu-rgbd-skeleton-samples"
)


def _peak_rss_mib() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _best(fn, repeats: int) -> float:
    best = float("inf")
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return best


def run(minutes: float = 10.0, persons: int = 6, repeats: int = 3) -> dict:
    """Run the benchmark; returns the figures as a dict."""
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    from kg.base.runtime import tune_memory
    from kg.synthetic.skeletons import make_long_recording
    from perception.readers.ntu_skeleton import read_ntu_skeleton

    out: dict[str, object] = {
        "memory": tune_memory(),
        "cores": os.cpu_count(),
        "load_average_1min": os.getloadavg()[0],
        "target_frames_per_s": TARGET_FRAMES_PER_S,
    }
    files = sorted(NTU_DIR.glob("*.skeleton")) if NTU_DIR.is_dir() else []
    if files:
        read_ntu_skeleton(files[0])  # warm-up: ontology parse, imports
        recs = [read_ntu_skeleton(f) for f in files]
        frames = sum(r.n_frames for r in recs)
        bodies = sum(int(r.present.sum()) for r in recs)
        size = sum(f.stat().st_size for f in files)
        dt = _best(lambda: [read_ntu_skeleton(f) for f in files], max(repeats, 5))
        out["ntu_samples"] = {
            "files": len(files),
            "frames": frames,
            "frames_per_s": frames / dt,
            "skeletons_per_s": bodies / dt,
            "mb_per_s": size / dt / 1e6,
        }
    else:
        out["ntu_samples"] = f"skipped: {NTU_DIR} not present"
    t = time.perf_counter()
    scene = make_long_recording(duration_s=minutes * 60.0, n_persons=persons)
    gen_s = time.perf_counter() - t
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "long.skeleton"
        t = time.perf_counter()
        scene.write_ntu(path)
        write_s = time.perf_counter() - t
        size = path.stat().st_size
        del scene
        holder: list = []
        dt = _best(lambda: holder.append(read_ntu_skeleton(path)) or holder.pop(0), repeats)
        rec = read_ntu_skeleton(path)
        out["synthetic"] = {
            "minutes": minutes,
            "persons": persons,
            "frames": rec.n_frames,
            "file_mb": size / 1e6,
            "generate_s": gen_s,
            "write_s": write_s,
            "parse_s": dt,
            "frames_per_s": rec.n_frames / dt,
            "skeletons_per_s": int(rec.present.sum()) / dt,
            "mb_per_s": size / dt / 1e6,
            "skipped_frames": rec.report.frames_skipped,
        }
    out["peak_rss_mib"] = _peak_rss_mib()
    return out


def _print(res: dict) -> None:
    print(
        f"skeleton parsing — {res['cores']} cores, load average {res['load_average_1min']:.2f}, "
        f"target >= {res['target_frames_per_s']:,} frames/s"
    )
    ntu = res["ntu_samples"]
    if isinstance(ntu, dict):
        print(
            f"  NTU samples ({ntu['files']} files, {ntu['frames']} frames): "
            f"{ntu['frames_per_s']:,.0f} frames/s, {ntu['skeletons_per_s']:,.0f} skeletons/s, "
            f"{ntu['mb_per_s']:.0f} MB/s"
        )
    else:
        print(f"  NTU samples: {ntu}")
    s = res["synthetic"]
    print(
        f"  synthetic {s['minutes']:g} min, {s['persons']} persons ({s['frames']} frames, "
        f"{s['file_mb']:.0f} MB; generated in {s['generate_s']:.1f} s, written in "
        f"{s['write_s']:.1f} s): {s['frames_per_s']:,.0f} frames/s, "
        f"{s['skeletons_per_s']:,.0f} skeletons/s, {s['mb_per_s']:.0f} MB/s"
    )
    print(f"  peak RSS {res['peak_rss_mib']:.0f} MiB")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, default=10.0)
    ap.add_argument("--persons", type=int, default=6)
    ap.add_argument("--repeats", type=int, default=3)
    a = ap.parse_args()
    _print(run(a.minutes, a.persons, a.repeats))
