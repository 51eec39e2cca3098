"""Peak memory of each motion reader per MB of input, on large files made from the real recordings.

For each format the script writes a file of about ``--mb`` MB by repeating the frames of a real
recording in ../shared/data/real (times renumbered, header counts updated): KIT motion 395
(legacy MMM), the wave (MMM 2.0), the Rajagopal walk (TRC, and written as C3D with the c3d
package: float and 16-bit integer data), the DeepMimic crawl (JSON). There is
no real BVH file, so the BVH input is the tests' 17-joint humanoid with random channel values
written as exporters write them (``%.4f``). Each file is read by ``read_motion`` in a fresh
subprocess, which reports its peak RSS above the interpreter + imports baseline (Linux: the peak
``VmHWM`` is reset to the current RSS after the imports through ``/proc/self/clear_refs``, then read
after the read; elsewhere ``ru_maxrss`` before and after, which can hide a peak below the imports'). The target is a peak of
at most 5x the file for every format (``LIMIT``).

    python benchmarks/reader_memory_bench.py                 # about 50 MB per format
    python benchmarks/reader_memory_bench.py --mb 100 --json mem.json
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
REAL = ROOT.parent / "shared" / "data" / "real"
LIMIT = 5.0  # peak RSS above the baseline, per byte of input

CHILD = """
import gc, json, resource, sys, time
from motionlm.motion import read_motion

def status_kb(key):
    for line in open("/proc/self/status"):
        if line.startswith(key + ":"):
            return int(line.split()[1])
    return None

gc.collect()
try:  # reset the peak (VmHWM) to the current RSS, so the imports' own peak does not count
    open("/proc/self/clear_refs", "w").write("5")
    base, hwm = status_kb("VmRSS"), "VmHWM"
except OSError:
    base, hwm = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, None
