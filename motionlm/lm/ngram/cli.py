"""SRILM-style command lines: ``motionlm-ngram-count`` (ngram-count) and ``motionlm-ngram`` (ngram).

They take SRILM's own flags, so an SRILM user's scripts switch by name:

    motionlm-ngram-count -order 3 -wbdiscount -text train.txt -lm lm.arpa [-debug 1]
    motionlm-ngram-count -read counts.txt -order 3 -kndiscount -interpolate -prune 1e-5 -lm lm.arpa.gz
    motionlm-ngram -order 3 -lm lm.arpa -ppl test.txt [-debug 2]
    motionlm-ngram -lm a.arpa -mix-lm b.arpa -lambda 0.3 [-bayes 0] -ppl test.txt | -write-lm mix.arpa

Files: ``-`` is standard input (``-text``, ``-read``, ``-ppl``, ``-lm`` of ngram) or standard
output (``-lm`` of ngram-count, ``-write``, ``-write-lm``, ``-write-vocab``); gzip inputs are read
transparently and a ``.gz`` output name is compressed, as SRILM does.

Exit status: 0 on success, 1 when estimation or input fails (SRILM's message on stderr, no output
file left behind), 2 for a usage error (unknown flag, missing or out-of-range value). Unknown
options are refused (SRILM only warns about them): a misspelt flag must not silently run
another experiment.
"""

from __future__ import annotations

import math
import sys

from motionlm.errors import MotionLMError

# -help answers before numpy, re (with enum: 10-25 ms of a 20-70 ms start) or functools is imported:
# each is imported where a flag or the work needs it (tests/test_ngram_cli.py checks sys.modules)

MAX_ORDER = 9  # SRILM's maxorder (counts.MAX_ORDER; not imported here: -help must not load numpy)
MAX_GTMAX = 10_000  # Good-Turing maximum counts above this are refused (SRILM would loop over them)
MAX_MIX = 9  # -mix-lm, -mix-lm2 .. -mix-lm9

COUNT_USAGE = """usage: motionlm-ngram-count (-text FILE | -read COUNTS) [-lm OUT.arpa] [options]
  -order N            n-gram order (default 3, at most 9)
  -text FILE          training text, one sentence per line (- for stdin, .gz read transparently)
  -read FILE          read n-gram counts ('w1 ... wk<TAB>count' lines, as -write writes them)
  -lm FILE            write the ARPA back-off model to FILE (- for stdout, FILE.gz compressed)
  -write FILE         write the n-gram counts to FILE
  -write-vocab FILE   write the vocabulary to FILE (sorted, with SRILM's special words)
  -vocab FILE         fixed vocabulary (first word of each line); other training words become <unk>
  -limit-vocab        with -read and -vocab: skip n-grams with words outside the vocabulary
  -unk                open vocabulary: <unk> is a word of the model
  -wbdiscount[N]      Witten-Bell discounting (all orders, or order N)
  -kndiscount[N]      modified Kneser-Ney discounting
  -ukndiscount[N]     original (unmodified) Kneser-Ney discounting
  -cdiscount[N] D     absolute discounting: subtract D (0..1) from every count
  -addsmooth[N] D     additive smoothing: add D to every count
  -interpolate[N]     interpolate with the lower order (WB, KN, UKN, cdiscount)
  -gtNmin K           minimum count of N-grams (default 1 for N <= 2, else 2)
  -gtNmax K           Good-Turing maximum count (default 1 for unigrams, else 7)
  -prune T            relative-entropy pruning threshold (Stolcke), after estimation
  -minprune N         prune only n-grams of order >= N (default 2)
  -debug N            0, or 1 to print the discount statistics
"""

PPL_USAGE = """usage: motionlm-ngram -lm FILE.arpa [-ppl TEXT] [-write-lm OUT.arpa] [options]
  -order N            n-gram order used (default 3: higher n-grams are skipped)
  -lm FILE            the ARPA back-off model (- for stdin, .gz read transparently) or a
                      binary model written by -write-bin (told apart by its first bytes)
  -ppl FILE           text to score, one sentence per line (- for stdin)
  -unk                open vocabulary: score unknown words as <unk> (a model that gives <unk>
                      a probability is read as open without it, as SRILM reads it)
  -mix-lm FILE        mix with a second ARPA model (-mix-lm2 .. -mix-lm9 for more)
  -lambda L           weight of the main model (-lm) in the mixture (default 0.5)
  -mix-lambdaN L      weight of -mix-lmN (N >= 2); -mix-lm gets what is left
  -bayes 0            mix dynamically, word by word (default: merge into one back-off model)
  -prune T            relative-entropy pruning of the (mixed) model
  -minprune N         prune only n-grams of order >= N (default 2)
  -write-lm FILE      write the (mixed, pruned) model as ARPA (- for stdout, .gz compressed)
  -write-bin FILE     write the (mixed, pruned) model as a binary model file (memory-mapped on load)
  -bin-cache DIR      keep a binary model of every ARPA -lm/-mix-lm file in DIR, keyed by the
                      file's SHA-256 and the order (the first run writes it, later runs map it)
  -debug N            0 summary, 1 per sentence, 2 per word
"""


