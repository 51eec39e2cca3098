"""Part II of the SRILM parity: every configuration of ../shared/reference/srilm2/ (closed
vocabularies, counts files, CRLF/BOM/explicit-tag/-pau- input, absolute and additive discounting,
pruning, mixing, gz, -write-vocab, -lm -) is run through motionlm-ngram-count / motionlm-ngram
with the golden command lines, in a scratch folder laid out as SRILM's working directory was
(the corpora beside ``in/`` and a fresh ``out/``), so every file name prints as SRILM printed it.

A match (the folder's README): the same n-gram sets and ``ngram N=`` counts, values within 1e-6,
``-ppl`` summaries identical, ``-debug 2`` output identical, vocabulary files byte for byte; and
here also standard error at the default debug level equal to SRILM's (its warnings).
"""

from __future__ import annotations

import gzip
import re
import shlex
from pathlib import Path

import pytest

from conftest import SHARED, shared_path
from motionlm.lm.ngram.cli import ngram_count_main, ngram_main
from test_ngram import run_cli
from test_ngram_golden import parse_arpa_entries

REF = SHARED / "reference" / "srilm2"
TAGS = sorted(p.name[: -len(".cmd")] for p in REF.glob("*.cmd")) if REF.exists() else []
# the quick suite runs the short corpus; the English text (29k words) runs in the slow suite
FAST = re.compile(r"^sp\.")


def _header_counts(text: str) -> dict[int, int]:
    return {int(m.group(1)): int(m.group(2)) for m in re.finditer(r"^ngram (\d+)=(\d+)$", text, re.M)}


def assert_same_arpa(ours: str, theirs: str, what: str) -> None:
    assert _header_counts(ours) == _header_counts(theirs), what
    a, b = parse_arpa_entries(ours), parse_arpa_entries(theirs)
    assert set(a) == set(b), (what, sorted(set(a) ^ set(b))[:10])
    for g, (p, bw) in b.items():
        q, c = a[g]
        assert abs(p - q) <= 1e-6 * max(1.0, abs(p)), (what, g, p, q)
        assert (bw is None) == (c is None), (what, g)
        if bw is not None:
            assert abs(bw - c) <= 1e-6 * max(1.0, abs(bw)), (what, g, bw, c)


def _workdir(tmp_path: Path) -> Path:
    wd = tmp_path / "corpora"
    wd.mkdir()
    for f in (REF / "corpora").iterdir():
        (wd / f.name).symlink_to(f)
    (wd / "in").symlink_to(REF / "in")
    (wd / "out").mkdir()
    return wd


def _golden_text(path: Path) -> str:
    """A golden stdout file; SRILM was given the absolute path of ``in/`` files (``-ppl in/X``
    printed as ``file /tmp/sv/srilm2/in/X:``), where this harness gives ``in/X`` as the .cmd does."""
    return re.sub(r"^file /\S*/in/", "file in/", path.read_text(), flags=re.M)


def _read_out(path: Path) -> str:
    data = path.read_bytes()
    if path.suffix == ".gz":
        assert data[:2] == b"\x1f\x8b", f"{path.name}: SRILM writes .gz outputs compressed"
        data = gzip.decompress(data)
    return data.decode("utf-8")


@pytest.mark.parametrize("tag", [pytest.param(t, id=t, marks=() if FAST.match(t) else pytest.mark.slow) for t in TAGS])
def test_srilm2_configuration_reproduces_srilm(tag, tmp_path, monkeypatch):
    shared_path("reference", "srilm2")
    wd = _workdir(tmp_path)
    monkeypatch.chdir(wd)
    lines = (REF / f"{tag}.cmd").read_text().splitlines()
    failed = REF / f"{tag}.failed"
    fail_line = int(failed.read_text().split()[1]) if failed.exists() else None
    for k, cmd in enumerate(lines, start=1):
        argv = shlex.split(cmd)
        main = {"ngram-count": ngram_count_main, "ngram": ngram_main}[argv[0]]
        rc, out, err = run_cli(main, argv[1:])
        if fail_line == k:
            assert rc != 0, (tag, k, "SRILM failed here")
            return
        assert rc == 0, (tag, k, err)
        golden_err = REF / f"{tag}.{k}.err"  # SRILM's warnings at the default debug level
        assert err == (golden_err.read_text() if golden_err.exists() else ""), (tag, k, "stderr")
        (wd / "out" / f"{k}.out").write_text(out)
        golden_out = REF / f"{tag}.{k}.out"
        if "-lm -" in cmd or cmd.endswith("-lm -"):
            assert_same_arpa(out, golden_out.read_text(), f"{tag} line {k} stdout")
        elif golden_out.exists():
            assert out == _golden_text(golden_out), (tag, k)
        else:
            assert out == "", (tag, k)
        if "-ppl" in argv:
            rc, out2, err2 = run_cli(main, argv[1:] + ["-debug", "2"])
            assert rc == 0, (tag, k, err2)
            assert out2 == _golden_text(REF / f"{tag}.{k}.debug2"), (tag, k, "-debug 2")
    # every file the commands wrote
    for golden in REF.glob(f"{tag}.*"):
        if max((t for t in TAGS if golden.name.startswith(t + ".")), key=len) != tag:
            continue  # sp.A.gt.* also matches sp.A.gt.unk's files
        name = golden.name[len(tag) + 1:]
        if re.fullmatch(r"\d+\.(out|debug2|err)|cmd|failed", name):
            continue
        ours = wd / "out" / name
        if not ours.exists() and (wd / "out" / f"{name}.gz").exists():
            ours = wd / "out" / f"{name}.gz"
        assert ours.exists(), (tag, name, "not written")
        if name.endswith(".arpa"):
            assert_same_arpa(_read_out(ours), golden.read_text(), f"{tag} {name}")
        else:
            assert ours.read_bytes() == golden.read_bytes(), (tag, name)
