"""Frames per second of each motion reader, beside a peer measured in the same run.

Peers: for MMM, the same reference-model FK called frame by frame (what a per-frame loop costs);
for TRC, numpy.genfromtxt parsing the bare numbers (no checks, no Motion); for DeepMimic,
json.load alone; for BVH, the same FK called frame by frame.

    python benchmarks/readers_bench.py            # needs ../shared/data/real
"""

from __future__ import annotations

import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from motionlm.motion.readers import read_body_model, read_bvh, read_deepmimic, read_mmm, read_trc
from motionlm.motion.readers.bvh import bvh_forward_kinematics, read_bvh_data

ROOT = Path(__file__).resolve().parents[1]
REAL = ROOT.parent / "shared" / "data" / "real"


def best_s(fn, repeat: int = 5) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def row(name: str, frames: int, ours_s: float, peer: str = "-", peer_s: float | None = None) -> None:
    if peer_s is None:
        print(f"{name:<28} {frames:>6} {frames / ours_s:>12,.0f} {peer:<34} {'-':>12} {'-':>8}")
    else:
        print(f"{name:<28} {frames:>6} {frames / ours_s:>12,.0f} {peer:<34} {frames / peer_s:>12,.0f} {peer_s / ours_s:>8.2f}")


def bvh_text(n_frames: int, rng: np.random.Generator) -> str:
    sys.path.insert(0, str(ROOT / "tests"))
    from test_readers_bvh import full_body_bvh

    head, _ = full_body_bvh(2).split("MOTION")
    vals = rng.uniform(-30, 30, (n_frames, 54))
    vals[:, 1] = 100.0
    return head + f"MOTION\nFrames: {n_frames}\nFrame Time: 0.01\n" + "\n".join(" ".join(f"{v:.4f}" for v in r) for r in vals) + "\n"


def main() -> int:
    if not REAL.is_dir():
        print(f"{REAL} is absent: the reader benchmark needs ../shared/data/real", file=sys.stderr)
        return 1
    print(f"{'reader':<28} {'frames':>6} {'frames/s':>12} {'peer':<34} {'peer f/s':>12} {'ratio':>8}")
    model = REAL / "kit-mmm" / "mmm_model_winter.xml"
    body = read_body_model(model)
    for name in ("walking_medium01_motion395.xml", "wave_left01.mmm2.xml"):
        path = REAL / "kit-mmm" / name
        m = read_mmm(path, model=body)
        T = m.n_frames
        ours = best_s(lambda: read_mmm(path, model=body))
        Troot = np.tile(np.eye(4), (T, 1, 1))
        q = {n: np.zeros(T) for n in m.meta["joint_names"]}
        fk_batch = best_s(lambda: body.forward_kinematics(Troot, q, scale=1.8))
        fk_loop = best_s(lambda: [body.forward_kinematics(Troot[t:t + 1], {n: v[t:t + 1] for n, v in q.items()}, scale=1.8) for t in range(T)], 2)
        row(f"mmm {m.meta['format']} (parse+FK)", T, ours)
        row("  MMM FK vectorised", T, fk_batch, "MMM FK frame by frame", fk_loop)
    trc = REAL / "opensim" / "rajagopal_walk.trc"
    mot = REAL / "opensim" / "rajagopal_walk_grf.mot"
    T = read_trc(trc).n_frames
    row("trc", T, best_s(lambda: read_trc(trc)), "np.genfromtxt (numbers only)", best_s(lambda: np.genfromtxt(trc, skip_header=6, delimiter="\t")))
    row("trc + mot plates", T, best_s(lambda: read_trc(trc, grf=mot), 3), "np.genfromtxt trc + mot", best_s(lambda: (np.genfromtxt(trc, skip_header=6, delimiter="\t"), np.genfromtxt(mot, skip_header=7)), 3))
    for clip in ("walk", "crawl", "getup_facedown"):
        p = REAL / "deepmimic" / f"humanoid3d_{clip}.txt"
        T = read_deepmimic(p).n_frames
        row(f"deepmimic {clip}", T, best_s(lambda: read_deepmimic(p)), "json.load only", best_s(lambda: json.loads(p.read_text())))
    with tempfile.TemporaryDirectory() as tmp:
        p = Path(tmp) / "synthetic.bvh"
        p.write_text(bvh_text(2000, np.random.default_rng(0)))
        data = read_bvh_data(p)
        T = data.values.shape[0]
        row("bvh (17 joints, synthetic)", T, best_s(lambda: read_bvh(p), 3))
        from motionlm.motion.readers.bvh import BvhData

        def loop():
            for t in range(T):
                bvh_forward_kinematics(BvhData(joints=data.joints, frame_time_s=data.frame_time_s, values=data.values[t:t + 1]))
        row("  BVH FK vectorised", T, best_s(lambda: bvh_forward_kinematics(data)), "BVH FK frame by frame", best_s(loop, 1))
    print("ratio = peer time / our time (above 1: ours is faster)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