class _Usage(Exception):
    pass


def _take(argv: list[str], i: int, flag: str) -> str:
    if i + 1 >= len(argv):
        raise _Usage(f"option {flag} requires a value")
    return argv[i + 1]


def _fullmatch(pattern: str, text: str):
    """``re.fullmatch``, with ``re`` imported on first use (not by -help)."""
    import re

    return re.fullmatch(pattern, text)


def _int(value: str, flag: str, lo: int | None = None, hi: int | None = None) -> int:
    if not _fullmatch(r"[+-]?\d{1,30}", value.strip()):
        raise _Usage(f"option {flag}: {value!r} is not an integer")
    v = int(value)
    if (lo is not None and v < lo) or (hi is not None and v > hi):
        raise _Usage(f"option {flag}: {v} is out of range: expected {lo}..{hi}")
    return v


def _float(value: str, flag: str, lo: float | None = None, hi: float | None = None) -> float:
    try:
        v = float(value)
    except ValueError:
        raise _Usage(f"option {flag}: {value!r} is not a number") from None
    if "_" in value or not math.isfinite(v):
        raise _Usage(f"option {flag}: {value!r} is not a finite number")
    if (lo is not None and v < lo) or (hi is not None and v > hi):
        want = f"{lo:g}..{hi:g}" if hi is not None else f">= {lo:g}"
        raise _Usage(f"option {flag}: {v:g} is out of range: expected {want}")
    return v


def parse_count_args(argv: list[str]) -> dict:
    """Parse ngram-count's flags into estimate() arguments plus file names."""
    o = {"order": 3, "text": None, "read": None, "lm": None, "write": None, "vocab": None, "write-vocab": None,
         "unk": False, "limit-vocab": False, "debug": 0, "prune": 0.0, "minprune": 2,
         "method": {}, "interp": {}, "gtmin": {}, "gtmax": {}, "const": {}}
    i = 0
    while i < len(argv):
        a = argv[i]
        if a in ("-help", "--help", "-h"):
            raise _Usage("")
        if a == "-order":
            # bounded here, before any table is sized by it; out of range is SRILM's failure (exit 1)
            o["order"] = _int(_take(argv, i, a), a); i += 2; continue
        if a in ("-text", "-lm", "-write", "-vocab", "-read", "-write-vocab"):
            o[a[1:]] = _take(argv, i, a); i += 2; continue
        if a == "-debug":
            o["debug"] = _int(_take(argv, i, a), a, 0, 1); i += 2; continue
        if a in ("-unk", "-limit-vocab"):
            o[a[1:]] = True; i += 1; continue
        if a == "-prune":
            o["prune"] = _float(_take(argv, i, a), a, 0.0); i += 2; continue
        if a == "-minprune":
            o["minprune"] = _int(_take(argv, i, a), a, 0, MAX_ORDER); i += 2; continue
        m = _fullmatch(r"-(wb|kn|ukn)discount(\d?)", a)
        if m:
            _set_method(o, m.group(1), int(m.group(2) or 0))
            i += 1; continue
        m = _fullmatch(r"-(cdiscount|addsmooth)(\d?)", a)
        if m:
            n = int(m.group(2) or 0)
            _set_method(o, m.group(1), n)
            hi = 1.0 if m.group(1) == "cdiscount" else 1e6
            o["const"][n] = _float(_take(argv, i, a), a, 0.0, hi)
            i += 2; continue
        m = _fullmatch(r"-interpolate(\d?)", a)
        if m:
            o["interp"][int(m.group(1) or 0)] = True
            i += 1; continue
        m = _fullmatch(r"-gt(\d?)(min|max)", a)
        if m:
            hi = MAX_GTMAX if m.group(2) == "max" else 10**12
            val = _int(_take(argv, i, a), a, 0, hi)
            if m.group(1):  # -gtmin/-gtmax without N apply to orders above 9 only: nothing here
                o["gt" + m.group(2)][int(m.group(1))] = val
            i += 2; continue
        raise _Usage(f"unknown option {a!r}")
    if o["text"] is None and o["read"] is None:
        raise _Usage("no training text: give -text FILE (or -read COUNTS)")
    if o["text"] is not None and o["read"] is not None:
        raise _Usage("give -text FILE or -read COUNTS, not both")
    return o


