"""SRILM-style command lines: ``motionlm-ngram-count`` (ngram-count) and ``motionlm-ngram`` (ngram -ppl).

They take SRILM's own flags, so an SRILM user's scripts switch by name:

    motionlm-ngram-count -order 3 -wbdiscount -text train.txt -lm lm.arpa [-debug 1]
    motionlm-ngram -order 3 -lm lm.arpa -ppl test.txt [-debug 2]

Exit status: 0 on success, 1 when estimation or input fails (SRILM's message on stderr, no ARPA
file left behind), 2 for a usage error (unknown flag, missing value).
"""

from __future__ import annotations

import math
import re
import sys

from motionlm.errors import MotionLMError

COUNT_USAGE = """usage: motionlm-ngram-count -text FILE -lm OUT.arpa [options]
  -order N            n-gram order (default 3, at most 9)
  -text FILE          training text, one sentence per line
  -lm FILE            write the ARPA back-off model to FILE
  -write FILE         write the n-gram counts to FILE
  -vocab FILE         fixed vocabulary (one word per line); other training words become <unk>
  -unk                open vocabulary: <unk> is a word of the model
  -wbdiscount[N]      Witten-Bell discounting (all orders, or order N)
  -kndiscount[N]      modified Kneser-Ney discounting
  -ukndiscount[N]     original (unmodified) Kneser-Ney discounting
  -interpolate[N]     interpolate with the lower order (WB, KN, UKN)
  -gtNmin K           minimum count of N-grams (default 1 for N <= 2, else 2)
  -gtNmax K           Good-Turing maximum count (default 1 for unigrams, else 7)
  -debug N            0, or 1 to print the discount statistics
"""

PPL_USAGE = """usage: motionlm-ngram -lm FILE.arpa -ppl TEXT [options]
  -order N            n-gram order used for scoring (default 3: higher n-grams are skipped)
  -lm FILE            the ARPA back-off model
  -ppl FILE           text to score, one sentence per line
  -unk                open vocabulary: score unknown words as <unk>
  -debug N            0 summary, 1 per sentence, 2 per word
"""


class _Usage(Exception):
    pass


def _take(argv: list[str], i: int, flag: str) -> str:
    if i + 1 >= len(argv):
        raise _Usage(f"option {flag} requires a value")
    return argv[i + 1]


def _int(value: str, flag: str) -> int:
    try:
        return int(value)
    except ValueError:
        raise _Usage(f"option {flag}: {value!r} is not an integer") from None


def parse_count_args(argv: list[str]) -> dict:
    """Parse ngram-count's flags into estimate() arguments plus file names."""
    o = {"order": 3, "text": None, "lm": None, "write": None, "vocab": None, "unk": False, "debug": 0,
         "method_all": None, "method": {}, "interp_all": False, "interp": {}, "gtmin": {}, "gtmax": {}}
    i = 0
    while i < len(argv):
        a = argv[i]
        if a in ("-help", "--help", "-h"):
            raise _Usage("")
        if a == "-order":
            o["order"] = _int(_take(argv, i, a), a); i += 2; continue
        if a in ("-text", "-lm", "-write", "-vocab"):
            o[a[1:]] = _take(argv, i, a); i += 2; continue
        if a == "-debug":
            o["debug"] = _int(_take(argv, i, a), a); i += 2; continue
        if a == "-unk":
            o["unk"] = True; i += 1; continue
        m = re.fullmatch(r"-(wb|kn|ukn)discount(\d?)", a)
        if m:
            meth = m.group(1)
            if m.group(2):
                o["method"][int(m.group(2))] = meth
            else:
                o["method_all"] = meth
            i += 1; continue
        m = re.fullmatch(r"-interpolate(\d?)", a)
        if m:
            if m.group(1):
                o["interp"][int(m.group(1))] = True
            else:
                o["interp_all"] = True
            i += 1; continue
        m = re.fullmatch(r"-gt(\d?)(min|max)", a)
        if m:
            val = _int(_take(argv, i, a), a)
            if m.group(1):  # -gtmin/-gtmax without N apply to orders above 9 only: nothing here
                o["gt" + m.group(2)][int(m.group(1))] = val
            i += 2; continue
        raise _Usage(f"unknown option {a!r}")
    if o["text"] is None:
        raise _Usage("no training text: give -text FILE")
    return o


def _resolve(o: dict) -> tuple[dict, dict]:
    n = o["order"]
    smoothing = {k: o["method"].get(k, o["method_all"] or "gt") for k in range(1, max(n, 1) + 1)}
    interp = {k: bool(o["interp"].get(k, o["interp_all"])) for k in range(1, max(n, 1) + 1)}
    return smoothing, interp


def _read_vocab(path: str) -> list[str]:
    from motionlm.lm.ngram.counts import read_text

    sents, _ = read_text(path)
    return [w for s in sents for w in s]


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


