"""Benchmark of motionlm's n-gram engine against nltk.lm and the kenlm module, side by side.

    python benchmarks/ngram_bench.py            # ~1M training tokens (a few minutes at most)
    python benchmarks/ngram_bench.py --quick    # ~200k tokens
    MOTIONLM_SRILM_BIN=DIR python benchmarks/ngram_bench.py --estimation   # + ngram-count vs SRILM (ngram_estimation_bench.py)

(a) estimating 3- and 5-gram Witten-Bell and Kneser-Ney models vs nltk.lm fitting the same data
    (nltk's fit only counts, identically for WB and KN, so it is timed once per order);
(b) perplexity of held-out text vs nltk.lm's WittenBellInterpolated (on a slice: it is slow) and
    vs the kenlm module's score() on the same ARPA file. Ours: the public
    ``motionlm.lm.scoring.perplexity(model, sentences)`` on the model read back from that ARPA (as
    motionlm-ngram does), from the held-out token lists; it includes copying the sentences,
    mapping every string to its id, scoring, SRILM's OOV/zeroprob counts and the exact sum.
    kenlm: ``sum(model.score(line))`` over the same sentences joined into lines beforehand (its
    C++ tokenising, vocabulary hashing, <s>/</s> and scoring; the join is not timed). Rows (b')
    and (b'') start both sides from the same input: token lists (kenlm's side times the join) and
    text lines (ours times the split). Both sides get one untimed warm-up call (ours builds its
    hash indexes then; its time is printed), then ``--repeats`` interleaved runs, each after
    gc.collect(), the best of each kept;
(c) Scorer.logprobs rows per second for a batch of 1,000 distinct states (row cache cleared);
(d) peak memory (tracemalloc) of the 5-gram Kneser-Ney estimation.
Throughputs are tokens/s; ratios > 1 mean motionlm is faster.
"""

from __future__ import annotations

import argparse
import contextlib
import gc
import io
import os
import platform
import sys
import tempfile
import time
import tracemalloc

import numpy as np


def generate_corpus(n_tokens: int, *, vocab_size: int = 20000, seed: int = 0) -> list[list[str]]:
    """A Zipfian first-order Markov text (sentences of 5..29 tokens), deterministic for a seed."""
    rng = np.random.default_rng(seed)
    p = 1.0 / np.arange(1, vocab_size + 1) ** 1.1
    p /= p.sum()
    follow_table = rng.choice(vocab_size, size=(vocab_size, 4), p=p)
    uni = rng.choice(vocab_size, size=n_tokens, p=p)
    pick = rng.integers(0, 4, size=n_tokens)
    follow = rng.random(n_tokens) < 0.6
    toks = np.empty(n_tokens, dtype=np.int64)
    prev = 0
    for i in range(n_tokens):  # generator only (not timed)
        prev = follow_table[prev, pick[i]] if follow[i] else uni[i]
        toks[i] = prev
    lens = rng.integers(5, 30, size=n_tokens // 5 + 1)
    cuts = np.cumsum(lens)
    cuts = cuts[cuts < n_tokens]
    words = np.array([f"w{i}" for i in range(vocab_size)])
    return [x.tolist() for x in np.split(words[toks], cuts)]


def timed(fn, *args, **kwargs):
    gc.collect()
    t = time.perf_counter()
    out = fn(*args, **kwargs)
    return out, time.perf_counter() - t


def nltk_fit(order: int, sents):
    from nltk.lm import WittenBellInterpolated
    from nltk.lm.preprocessing import padded_everygram_pipeline

    train, vocab = padded_everygram_pipeline(order, sents)
    lm = WittenBellInterpolated(order)
    lm.fit(train, vocab)
    return lm


def nltk_perplexity_tokens_per_s(lm, order: int, sents, budget_s: float) -> tuple[float, int]:
    from nltk.lm.preprocessing import pad_both_ends
    from nltk.util import ngrams

    n = 0
    t = time.perf_counter()
    for s in sents:
        grams = list(ngrams(pad_both_ends(s, n=order), order))
        for g in grams:
            lm.logscore(g[-1], g[:-1])
        n += len(s) + 1
        if time.perf_counter() - t > budget_s:
            break
    return n / (time.perf_counter() - t), n


def _best_interleaved(fns: dict, repeats: int) -> dict:
    """{name: best wall time} of ``repeats`` rounds, each running every function once (after gc.collect())."""
    best = {k: float("inf") for k in fns}
    for _ in range(repeats):
        for name, fn in fns.items():
            best[name] = min(best[name], timed(fn)[1])
    return best


def _processes_s(cmds: dict[str, list[str]], repeats: int) -> dict[str, float]:
    """{name: best wall time} of running each command as a whole process (output discarded),
    ``repeats`` rounds, each round running every command once (interleaved)."""
    import subprocess

    best = {k: float("inf") for k in cmds}
    for _ in range(repeats):
        for name, cmd in cmds.items():
            t = time.perf_counter()
            subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True)
            best[name] = min(best[name], time.perf_counter() - t)
    return best