def _set_method(o: dict, meth: str, n: int) -> None:
    """SRILM refuses two discounting methods for one order (or two defaults)."""
    prev = o["method"].get(n)
    if prev is not None and prev != meth:
        where = f"order {n}" if n else "the default"
        raise _Usage(f"conflicting discounting options for {where}: {prev} and {meth}")
    o["method"][n] = meth


def _resolve(o: dict) -> tuple[dict, dict, dict]:
    """Per-order method, interpolation and discount constant (SRILM: an order without its own flag
    inherits the default flag, else Good-Turing)."""
    n = o["order"]
    smoothing, interp, const = {}, {}, {}
    for k in range(1, n + 1):
        own = o["method"].get(k)
        smoothing[k] = own or o["method"].get(0) or "gt"
        interp[k] = bool(o["interp"].get(k) or o["interp"].get(0))
        src = k if own else 0
        if smoothing[k] in ("cdiscount", "addsmooth"):
            const[k] = o["const"][src]
    return smoothing, interp, const


def _parse_or_usage(parse, argv, prog: str, usage: str):
    """(options, None), or (None, exit status) after printing the usage text: 0 for -help, 2 for a
    usage error (its message first)."""
    try:
        return parse(list(argv)), None
    except _Usage as e:
        if str(e):
            print(f"{prog}: {e}", file=sys.stderr)
        print(usage, file=sys.stderr, end="")
        return None, (0 if not str(e) else 2)


# warnings SRILM's discount estimators print whatever the debug level (Discount.cc: cerr)
_ALWAYS = (r"^(warning: no singleton counts|warning: count of count \d+ is zero|GT discounting disabled|"
           r"warning: discount coeff \d+ is out of range)")


def _always(line: str) -> bool:
    """Whether ``line`` is one of the warnings ngram-count prints at every debug level (:data:`_ALWAYS`)."""
    import re

    return re.match(_ALWAYS, line) is not None


def _pipe_safe(main):
    """``... -lm - | head``: a reader that closes the pipe ends the command quietly with 141 (as a
    shell reports SIGPIPE), not with a BrokenPipeError traceback."""
    def run(argv: list[str] | None = None) -> int:
        try:
            return main(argv)
        except BrokenPipeError:
            import os

            try:
                devnull = os.open(os.devnull, os.O_WRONLY)
                os.dup2(devnull, sys.stdout.fileno())
            except (OSError, ValueError, AttributeError):
                pass
            return 141

    # functools.wraps by hand (functools is not imported by -help)
    run.__name__, run.__qualname__, run.__doc__, run.__wrapped__ = main.__name__, main.__qualname__, main.__doc__, main
    return run


@_pipe_safe
def ngram_count_main(argv: list[str] | None = None) -> int:
    """``motionlm-ngram-count``: estimate an ARPA model with ngram-count's flags and semantics."""
    o, rc = _parse_or_usage(parse_count_args, sys.argv[1:] if argv is None else argv, "motionlm-ngram-count", COUNT_USAGE)
    if o is None:
        return rc
    err = sys.stderr
    if not 1 <= o["order"] <= MAX_ORDER:
        print(f"motionlm-ngram-count: -order {o['order']}: order={o['order']} is outside 1..{MAX_ORDER} (SRILM's maximum)", file=err)
        return 1
    from motionlm.lm import _kernels
    from motionlm.lm.ngram.arpa import _gc_paused

    _kernels.return_freed_memory()  # a process of bulk arrays: freed ones go back to the system (the peak stays the live peak)
    with _gc_paused():  # big arrays and strings, no cycles: the collector's passes would only churn
        return _ngram_count(o, err)