def ngram_count_main(argv: list[str] | None = None) -> int:
    """``motionlm-ngram-count``: estimate an ARPA model with ngram-count's flags and semantics."""
    from motionlm.lm.ngram.counts import read_text
    from motionlm.lm.ngram.model import estimate

    o, rc = _parse_or_usage(parse_count_args, sys.argv[1:] if argv is None else argv, "motionlm-ngram-count", COUNT_USAGE)
    if o is None:
        return rc
    err = sys.stderr
    try:
        sents, nlines = read_text(o["text"])
        vocab = _read_vocab(o["vocab"]) if o["vocab"] else None
        if o["debug"] >= 1:
            known = None if vocab is None else set(vocab) | {"<s>", "</s>", "<unk>"}
            words = sum(len(s) for s in sents)
            oovs = 0 if known is None else sum(1 for s in sents for w in s if w not in known)
            print(f"{o['text']}: line {nlines}: {len(sents)} sentences, {words} words, {oovs} OOVs", file=err)
            print("0 zeroprobs, logprob= 0 ppl= 1 ppl1= 1", file=err)
        smoothing, interp = _resolve(o)
        cutoffs = dict(o["gtmin"]) if o["gtmin"] else "default"
        log: list[str] = []
        try:
            lm = estimate(sents, order=o["order"], smoothing=smoothing, interpolate=interp, cutoffs=cutoffs,
                          gtmax=o["gtmax"] or None, unk=o["unk"], vocab=vocab, log=log)
        except MotionLMError as e:
            if getattr(e, "srilm_message", None):
                lines = log if o["debug"] >= 1 else [e.srilm_message, f"error in discount estimator for order {e.order}"]
                for ln in lines:
                    print(ln, file=err)
            else:
                print(f"motionlm-ngram-count: {e}", file=err)
            return 1
        if o["debug"] >= 1:
            for ln in log:
                print(ln, file=err)
        if o["write"]:
            from motionlm.lm.ngram.counts import write_counts

            write_counts(sents, o["order"], o["write"], vocab=vocab)
        if o["lm"]:
            if o["debug"] >= 1:
                for k, c in lm.ngram_counts().items():
                    print(f"writing {c} {k}-grams", file=err)
            lm.write_arpa(o["lm"])
    except MotionLMError as e:
        print(f"motionlm-ngram-count: {e}", file=err)
        return 1
    except OSError as e:
        print(f"motionlm-ngram-count: {e}", file=err)
        return 1
    return 0


def parse_ppl_args(argv: list[str]) -> dict:
    o = {"order": 3, "lm": None, "ppl": None, "unk": False, "debug": 0}
    i = 0
    while i < len(argv):
        a = argv[i]
        if a in ("-help", "--help", "-h"):
            raise _Usage("")
        if a in ("-order", "-debug"):
            o[a[1:]] = _int(_take(argv, i, a), a); i += 2; continue
        if a in ("-lm", "-ppl"):
            o[a[1:]] = _take(argv, i, a); i += 2; continue
        if a == "-unk":
            o["unk"] = True; i += 1; continue
        raise _Usage(f"unknown option {a!r}")
    if o["lm"] is None:
        raise _Usage("no model: give -lm FILE.arpa")
    if o["ppl"] is None:
        raise _Usage("nothing to do: give -ppl TEXT")
    return o


def ngram_main(argv: list[str] | None = None) -> int:
    """``motionlm-ngram``: SRILM's ``ngram -ppl`` (summary lines, -debug 1 and 2 output)."""
    from motionlm.lm.ngram.arpa import read_arpa
    from motionlm.lm.ngram.counts import read_text
    from motionlm.lm.scoring import EOS, PerplexityResult, perplexity

    o, rc = _parse_or_usage(parse_ppl_args, sys.argv[1:] if argv is None else argv, "motionlm-ngram", PPL_USAGE)
    if o is None:
        return rc
    out, err = sys.stdout, sys.stderr
    try:
        if not 1 <= o["order"] <= 9:
            print(f"motionlm-ngram: -order {o['order']}: expected 1..9", file=err)
            return 1
        lm = read_arpa(o["lm"], order=o["order"], unk=o["unk"])
        sents, _ = read_text(o["ppl"])
    except MotionLMError as e:
        print(f"motionlm-ngram: {e}", file=err)
        return 1
    if o["debug"] >= 1:
        for k, c in lm.file_counts.items():
            print(f"reading {c} {k}-grams", file=err)
    err.flush()
    res = perplexity(lm, sents, per_token=o["debug"] >= 1)
    if o["debug"] >= 1:
        vocab = lm.vocab
        ti = 0
        for s in sents:
            print(" ".join(s), file=out)
            recs = res.tokens[ti:ti + len(s) + 1]  # this sentence's words and </s>
            ti += len(s) + 1
            hist_txt = ["<s>"]
            ctx_ids = [vocab.bos_id]
            for w, rec in zip(list(s) + [EOS], recs):
                wid = vocab.get(w, vocab.unk_id)
                shown = w if w in vocab else "<unk>"
                if o["debug"] >= 2:
                    lp = rec.log10_prob
                    ctx = f"{hist_txt[-1]} ...)" if len(hist_txt) > 1 else f"{hist_txt[-1]} )"
                    if rec.kind == "oov":
                        print(f"\tp( {shown} | {ctx} \t= [OOV] 0 [ -inf ]", file=out)
                    else:
                        _, n = lm.lookup(ctx_ids, wid)
                        p = 0.0 if not math.isfinite(lp) else math.exp(lp * math.log(10.0))
                        print(f"\tp( {shown} | {ctx} \t= [{n}gram] {p:.7g} [ {lp:.7g} ]", file=out)
                hist_txt.append(shown)
                if wid == vocab.unk_id and not lm.open_vocabulary:
                    ctx_ids = [wid]
                else:
                    ctx_ids.append(wid)
            # the sentence's own summary, from its scores (fsum: the exact sum perplexity() takes)
            one = PerplexityResult(1, len(s), sum(r.kind == "oov" for r in recs), sum(r.kind == "zeroprob" for r in recs),
                                   math.fsum(r.log10_prob for r in recs if r.kind == "ok"))
            line = one.srilm_summary("x").split(": ", 1)[1]
            print(line, file=out)
            print("", file=out)
    print(res.srilm_summary(o["ppl"]), file=out)
    return 0


__all__ = ["ngram_count_main", "ngram_main", "parse_count_args", "parse_ppl_args"]