def _stdout(cmd: list[str]) -> str:
    import subprocess

    return subprocess.run(cmd, capture_output=True, text=True, check=True).stdout.strip()


def query_rows(lm, test: list[list[str]], tmp: str, repeats: int) -> list[tuple]:
    """(e) the query side on the 5-gram model ``lm``, each against the kenlm module side by side:
    ARPA load, binary load, whole-text scoring, one word given a state, the candidate-set path,
    and the ``motionlm-ngram -ppl`` / ``-help`` processes (SRILM's ``ngram`` too where
    MOTIONLM_SRILM_BIN names its folder)."""
    import kenlm

    from motionlm.lm.ngram import NgramLM
    from motionlm.lm.ngram.binary import read_binary, write_binary
    from motionlm.lm.scoring import perplexity

    rows = []
    arpa, bin_path, text = (os.path.join(tmp, n) for n in ("q5.arpa", "q5.bin", "q5.test"))
    lm.write_arpa(arpa)
    with open(text, "w") as fh:
        fh.write("".join(" ".join(s) + "\n" for s in test))
    write_binary(NgramLM.read_arpa(arpa, order=lm.order), bin_path)
    quiet = contextlib.redirect_stderr(io.StringIO())
    with quiet:
        km = kenlm.Model(arpa)
        best = _best_interleaved({"ours": lambda: NgramLM.read_arpa(arpa, order=lm.order), "kenlm": lambda: kenlm.Model(arpa),
                                  "bin": lambda: read_binary(bin_path)}, max(2, repeats // 2))
    rows.append((f"(e) ARPA load {lm.order}-gram (s)", best["ours"], best["kenlm"], best["kenlm"] / best["ours"],
                 "kenlm.Model(ARPA)", ">= 0.33x"))
    rows.append(("(e) binary model load (s)", best["bin"], best["kenlm"], best["kenlm"] / best["bin"],
                 "kenlm.Model(ARPA)", ">= 1x"))
    model = read_binary(bin_path)
    lines = [" ".join(s) for s in test]
    n_ev = sum(map(len, test)) + len(test)
    perplexity(model, test)
    best = _best_interleaved({"ours": lambda: perplexity(model, test),
                              "kenlm": lambda: sum(km.score(line) for line in lines)}, repeats)
    rows.append((f"(e) scoring {lm.order}-gram (tokens/s)", n_ev / best["ours"], n_ev / best["kenlm"],
                 best["kenlm"] / best["ours"], "kenlm score(line)", ">= 1x"))
    # one word given a state: the (state, token) pairs of the held-out text
    V = model.vocab
    pairs = []
    for s in test:
        st = model.initial_state()
        for w in s + ["</s>"]:
            t = V.get(w, V.unk_id)
            pairs.append((st, t))
            st = model.advance(st, t)

    def base_score():  # kenlm's single-word path, chained along the text (its out-state is its next in-state)
        a, b = kenlm.State(), kenlm.State()
        tot = 0.0
        for s in test:
            km.BeginSentenceWrite(a)
            for w in s:
                tot += km.BaseScore(a, w, b)
                a, b = b, a
            tot += km.BaseScore(a, "</s>", b)
        return tot

    best = _best_interleaved({"ours": lambda: sum(model.logprob(s, t) for s, t in pairs), "kenlm": base_score}, repeats)
    q = len(pairs)
    rows.append(("(e) logprob(state, word) (q/s)", q / best["ours"], q / best["kenlm"],
                 best["kenlm"] / best["ours"], "kenlm BaseScore", ">= 0.5x"))
    states = list(dict.fromkeys(s for s, _ in pairs))[:1000]
    rng = np.random.default_rng(0)
    cands = rng.choice(len(V), size=16, replace=False)

    def cand():
        model._lp_cache.clear()  # noqa: SLF001
        return model.logprobs(states, candidates=cands)

    best.update(_best_interleaved({"cand": cand}, repeats))
    qc = len(states) * len(cands)
    rows.append((f"(e) logprobs({len(states)} states, 16 candidates) (q/s)", qc / best["cand"], q / best["kenlm"],
                 best["kenlm"] / best["cand"] * qc / q, "kenlm BaseScore", ">= 0.5x"))
    # whole processes, interleaved (A B A B ...: the machine's load falls on every side alike)
    ngram = [sys.executable, "-c", "import sys; from motionlm.lm.ngram.cli import ngram_main; sys.exit(ngram_main())"]
    kscript = ("import sys, kenlm; m = kenlm.Model(sys.argv[1]); "
               "print(sum(m.score(l.strip()) for l in open(sys.argv[2])))")
    reps = max(3, repeats // 2)
    cmds = {"bin": ngram + ["-order", str(lm.order), "-lm", bin_path, "-ppl", text],
            "arpa": ngram + ["-order", str(lm.order), "-lm", arpa, "-ppl", text],
            "kenlm": [sys.executable, "-c", kscript, arpa, text],
            "py": [sys.executable, "-c", "pass"], "np": [sys.executable, "-c", "import numpy"], "help": ngram + ["-help"]}
    srilm = os.environ.get("MOTIONLM_SRILM_BIN")
    sng = os.path.join(srilm, "ngram") if srilm else None
    if sng:
        if not os.access(sng, os.X_OK):
            raise SystemExit(f"MOTIONLM_SRILM_BIN={srilm}: no executable 'ngram' there")
        cmds["srilm"] = [sng, "-order", str(lm.order), "-lm", arpa, "-ppl", text]
        cmds["srilm_help"] = [sng, "-help"]
    t = _processes_s(cmds, reps)
    t_bin, t_arpa, t_k, t_py, t_np, t_help = (t[k] for k in ("bin", "arpa", "kenlm", "py", "np", "help"))
    if sng:
        t_s, t_sh = t["srilm"], t["srilm_help"]
        out = {k: _stdout(cmds[k]) for k in ("bin", "arpa", "srilm")}
        same = out["bin"] == out["srilm"] and out["arpa"] == out["srilm"]
        print(f"(e) -ppl output of the binary and ARPA paths {'identical to' if same else 'DIFFERS from'} SRILM's: "
              + " | ".join(out["srilm"].split("\n")))
        rows.append(("(e) ngram -ppl process, binary model (s)", t_bin, t_s, t_s / t_bin, "SRILM ngram -ppl", ">= 0.5x"))
        rows.append(("(e) ngram -ppl process, ARPA model (s)", t_arpa, t_s, t_s / t_arpa, "SRILM ngram -ppl", ">= 0.5x"))
        rows.append(("(e) ngram -help process (s)", t_help, t_sh, t_sh / t_help, "SRILM ngram -help", "<= 0.05 s"))
    else:
        print("(e) SRILM rows skipped: set MOTIONLM_SRILM_BIN to the folder holding SRILM's ngram")
        rows.append(("(e) ngram -help process (s)", t_help, t_py, t_py / t_help, "python -c pass", "<= 0.05 s"))
    rows.append(("(e) ngram -ppl process, binary model (s)", t_bin, t_k, t_k / t_bin, "python + kenlm module", "-"))
    rows.append(("(e) ngram -ppl process, ARPA model (s)", t_arpa, t_k, t_k / t_arpa, "python + kenlm module", "-"))
    print(f"(e) process floors: python -c pass {t_py:.3f} s, python -c 'import numpy' {t_np:.3f} s")
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="~200k training tokens instead of ~1M")
    ap.add_argument("--tokens", type=int, default=None, help="training tokens (overrides --quick)")
    ap.add_argument("--repeats", type=int, default=7, help="timed perplexity runs per side in (b) (best kept)")
    ap.add_argument("--big", action="store_true", help="the issue's 10M-token corpus (default ~1M)")
    ap.add_argument("--query-only", action="store_true", help="only (e), the query side, on the 5-gram WB model")
    ap.add_argument("--estimation", action="store_true",
                    help="also run benchmarks/ngram_estimation_bench.py (ngram-count vs SRILM's, whole processes)")
    args = ap.parse_args(argv)
    n_train = args.tokens or (200_000 if args.quick else 10_000_000 if args.big else 1_000_000)
    n_test = 50_000

    from motionlm.lm.ngram import NgramLM, estimate
    from motionlm.lm.scoring import perplexity

    print(f"motionlm n-gram benchmark: {platform.processor() or platform.machine()}, python {platform.python_version()}, "
          f"numpy {np.__version__}, {os.cpu_count()} cpus")
    sents = generate_corpus(n_train + n_test, vocab_size=50_000, seed=0)  # the 50k-word vocabulary
    cut, acc = 0, 0
    while acc < n_train:
        acc += len(sents[cut])
        cut += 1
    train, test = sents[:cut], sents[cut:]
    n_tr = sum(map(len, train))
    n_te = sum(map(len, test)) + len(test)  # scored events (words + </s>)
    print(f"corpus: {n_tr} training tokens in {len(train)} sentences, {n_te} held-out events, "
          f"{len(set(w for s in train for w in s))} word types\n")

    rows = []
    if args.query_only:
        with tempfile.TemporaryDirectory() as tmp:
            rows = query_rows(estimate(train, order=5, smoothing="wb"), test, tmp, args.repeats)
        _print_rows(rows)
        return 0

    # (a) estimation
    ours = {}
    for order in (3, 5):
        for method in ("wb", "kn"):
            lm, dt = timed(estimate, train, order=order, smoothing=method)
            ours[(order, method)] = (lm, dt)
    for order in (3, 5):
        _, dt_nltk = timed(nltk_fit, order, train)
        for method in ("wb", "kn"):
            dt = ours[(order, method)][1]
            rows.append((f"(a) estimate {order}-gram {method.upper()} (s)", dt, dt_nltk, dt_nltk / dt, "nltk.lm fit", ">= 10x"))
    nltk_lm3 = nltk_fit(3, train)

    # (b) perplexity
    tmp = tempfile.mkdtemp()
    arpa = os.path.join(tmp, "wb3.arpa")
    ours[(3, "wb")][0].write_arpa(arpa)
    model, dt_read = timed(NgramLM.read_arpa, arpa, order=3)
    res, dt_first = timed(perplexity, model, test)  # the first call also builds the hash indexes
    nltk_tps, nltk_n = nltk_perplexity_tokens_per_s(nltk_lm3, 3, test, budget_s=10.0)
    try:
        import kenlm
    except ImportError:
        kenlm = None
        print("kenlm module not installed: skipping the kenlm comparison")
    if kenlm is None:
        dt = min(timed(perplexity, model, test)[1] for _ in range(args.repeats))
        rows.append(("(b) perplexity 3-gram WB (tokens/s)", n_te / dt, nltk_tps, n_te / dt / nltk_tps,
                     f"nltk.lm WB logscore ({nltk_n} tok)", ">= 100x"))
    else:
        with contextlib.redirect_stderr(io.StringIO()):
            km, dt_kload = timed(kenlm.Model, arpa)
        lines = [" ".join(s) for s in test]  # the held-out text as kenlm takes it (one string a sentence)

        def kenlm_lines():  # kenlm's own C++ tokenising, vocabulary hashing, <s>/</s> and scoring
            return sum(km.score(line) for line in lines)

        def kenlm_tokens():  # from the same token lists as ours: the join is kenlm's string handling
            return sum(km.score(" ".join(s)) for s in test)

        def ours_lines():  # from the same text lines as kenlm: the split is ours
            return perplexity(model, [line.split() for line in lines])

        kenlm_lines()  # warm-up, as ours had its first call
        # interleaved repeats, each after gc.collect(); the best of each (this machine is shared)
        best = {k: float("inf") for k in ("ours", "ours_lines", "kenlm", "kenlm_tokens")}
        for _ in range(args.repeats):
            for name, fn in (("ours", lambda: perplexity(model, test)), ("kenlm", kenlm_lines),
                             ("kenlm_tokens", kenlm_tokens), ("ours_lines", ours_lines)):
                out, dt = timed(fn)
                best[name] = min(best[name], dt)
                if name == "kenlm":
                    total_k = out
        tps = {k: n_te / v for k, v in best.items()}
        rows.append(("(b) perplexity 3-gram WB (tokens/s)", tps["ours"], nltk_tps, tps["ours"] / nltk_tps,
                     f"nltk.lm WB logscore ({nltk_n} tok)", ">= 100x"))
        rows.append(("(b) perplexity 3-gram WB (tokens/s)", tps["ours"], tps["kenlm"], tps["ours"] / tps["kenlm"],
                     "kenlm score(line), lines", ">= 0.5x"))
        rows.append(("(b') same token lists in (+ join for kenlm)", tps["ours"], tps["kenlm_tokens"],
                     tps["ours"] / tps["kenlm_tokens"], "kenlm score(' '.join(s))", "-"))
        rows.append(("(b'') same text lines in (+ split for ours)", tps["ours_lines"], tps["kenlm"],
                     tps["ours_lines"] / tps["kenlm"], "kenlm score(line)", "-"))
        print(f"(b) best of {args.repeats} interleaved runs: ours {best['ours'] * 1e3:.1f} ms "
              f"(first call, building the hash indexes: {dt_first * 1e3:.0f} ms), kenlm {best['kenlm'] * 1e3:.1f} ms; "
              f"model load: read_arpa {dt_read:.2f} s, kenlm.Model {dt_kload:.2f} s")
        print(f"logprob check: ours {res.logprob:.4f} (OOVs {res.oovs}), kenlm (OOVs as <unk>) {total_k:.4f}")

    # (c) logprobs rows per second, for this corpus's 5-gram and for a pose-sized vocabulary
    small = generate_corpus(60_000, vocab_size=111, seed=1)
    for lm5 in (ours[(5, "kn")][0], estimate(small, order=5, smoothing="wb")):
        states = []
        for s in (train if len(lm5.vocab) > 1000 else small):
            st = lm5.initial_state()
            for w in s:
                st = lm5.advance(st, lm5.vocab.id(w))
                states.append(st)
            if len(set(states)) >= 1000:
                break
        batch = list(dict.fromkeys(states))[:1000]
        lm5._lp_cache.clear()  # noqa: SLF001 - measure the computation, not the cache
        _, dt = timed(lm5.logprobs, batch)
        _, dt_cached = timed(lm5.logprobs, batch)
        rows.append((f"(c) logprobs rows/s, {len(batch)} states, V={len(lm5.vocab)}", len(batch) / dt,
                     len(batch) / dt_cached, float("nan"), "same batch again (cached)", "-"))

    # (d) peak memory of the 5-gram estimation
    ours_5wb = ours[(5, "wb")][0]
    del ours
    gc.collect()
    tracemalloc.start()
    estimate(train, order=5, smoothing="kn")
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    try:
        import resource

        rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    except ImportError:  # pragma: no cover
        rss = float("nan")

    rows += query_rows(ours_5wb, test, tmp, args.repeats)
    _print_rows(rows)
    print(f"{'(d) peak memory 5-gram KN estimation (MB)':44s} {peak / 2**20:12.1f} {'':12s} {'':8s}   "
          f"{'(process max RSS %.0f MB)' % rss:28s} <= 2048")
    if args.estimation:  # SRILM rows where MOTIONLM_SRILM_BIN names its binaries, else skipped with a note
        print()
        sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
        from ngram_estimation_bench import main as estimation_main

        estimation_main(["--tokens", str(n_train)])
    return 0


def _print_rows(rows: list[tuple]) -> None:
    print()
    print(f"{'measure':48s} {'motionlm':>12s} {'peer':>12s} {'ratio':>8s}  {'peer':28s} target")
    for name, a, b, r, peer, target in rows:
        ratio = (f"{r:8.2f}x" if r < 10 else f"{r:8.1f}x") if r == r else f"{'-':>9s}"
        print(f"{name:48s} {a:12.4g} {b:12.4g} {ratio}  {peer:28s} {target}")


if __name__ == "__main__":
    sys.exit(main())