def _ngram_count(o: dict, err) -> int:
    """ngram_count_main's work, once the arguments are read (returns the exit status)."""
    from motionlm.lm.ngram.counts import count_text, read_counts, read_vocab, write_counts, write_vocab
    from motionlm.lm.ngram.estimation import estimate_counts

    try:
        vocab = read_vocab(o["vocab"]) if o["vocab"] else None
        if o["read"] is not None:
            counts = read_counts(o["read"], o["order"], vocab_words=vocab, limit_vocab=o["limit-vocab"])
            stats = None
        else:
            counts, stats = count_text(o["text"], o["order"], vocab)
            if not stats.sentences:
                print(f"motionlm-ngram-count: {o['text']}: no training sentences: every line is empty", file=err)
                return 1
        if o["debug"] >= 1 and stats is not None:
            print(f"{o['text']}: line {stats.lines}: {stats.sentences} sentences, {stats.words} words, {counts.oovs} OOVs",
                  file=err)
            print("0 zeroprobs, logprob= 0 ppl= 1 ppl1= 1", file=err)
        if o["write-vocab"]:
            write_vocab(counts.vocab.tokens, o["write-vocab"])
        if o["write"]:
            write_counts(counts, o["write"])
        if not o["lm"]:
            return 0
        smoothing, interp, const = _resolve(o)
        for k in range(1, o["order"] + 1):
            if interp[k] and smoothing[k] in ("gt", "addsmooth"):
                print(f"motionlm-ngram-count: warning: -interpolate has no effect on {k}-grams: "
                      f"{'Good-Turing' if smoothing[k] == 'gt' else 'additive smoothing'} has no lower-order weight", file=err)
        cutoffs = dict(o["gtmin"]) if o["gtmin"] else "default"
        log: list[str] = []
        try:
            held, counts = [counts], None  # estimate_counts empties the list: each order's counts go once read
            lm = estimate_counts(held, order=o["order"], smoothing=smoothing, interpolate=interp, cutoffs=cutoffs,
                                 gtmax=o["gtmax"] or None, unk=o["unk"], log=log,
                                 cdiscount={k: v for k, v in const.items() if smoothing[k] == "cdiscount"} or None,
                                 addsmooth={k: v for k, v in const.items() if smoothing[k] == "addsmooth"} or None)
        except MotionLMError as e:
            if getattr(e, "srilm_message", None):
                lines = log if o["debug"] >= 1 else [ln for ln in log if _always(ln)] + [
                    e.srilm_message, f"error in discount estimator for order {e.order}"]
                for ln in lines:
                    print(ln, file=err)
            else:
                print(f"motionlm-ngram-count: {e}", file=err)
            return 1
        for ln in log if o["debug"] >= 1 else (ln for ln in log if _always(ln)):
            print(ln, file=err)
        if o["prune"] > 0:
            from motionlm.lm.ngram.prune import prune

            lm = prune(lm, o["prune"], min_order=o["minprune"])
        if o["debug"] >= 1:
            for k, c in lm.ngram_counts().items():
                print(f"writing {c} {k}-grams", file=err)
        err.flush()
        lm.write_arpa(o["lm"])
    except BrokenPipeError:
        raise
    except (MotionLMError, OSError) as e:
        print(f"motionlm-ngram-count: {e}", file=err)
        return 1
    return 0