t0 = time.perf_counter()
m = read_motion(sys.argv[1])
took = time.perf_counter() - t0
peak = status_kb(hwm) if hwm else resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print(json.dumps({"peak_mb": (peak - base) / 1024.0, "frames": m.n_frames, "seconds": took}))
"""


def _repeat(blocks: list[str], n: int, renumber) -> str:
    return "".join(renumber(blocks[k % len(blocks)], k) for k in range(n))


def make_mmm_legacy(out: Path, mb: float) -> Path:
    text = (REAL / "kit-mmm" / "walking_medium01_motion395.xml").read_text()
    a = text.index("<MotionFrame>")
    b = text.rindex("</MotionFrame>") + len("</MotionFrame>")
    frames = [f + "\n\t\t\t" for f in re.findall(r"<MotionFrame>.*?</MotionFrame>", text[a:b], flags=re.S)]
    n = int(mb * 1e6 / (sum(map(len, frames)) / len(frames)))
    body = _repeat(frames, n, lambda f, k: re.sub(r"<Timestep>[^<]*</Timestep>", f"<Timestep>{k * 0.01:.2f}</Timestep>", f))
    path = out / "legacy.xml"
    path.write_text(text[:a] + body.rstrip() + text[b:])
    return path


def make_mmm2(out: Path, mb: float) -> Path:
    text = (REAL / "kit-mmm" / "wave_left01.mmm2.xml").read_text()
    parts = re.split(r"(<Data>|</Data>)", text)  # ... <Data> block </Data> ... per sensor
    per_frame = sum(len(m) for m in re.findall(r"<Measurement .*?</Measurement>", text, flags=re.S)) / text.count("<Measurement ")
    n_sensors = text.count("<Data>")
    n = int(mb * 1e6 / (per_frame * n_sensors))
    out_parts = []
    for k, part in enumerate(parts):
        if k >= 2 and parts[k - 1] == "<Data>":
            ms = [m + "\n" for m in re.findall(r"<Measurement .*?</Measurement>", part, flags=re.S)]
            part = "\n" + _repeat(ms, n, lambda m, i: re.sub(r'timestep="[^"]*"', f'timestep="{i * 0.01:.2f}"', m, count=1))
        out_parts.append(part)
    path = out / "wave.mmm2.xml"
    path.write_text("".join(out_parts))
    return path


def make_trc(out: Path, mb: float) -> Path:
    lines = (REAL / "opensim" / "rajagopal_walk.trc").read_text().splitlines()
    head, rows = lines[:5], [line for line in lines[5:] if line.strip()]
    n = int(mb * 1e6 / (sum(map(len, rows)) / len(rows) + 1))
    vals = head[2].split("\t")
    keys = [k.strip() for k in head[1].split("\t")]
    nz = [i for i, v in enumerate(vals) if v.strip()]
    for key in ("NumFrames", "OrigNumFrames"):
        if key in keys:
            vals[nz[keys.index(key)]] = str(n)
    head[2] = "\t".join(vals)

    def renumber(row: str, k: int) -> str:
        f = row.split("\t")
        f[0], f[1] = str(k + 1), f"{k * 0.01:.5f}"
        return "\t".join(f) + "\n"

    path = out / "walk.trc"
    path.write_text("\n".join(head) + "\n\n" + _repeat(rows, n, renumber))
    return path


def make_bvh(out: Path, mb: float) -> Path:
    sys.path.insert(0, str(ROOT / "tests"))
    from test_readers_bvh import full_body_bvh

    head = full_body_bvh(2).split("MOTION")[0]
    rng = np.random.default_rng(0)
    row_chars = 54 * 9  # "%.4f" of values in (-100, 100), and a space
    n = int(mb * 1e6 / row_chars)
    path = out / "humanoid.bvh"
    with path.open("w") as f:
        f.write(head + f"MOTION\nFrames: {n}\nFrame Time: 0.01\n")
        for a in range(0, n, 10000):
            vals = rng.uniform(-30.0, 30.0, (min(10000, n - a), 54))
            vals[:, 1] = 100.0
            f.write("\n".join(" ".join(f"{v:.4f}" for v in r) for r in vals) + "\n")
    return path


def make_deepmimic(out: Path, mb: float) -> Path:
    src = REAL / "deepmimic" / "humanoid3d_crawl.txt"
    doc = json.loads(src.read_text())
    frames = [[doc["Frames"][0][0]] + f[1:] for f in doc["Frames"]]  # the last frame's dt is 0: every dt the first one's
    row = ",\n".join("[" + ",".join(f"{v:20.10f}" for v in f) + "]" for f in frames)
    n = int(mb * 1e6 / (len(row) / len(frames)))
    reps = -(-n // len(frames))
    path = out / "crawl.txt"
    path.write_text('{\n"Loop": "wrap",\n"Frames":\n[\n' + ",\n".join([row] * reps) + "\n]\n}\n")
    return path


def _make_c3d(out: Path, mb: float, *, scale: float, name: str) -> Path:
    """The Rajagopal walk's markers (mm, z up) as a C3D file, frames repeated to about ``mb`` MB;
    scale < 0: float data (4 x 4 bytes per marker and frame), > 0: 16-bit integers (4 x 2 bytes)."""
    import warnings

    import c3d

    sys.path.insert(0, str(ROOT))
    from motionlm.motion.readers.trc import read_trc_data

    data = read_trc_data(REAL / "opensim" / "rajagopal_walk.trc", up_axis="z")
    names = list(data.markers_world_m)
    xyz = np.stack([data.markers_world_m[n] for n in names], axis=1)  # (T, N, 3) m, y up
    zup = np.stack([xyz[..., 0], -xyz[..., 2], xyz[..., 1]], axis=-1) * 1000.0
    word = 4 if scale < 0 else 2
    n = int(mb * 2 ** 20 / (len(names) * 4 * word))
    w = c3d.Writer(point_rate=data.frame_rate_hz, point_units="mm  ", point_scale=scale)
    w.set_point_labels(names)
    w.set_screen_axis("+X", "+Z")
    empty = np.zeros((0, 0))
    frames = []
    for k in range(n):
        p = np.zeros((len(names), 5), np.float32)
        p[:, :3] = zup[k % len(zup)] + [1000.0 * 1.3 * (k // len(zup)) * data.times_s[-1], 0.0, 0.0]
        frames.append((p, empty))
    w.add_frames(frames)
    path = out / name
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with open(path, "wb") as fh:
            w.write(fh)
    return path


def make_c3d(out: Path, mb: float) -> Path:
    return _make_c3d(out, mb, scale=-1.0, name="walk_float.c3d")


def make_c3d_int(out: Path, mb: float) -> Path:
    return _make_c3d(out, mb, scale=0.1, name="walk_int.c3d")


MAKERS = {"mmm-legacy": make_mmm_legacy, "mmm2": make_mmm2, "trc": make_trc, "bvh": make_bvh, "deepmimic": make_deepmimic,
          "c3d": make_c3d, "c3d-int16": make_c3d_int}


def measure(path: Path) -> dict:
    """Peak RSS of ``read_motion(path)`` in a fresh interpreter, above its baseline after imports."""
    proc = subprocess.run([sys.executable, "-c", CHILD, str(path)], capture_output=True, text=True, cwd=ROOT,
                          env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"})
    if proc.returncode != 0:
        raise SystemExit(f"reading {path} failed:\n{proc.stderr[-2000:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--mb", type=float, default=50.0, help="size of each input file in MB (default 50)")
    ap.add_argument("--formats", nargs="*", default=list(MAKERS), choices=list(MAKERS))
    ap.add_argument("--json", metavar="PATH", type=Path, help="write the figures as JSON")
    args = ap.parse_args()
    if not REAL.is_dir():
        print(f"{REAL} is absent: the memory benchmark needs ../shared/data/real", file=sys.stderr)
        return 1
    rows = []
    print(f"{'format':<12} {'file MB':>8} {'frames':>9} {'peak MB':>9} {'per MB':>7} {'read s':>7}  <= {LIMIT:g}x")
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        (out / "mmm_model_winter.xml").write_bytes((REAL / "kit-mmm" / "mmm_model_winter.xml").read_bytes())
        for name in args.formats:
            path = MAKERS[name](out, args.mb)
            file_mb = path.stat().st_size / 2 ** 20
            r = measure(path)
            ratio = r["peak_mb"] / file_mb
            ok = ratio <= LIMIT
            rows.append({"format": name, "file_mb": file_mb, "frames": r["frames"], "peak_mb": r["peak_mb"],
                         "peak_per_mb": ratio, "seconds": r["seconds"], "pass": ok})
            print(f"{name:<12} {file_mb:>8.1f} {r['frames']:>9,} {r['peak_mb']:>9.1f} {ratio:>7.2f} {r['seconds']:>7.1f}  {'pass' if ok else 'FAIL'}")
            path.unlink()
    print("peak MB: peak RSS of the read above the interpreter + imports baseline (MiB); per MB: peak MB / file MB")
    if args.json:
        args.json.write_text(json.dumps({"mb": args.mb, "limit_per_mb": LIMIT, "rows": rows}, indent=2) + "\n")
    return 0 if all(r["pass"] for r in rows) else 2


if __name__ == "__main__":
    raise SystemExit(main())
