"""Estimation side by side with SRILM's ngram-count: whole processes, paired A B A B, medians.

    MOTIONLM_SRILM_BIN=/path/to/srilm/bin/i686-m64 python benchmarks/ngram_estimation_bench.py [--big] [--repeats 2]

For GT, WB, KN and UKN at orders 3 and 5 (and KN interpolated at order 5), on the issue's Zipfian
text (``ngram_bench.generate_corpus``: 50k vocabulary; 1M training tokens, 10M with ``--big``):
``motionlm-ngram-count`` (this checkout's package, ``python -c``) and SRILM's ``ngram-count`` run
as whole processes with the same flags (``-order N [-wbdiscount|-kndiscount|-ukndiscount]
[-interpolate] -text TRAIN -lm OUT``), alternating, ``--repeats`` times each. Printed per row: the
median wall time of each side and their ratio, the peak resident memory of each (the child's
``ru_maxrss`` from ``os.wait4``) and its ratio, and whether the two ARPA files agree (``identical``,
``within float32 rounding``: no number more than one unit of its last printed digit, nor more
than 1e-7, apart, or the
number of lines that differ more).

Without ``MOTIONLM_SRILM_BIN`` (the directory holding ``ngram-count``) only our side runs and the
SRILM columns say so. Ratios are ours / SRILM: < 1 means motionlm is faster or smaller.
``--baseline DIR`` (another checkout of motionlm, its C module built in place) runs that code as a
third side in the same alternation and prints its row below ours (``before``), so a change is
measured against the code it replaces under the same load. The texts and ARPA files live in a
temporary folder that is removed at the end.
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SRILM_ENV = "MOTIONLM_SRILM_BIN"
CONFIGS = [(n, m, False) for n in (3, 5) for m in ("gt", "wb", "kn", "ukn")] + [(5, "kn", True)]
FLAGS = {"gt": [], "wb": ["-wbdiscount"], "kn": ["-kndiscount"], "ukn": ["-ukndiscount"]}
OURS = [sys.executable, "-c", "import sys; from motionlm.lm.ngram.cli import ngram_count_main; "
                              "sys.exit(ngram_count_main())"]


def write_text(path: Path, n_tokens: int) -> None:
    """The issue's training text: ``generate_corpus(n_tokens, vocab_size=50_000, seed=0)``, one
    sentence a line. Generated in a child process: this process stays small, since a child's
    peak memory (``ru_maxrss``) starts from the size of the process that forked it."""
    code = ("import sys; sys.path.insert(0, sys.argv[1]); from ngram_bench import generate_corpus\n"
            "with open(sys.argv[2], 'w', encoding='utf-8') as f:\n"
            "    f.writelines(' '.join(s) + '\\n' for s in generate_corpus(int(sys.argv[3]), vocab_size=50_000, seed=0))\n")
    subprocess.run([sys.executable, "-c", code, str(Path(__file__).resolve().parent), str(path), str(n_tokens)], check=True)


def run_process(cmd: list[str], root: Path = ROOT) -> tuple[float, float]:
    """(wall seconds, peak resident memory in MB) of one whole process run in ``root`` (its code
    first on the path); raises if it fails."""
    env = {**os.environ, "PYTHONPATH": f"{root}{os.pathsep}{os.environ.get('PYTHONPATH', '')}"}
    t = time.perf_counter()
    p = subprocess.Popen(cmd, env=env, cwd=root, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)  # ``-c`` puts the cwd first
    _, status, usage = os.wait4(p.pid, 0)
    wall = time.perf_counter() - t
    err = p.stderr.read().decode(errors="replace")
    p.stderr.close()
    p.returncode = os.waitstatus_to_exitcode(status)
    if p.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd[:3])}... exited {p.returncode}: {err[-800:]}")
    return wall, usage.ru_maxrss / 1024  # Linux: kilobytes


def arpa_agreement(a: Path, b: Path) -> str:
    """``identical``, or how many lines differ beyond float32 print rounding: by more than one unit
    in the 7th significant digit ``%.7g`` prints (adjacent float32 values can print that far apart)
    and by more than 1e-7 (a log10 value 1e-7 apart is a probability 2.3e-7 apart, float32's
    resolution; backoff weights near log 0 are sums that cancel to about 1e-16 either way)."""
    import math

    def last_digit(x: float) -> float:
        return 10.0 ** (math.floor(math.log10(abs(x))) - 6) if x else 1e-45

    if a.read_bytes() == b.read_bytes():
        return "identical"
    la, lb = a.read_text().split("\n"), b.read_text().split("\n")
    if len(la) != len(lb):
        return f"{len(la)} vs {len(lb)} lines"
    bad = 0
    for x, y in zip(la, lb):
        if x == y:
            continue
        fx, fy = x.split("\t"), y.split("\t")
        if len(fx) != len(fy) or fx[1:2] != fy[1:2]:
            bad += 1
            continue
        nums = [(u, v) for j, (u, v) in enumerate(zip(fx, fy)) if j != 1]
        try:
            if any(abs(float(u) - float(v)) > max(1e-7, 1.01 * last_digit(float(u)), 1.01 * last_digit(float(v)))
                   for u, v in nums):
                bad += 1
        except ValueError:
            bad += 1
    return "within float32 rounding" if not bad else f"{bad} lines differ"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--big", action="store_true", help="10M training tokens instead of 1M")
    ap.add_argument("--tokens", type=int, default=None, help="training tokens (overrides --big)")
    ap.add_argument("--repeats", type=int, default=2, help="runs of each side per row, alternating (median kept)")
    ap.add_argument("--only", default=None, help="rows to run, e.g. '5wb,3kn' (order + method; 5kni = KN interpolated)")
    ap.add_argument("--baseline", type=Path, default=None, help="another motionlm checkout, run as a third side ('before')")
    args = ap.parse_args(argv)
    n_tokens = args.tokens or (10_000_000 if args.big else 1_000_000)
    srilm_dir = os.environ.get(SRILM_ENV)
    srilm = Path(srilm_dir) / "ngram-count" if srilm_dir else None
    if srilm is not None and not srilm.is_file():
        print(f"{SRILM_ENV}={srilm_dir}: no ngram-count there; the SRILM columns are skipped")
        srilm = None
    if srilm is None:
        print(f"SRILM rows skipped: set {SRILM_ENV} to the directory of SRILM's ngram-count to run them side by side")
    tmp = Path(tempfile.mkdtemp(prefix="ngram_est_bench_"))
    try:
        train = tmp / "train.txt"
        write_text(train, n_tokens)
        print(f"corpus: {n_tokens} tokens, 50k-word Zipfian vocabulary ({train.stat().st_size / 2**20:.1f} MB); "
              f"{args.repeats} runs per side, alternating; python {sys.version.split()[0]}, {os.cpu_count()} cpus\n")
        print(f"{'estimate':24s} {'ours s':>8s} {'srilm s':>8s} {'ratio':>7s} {'ours MB':>8s} {'srilm MB':>8s} {'ratio':>7s}  output")
        only = set(args.only.split(",")) if args.only else None
        for order, method, interp in CONFIGS:
            name = f"{order}{method}{'i' if interp else ''}"
            if only is not None and name not in only:
                continue
            flags = ["-order", str(order), *FLAGS[method], *(["-interpolate"] if interp else []), "-text", str(train)]
            sides = {"ours": OURS + flags + ["-lm", str(tmp / f"ours_{name}.arpa")]}
            if srilm is not None:
                sides["srilm"] = [str(srilm)] + flags + ["-lm", str(tmp / f"srilm_{name}.arpa")]
            if args.baseline is not None:
                sides["before"] = OURS + flags + ["-lm", str(tmp / f"before_{name}.arpa")]
            got: dict[str, list[tuple[float, float]]] = {k: [] for k in sides}
            for _ in range(args.repeats):
                for side, cmd in sides.items():
                    got[side].append(run_process(cmd, args.baseline.resolve() if side == "before" else ROOT))
            med = {k: (statistics.median(w for w, _ in v), statistics.median(m for _, m in v)) for k, v in got.items()}
            label = f"{order}-gram {method.upper()}{'-interp' if interp else ''}"
            if srilm is not None:
                (tw, mw), (ts, ms) = med["ours"], med["srilm"]
                agree = arpa_agreement(tmp / f"ours_{name}.arpa", tmp / f"srilm_{name}.arpa")
                print(f"{label:24s} {tw:8.2f} {ts:8.2f} {tw / ts:6.2f}x {mw:8.0f} {ms:8.0f} {mw / ms:6.2f}x  {agree}")
                if "before" in med:
                    (bw, bm) = med["before"]
                    same = "same ARPA as ours" if (tmp / f"before_{name}.arpa").read_bytes() == (tmp / f"ours_{name}.arpa").read_bytes() \
                        else "ARPA differs from ours"
                    print(f"{'  before':24s} {bw:8.2f} {ts:8.2f} {bw / ts:6.2f}x {bm:8.0f} {ms:8.0f} {bm / ms:6.2f}x  {same}")
            else:
                tw, mw = med["ours"]
                print(f"{label:24s} {tw:8.2f} {'-':>8s} {'-':>7s} {mw:8.0f} {'-':>8s} {'-':>7s}  (no SRILM)")
    finally:  # the texts and ARPA files (hundreds of MB with --big) go with the run
        shutil.rmtree(tmp, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