def parse_ppl_args(argv: list[str]) -> dict:
    o = {"order": 3, "lm": None, "ppl": None, "unk": False, "debug": 0, "prune": 0.0, "minprune": 2,
         "write-lm": None, "write-bin": None, "bin-cache": None, "mix": {}, "lambda": {}, "bayes": None}
    i = 0
    while i < len(argv):
        a = argv[i]
        if a in ("-help", "--help", "-h"):
            raise _Usage("")
        if a == "-order":
            o["order"] = _int(_take(argv, i, a), a); i += 2; continue
        if a == "-debug":
            v = _int(_take(argv, i, a), a, 0)
            if v > 2:
                raise _Usage(f"option -debug: {v}: levels 0 (summary), 1 (per sentence) and 2 (per word) are implemented; "
                             "SRILM's 3 and 4 (probability sums, per-word timing) are not")
            o["debug"] = v; i += 2; continue
        if a in ("-lm", "-ppl", "-write-lm", "-write-bin", "-bin-cache"):
            o[a[1:]] = _take(argv, i, a); i += 2; continue
        if a == "-unk":
            o["unk"] = True; i += 1; continue
        if a == "-prune":
            o["prune"] = _float(_take(argv, i, a), a, 0.0); i += 2; continue
        if a == "-minprune":
            o["minprune"] = _int(_take(argv, i, a), a, 0, MAX_ORDER); i += 2; continue
        if a == "-bayes":
            v = _int(_take(argv, i, a), a, 0)
            if v != 0:
                raise _Usage(f"option -bayes {v}: only -bayes 0 (a dynamic mixture with fixed weights) is implemented; "
                             "posterior weights from a context of length > 0 are not")
            o["bayes"] = v; i += 2; continue
        m = _fullmatch(r"-mix-lm(\d?)", a)
        if m:
            n = int(m.group(1) or 1)
            if n < 1:
                raise _Usage(f"unknown option {a!r}")
            o["mix"][n] = _take(argv, i, a); i += 2; continue
        if a == "-lambda":
            o["lambda"][1] = _float(_take(argv, i, a), a, 0.0, 1.0); i += 2; continue
        m = _fullmatch(r"-mix-lambda(\d)", a)
        if m and int(m.group(1)) >= 2:
            o["lambda"][int(m.group(1))] = _float(_take(argv, i, a), a, 0.0, 1.0); i += 2; continue
        raise _Usage(f"unknown option {a!r}")
    if o["lm"] is None:
        raise _Usage("no model: give -lm FILE.arpa")
    if o["ppl"] is None and o["write-lm"] is None and o["write-bin"] is None:
        raise _Usage("nothing to do: give -ppl TEXT, -write-lm OUT or -write-bin OUT")
    if o["write-bin"] == "-":
        raise _Usage("-write-bin needs a file name: a binary model is memory-mapped, not streamed")
    for n in o["lambda"]:
        if n >= 2 and n not in o["mix"]:
            raise _Usage(f"-mix-lambda{n} without -mix-lm{n}")
    if o["mix"] and 1 not in o["mix"]:
        raise _Usage("-mix-lm2 .. -mix-lm9 need -mix-lm first")
    stdin = [f"-{k}" for k in ("lm", "ppl") if o[k] == "-"] + [f"-mix-lm{n if n > 1 else ''}" for n, f in o["mix"].items() if f == "-"]
    if len(stdin) > 1:
        raise _Usage(f"{' and '.join(stdin)} all read standard input ('-'); it can be read only once")
    if o["bayes"] is not None and not o["mix"]:
        raise _Usage("-bayes needs -mix-lm")
    if o["bayes"] is not None and (o["write-lm"] is not None or o["write-bin"] is not None):
        raise _Usage("-bayes 0 mixes word by word and has no single back-off model to write; drop -bayes to merge")
    return o


def _mixture_weights(o: dict) -> list[float]:
    """SRILM's weights: -lambda for -lm, -mix-lambdaN for -mix-lmN (N >= 2), the rest for -mix-lm."""
    main = o["lambda"].get(1, 0.5)
    extra = [o["lambda"].get(n, 0.0) for n in sorted(o["mix"]) if n >= 2]
    if 1.0 - main - sum(extra) < -1e-9:
        raise _Usage(f"mixture weights {main:g} + {' + '.join(f'{x:g}' for x in extra)} exceed 1")
    from motionlm.lm.ngram.mix import srilm_mix_weights

    return srilm_mix_weights(main, extra)


@_pipe_safe
def ngram_main(argv: list[str] | None = None) -> int:
    """``motionlm-ngram``: SRILM's ``ngram`` for -ppl, -write-lm, -prune and -mix-lm."""
    o, rc = _parse_or_usage(parse_ppl_args, sys.argv[1:] if argv is None else argv, "motionlm-ngram", PPL_USAGE)
    if o is None:
        return rc
    out, err = sys.stdout, sys.stderr
    if not 1 <= o["order"] <= MAX_ORDER:
        print(f"motionlm-ngram: -order {o['order']}: expected 1..{MAX_ORDER}", file=err)
        return 1
    try:
        weights = _mixture_weights(o) if o["mix"] else None
    except _Usage as e:
        print(f"motionlm-ngram: {e}", file=err)
        print(PPL_USAGE, file=err, end="")
        return 2
    from motionlm.lm.ngram.binary import load_model
    from motionlm.lm.ngram.counts import PAUSE, read_text_lines

    try:
        lm = load_model(o["lm"], o["order"], unk=o["unk"] or None, cache_dir=o["bin-cache"])
        if o["debug"] >= 1:
            for k, c in lm.file_counts.items():
                print(f"reading {c} {k}-grams", file=err)
        components = [lm]
        for n in sorted(o["mix"]):
            components.append(load_model(o["mix"][n], o["order"], unk=o["unk"] or None, cache_dir=o["bin-cache"]))
        if len(components) > 1:
            if o["bayes"] is None:
                from motionlm.lm.ngram.mix import merge_static

                lm = merge_static(components, weights, order=o["order"])
            else:
                from motionlm.lm.ngram.mix import dynamic_mixture

                lm = dynamic_mixture(components, weights)
        if o["prune"] > 0:
            if o["bayes"] is not None:
                raise MotionLMError("-prune needs a back-off model; a -bayes 0 mixture has none (drop -bayes)")
            from motionlm.lm.ngram.prune import prune

            lm = prune(lm, o["prune"], min_order=o["minprune"])
        if o["ppl"] is not None:
            raw, sents = read_text_lines(o["ppl"])
    except (MotionLMError, OSError) as e:
        print(f"motionlm-ngram: {e}", file=err)
        return 1
    err.flush()
    if o["ppl"] is not None:
        # SRILM deletes the pause word from -ppl input (not a word, not an OOV, not context);
        # only the -debug echo of the sentence still shows it
        sents = [[w for w in s if w != PAUSE] for s in sents] if any(PAUSE in s for s in sents) else sents
        _print_ppl(lm, raw, sents, o, out)
    if o["write-lm"] is not None or o["write-bin"] is not None:
        try:
            if o["write-lm"] is not None:
                lm.write_arpa(o["write-lm"])
            if o["write-bin"] is not None:
                from motionlm.lm.ngram.binary import write_binary

                write_binary(lm, o["write-bin"])
        except BrokenPipeError:
            raise
        except (MotionLMError, OSError) as e:
            print(f"motionlm-ngram: {e}", file=err)
            return 1
    return 0


def _print_ppl(lm, raw, sents, o: dict, out) -> None:
    """The -ppl output: the summary, and per sentence (-debug 1) and per word (-debug 2)."""
    from motionlm.lm.scoring import PerplexityResult, perplexity

    res = perplexity(lm, sents, per_token=o["debug"] >= 1)
    if o["debug"] >= 1:
        tags = _ngram_tags(lm, sents) if o["debug"] >= 2 else None
        ti = 0
        for si, (echo, s) in enumerate(zip(raw, sents)):
            print(" ".join(echo), file=out)
            recs = res.tokens[ti:ti + len(s) + 1]  # this sentence's words and </s>
            ti += len(s) + 1
            if tags is not None:
                _print_words(lm.vocab, s, recs, tags[si], out)
            # the sentence's own summary, from its scores (fsum: the exact sum perplexity() takes)
            one = PerplexityResult(1, len(s), sum(r.kind == "oov" for r in recs), sum(r.kind == "zeroprob" for r in recs),
                                   math.fsum(r.log10_prob for r in recs if r.kind == "ok"))
            line = one.srilm_summary("x").split(": ", 1)[1]
            print(line, file=out)
            print("", file=out)
    print(res.srilm_summary(o["ppl"]), file=out)


def _ngram_tags(lm, sents) -> list[list[tuple]]:
    """Per sentence and token, the n-gram length each model used (``-debug 2``'s ``[Ngram]``; one
    per component of a ``-bayes 0`` mixture, as SRILM's BayesMix prints them)."""
    from motionlm.lm.mixture import MixtureScorer
    from motionlm.lm.ngram.mix import mixture_token_tags, ngram_orders_used

    if isinstance(lm, MixtureScorer):
        return mixture_token_tags(lm, sents)
    return [[(n,) for n in row] for row in ngram_orders_used(lm, sents)]


def _print_words(vocab, s, recs, tags, out) -> None:
    """``-debug 2``: one line per scored word, ``p( w | h ...) = [Ngram] p [ log10 p ]``."""
    from motionlm.lm.ngram.mix import format_tags
    from motionlm.lm.scoring import EOS

    prev = "<s>"
    for j, (w, rec) in enumerate(zip(list(s) + [EOS], recs)):
        shown = w if w in vocab else "<unk>"
        where = f"{prev} ...)" if j else f"{prev} )"
        lp = rec.log10_prob
        p = 0.0 if not math.isfinite(lp) else math.exp(lp * math.log(10.0))
        print(f"\tp( {shown} | {where} \t= {format_tags(tags[j])} {p:.7g} [ {lp:.7g} ]", file=out)
        prev = shown


__all__ = ["ngram_count_main", "ngram_main", "parse_count_args", "parse_ppl_args"]
