"""The strict ARPA reader (number syntax and ranges, CRLF, BOM, gzip, stdin) and the safe file I/O
of motionlm._io (atomic writes, temp clean-up, modes, symlinks, write_output / open_input)."""

from __future__ import annotations

import contextlib
import gzip
import io
import os
import re
import signal
import stat
import subprocess
import sys
import textwrap
import threading
from pathlib import Path

import numpy as np
import pytest

from motionlm import _io
from motionlm._io import atomic_write_bytes, atomic_write_json, atomic_write_text, open_input, write_output
from motionlm.errors import ArpaFormatError
from motionlm.lm.ngram import NgramLM, estimate
from motionlm.lm.ngram.arpa import arpa_text, write_arpa

read_arpa = NgramLM.read_arpa

TINY = [s.split() for s in ["a b c a b", "a c b", "b a c c", "a b c", "c a b a", "b b a c", "a b", "c c a b c"]]
ROOT = Path(__file__).resolve().parents[1]

# line 8: "<s>" with a backoff weight; line 9: "a"; line 12: the bigram
ARPA_OK = "\n\\data\\\nngram 1=3\nngram 2=1\n\n\\1-grams:\n-1\t</s>\n-99\t<s>\t-0.1\n-0.5\ta\n\n\\2-grams:\n-0.2\t<s> a\n\n\\end\\\n"


def _lp(tok: str) -> str:  # the log10 probability of "a" (line 9) replaced
    return ARPA_OK.replace("-0.5\ta", f"{tok}\ta")


def _bow(tok: str) -> str:  # the backoff weight of "<s>" (line 8) replaced
    return ARPA_OK.replace("-0.1\n", f"{tok}\n")


def _expect(path: Path, line: int, rest: str) -> str:
    return re.escape(f"{path}:{line}: ") + rest


# ------------------------------------------------------------------ reader: validation
@pytest.mark.parametrize("text,line,msg", [
    (_lp("0.5"), 9, r"positive log10 probability 0\.5 .*expected a value <= 0"),
    (_lp("1"), 9, r"positive log10 probability 1 "),
    (_lp("+inf"), 9, r"bad log10 probability '\+inf' \(\+inf is a log10 probability above 0\)"),
    (_lp("inf"), 9, r"bad log10 probability 'inf'"),
    (_lp("nan"), 9, r"bad log10 probability 'nan' \(NaN is not a log10 probability\): expected a decimal number"),
    (_lp("NaN"), 9, r"bad log10 probability 'NaN' \(NaN"),
    (_lp("-nan"), 9, r"bad log10 probability '-nan' \(NaN"),
    (_lp("-0_5"), 9, r"bad log10 probability '-0_5' \('_' digit separators"),
    (_lp("-1_000"), 9, r"bad log10 probability '-1_000'"),
    (_lp("-infinity"), 9, r"bad log10 probability '-infinity'"),
    (_lp("-Inf"), 9, r"bad log10 probability '-Inf'"),
    (_lp("1e999"), 9, r"bad log10 probability '1e999' \(absurd magnitude"),
    (_lp("-1e999"), 9, r"bad log10 probability '-1e999' \(absurd magnitude.*-99 or -inf for log 0"),
    (_lp("-1e39"), 9, r"bad log10 probability '-1e39' \(absurd magnitude"),
    (_lp("-0x1p-3"), 9, r"bad log10 probability '-0x1p-3' \(hexadecimal"),
    (_lp("-\u0663"), 9, r"bad log10 probability '-\u0663' \(non-ASCII"),
    (_lp("-.5.5"), 9, r"bad log10 probability '-\.5\.5' \(not a number\)"),
    (_lp("--1"), 9, r"bad log10 probability '--1'"),
    (_lp("-1e"), 9, r"bad log10 probability '-1e'"),
    (_lp("-"), 9, r"bad log10 probability '-'"),
    (_bow("inf"), 8, r"bad backoff weight 'inf' \(a backoff weight must be finite\).*-99 for log 0"),
    (_bow("-inf"), 8, r"bad backoff weight '-inf' \(a backoff weight must be finite\)"),
    (_bow("+inf"), 8, r"bad backoff weight '\+inf'"),
    (_bow("nan"), 8, r"bad backoff weight 'nan' \(NaN is not a backoff weight\)"),
    (_bow("1e39"), 8, r"bad backoff weight '1e39' \(absurd magnitude"),
    (_bow("-1e999"), 8, r"bad backoff weight '-1e999' \(absurd magnitude"),
    (_bow("-0_1"), 8, r"bad backoff weight '-0_1'"),
    (ARPA_OK.replace("-0.2\t<s> a", "0.3\t<s> a"), 12, r"positive log10 probability 0\.3"),
    (ARPA_OK.replace("ngram 2=1", "ngram 2=2"), 11, r"the header declares ngram 2=2 but the \\2-grams: section has 1 entries"),
    (ARPA_OK.replace("ngram 1=3", "ngram 1=2"), 6, r"the header declares ngram 1=2 but the \\1-grams: section has 3 entries"),
    (ARPA_OK.replace("ngram 2=1\n", "ngram 2=1\nngram 2=1\n"), 5, r"'ngram 2=\.\.\.' appears twice"),
    (ARPA_OK.replace("ngram 1=3", "ngram \u0661=3"), 3, r"no 'ngram N=count' lines"),
    # the first bad line wins: the bow on line 8 before the probability on line 9
    (ARPA_OK.replace("-0.1\n", "nan\n").replace("-0.5\ta", "x\ta"), 8, r"bad backoff weight 'nan'"),
    (ARPA_OK.replace("-0.5\ta", "x\ta"), 9, r"bad log10 probability 'x' \(not a number\)"),
    # ... also before a later line with the wrong number of fields
    (ARPA_OK.replace("-99\t<s>", "zz\t<s>").replace("-0.5\ta", "-0.5\ta b c d"), 8, r"bad log10 probability 'zz'"),
    (ARPA_OK.replace("-0.5\ta", "-0.5\ta b c d"), 9, r"a 1-gram line needs .* got 5 fields: '-0\.5\\ta b c d'"),
])
def test_invalid_arpa_values_raise_arpa_format_error_with_file_and_line(tmp_path, text, line, msg):
    p = tmp_path / "bad.arpa"
    p.write_bytes(text.encode("utf-8"))
    with pytest.raises(ArpaFormatError, match=_expect(p, line, msg)):
        read_arpa(p)


@pytest.mark.parametrize("tok,value", [
    ("-inf", -np.inf), ("-99", -np.inf), ("-99.5", -np.inf), ("-1e30", -np.inf), ("0", 0.0), ("-0", 0.0),
    ("+0.0", 0.0), ("-.5", -0.5), ("-5.", -5.0), ("-5e-1", -0.5), ("-5E-01", -0.5), ("-2.5e+00", -2.5),
])
def test_accepted_log10_probability_spellings(tmp_path, tok, value):
    p = tmp_path / "ok.arpa"
    p.write_text(_lp(tok))
    lm = read_arpa(p)
    a = lm.vocab.id("a")
    got = lm.lookup([], a)[0] if value > -np.inf else None
    if value == -np.inf:
        assert not np.isfinite(lm.tables[1].logp[a])  # log 0
    else:
        assert got == pytest.approx(value)


@pytest.mark.parametrize("tok", ["-99", "0.25", "-1.5e-05", "0", "+0.5"])
def test_accepted_backoff_weights(tmp_path, tok):
    p = tmp_path / "ok.arpa"
    p.write_text(_bow(tok))
    read_arpa(p)


def test_higher_orders_than_read_are_counted_but_their_numbers_not_parsed(tmp_path):
    # like SRILM's ngram -order 1: the bigram section is skipped (its layout and count still checked)
    p = tmp_path / "o.arpa"
    p.write_text(ARPA_OK.replace("-0.2\t<s> a", "nan\t<s> a"))
    assert read_arpa(p, order=1).ngram_counts() == {1: 3}
    with pytest.raises(ArpaFormatError, match=r":12: bad log10 probability 'nan'"):
        read_arpa(p)


def test_crlf_arpa_reads_like_lf(tmp_path):
    lf, crlf = tmp_path / "lf.arpa", tmp_path / "crlf.arpa"
    lm = estimate(TINY, order=3, smoothing="wb")
    text = arpa_text(lm)
    lf.write_bytes(text.encode())
    crlf.write_bytes(text.replace("\n", "\r\n").encode())
    assert arpa_text(read_arpa(crlf)) == arpa_text(read_arpa(lf)) == text


def test_crlf_errors_keep_their_line_numbers(tmp_path):
    p = tmp_path / "crlf.arpa"
    p.write_bytes(_lp("0.5").replace("\n", "\r\n").encode())
    with pytest.raises(ArpaFormatError, match=_expect(p, 9, "positive log10 probability 0.5 ")):
        read_arpa(p)


def test_utf8_bom_at_the_start_is_skipped(tmp_path):
    p = tmp_path / "bom.arpa"
    p.write_bytes(b"\xef\xbb\xbf" + ARPA_OK.lstrip("\n").encode())
    lm = read_arpa(p)
    assert lm.vocab.tokens == ("<s>", "</s>", "<unk>", "a")
    p.write_bytes(b"\xef\xbb\xbf" + _lp("0.5").encode())  # line numbers count from the BOM's line
    with pytest.raises(ArpaFormatError, match=_expect(p, 9, "positive")):
        read_arpa(p)


def test_words_keep_characters_srilm_does_not_split_on(tmp_path):
    # SRILM and KenLM split fields on space, tab, CR and LF only: a no-break space is part of a word
    p = tmp_path / "nbsp.arpa"
    p.write_text(ARPA_OK.replace("\ta\n", "\ta\xa0b\n").replace("<s> a\n", "<s> a\xa0b\n"), encoding="utf-8")
    lm = read_arpa(p)
    assert "a\xa0b" in lm.vocab and lm.ngram_counts() == {1: 3, 2: 1}


def test_our_writers_output_reads_back_byte_for_byte_from_stdin():
    lm = estimate(TINY * 3, order=4, smoothing="wb")
    text = arpa_text(lm)
    buf = io.StringIO(text)
    with _stdin(buf):
        back = read_arpa("-")
    assert arpa_text(back) == text


# ------------------------------------------------------------------ reader: gzip and stdin
def test_gzip_arpa_is_detected_by_magic_bytes_not_the_name(tmp_path):
    p = tmp_path / "model.arpa"  # no .gz
    p.write_bytes(gzip.compress(ARPA_OK.encode()))
    assert read_arpa(p).ngram_counts() == {1: 3, 2: 1}
    q = tmp_path / "model.arpa.gz"
    q.write_bytes(gzip.compress(_lp("0.5").encode()))
    with pytest.raises(ArpaFormatError, match=_expect(q, 9, "positive")):
        read_arpa(q)


def test_bzip2_and_xz_files_are_named_as_such(tmp_path):
    import bz2
    import lzma

    for comp, kind in ((bz2.compress, "bzip2"), (lzma.compress, "xz")):
        p = tmp_path / f"m.{kind}"
        p.write_bytes(comp(ARPA_OK.encode()))
        with pytest.raises(ArpaFormatError, match=_expect(p, 1, f"this looks like a {kind}-compressed file")):
            read_arpa(p)


def test_truncated_gzip_raises_arpa_format_error(tmp_path):
    p = tmp_path / "cut.arpa.gz"
    p.write_bytes(gzip.compress(ARPA_OK.encode())[:-12])
    with pytest.raises(ArpaFormatError, match=re.escape(str(p)) + r": corrupt or truncated gzip data"):
        read_arpa(p)


@contextlib.contextmanager
def _stdin(stream):
    old = sys.stdin
    sys.stdin = stream
    try:
        yield
    finally:
        sys.stdin = old


@pytest.mark.parametrize("make", [
    lambda b: io.TextIOWrapper(io.BytesIO(b), encoding="utf-8"),  # a real stdin: has .buffer
    lambda b: io.StringIO(b.decode("utf-8")),  # no .buffer
    lambda b: io.TextIOWrapper(io.BytesIO(gzip.compress(b)), encoding="latin-1"),  # gzip on stdin
])
def test_arpa_from_standard_input(make):
    with _stdin(make(ARPA_OK.encode())):
        assert read_arpa("-").ngram_counts() == {1: 3, 2: 1}
    with _stdin(make(_lp("0.5").encode())), pytest.raises(ArpaFormatError, match=r"^<stdin>:9: positive"):
        read_arpa("-")


def test_missing_file_and_folder_raise_arpa_format_error(tmp_path):
    with pytest.raises(ArpaFormatError, match=r"nope\.arpa: no such file"):
        read_arpa(tmp_path / "nope.arpa")
    with pytest.raises(ArpaFormatError, match=r"is a directory"):
        read_arpa(tmp_path)


# ------------------------------------------------------------------ open_input
def test_open_input_plain_gzip_stdin_and_errors(tmp_path):
    (tmp_path / "a.txt").write_bytes(b"x y\n")
    (tmp_path / "b.txt").write_bytes(gzip.compress(b"x y\n") + gzip.compress(b"z\n"))  # two members
    assert open_input(tmp_path / "a.txt") == b"x y\n"
    assert open_input(str(tmp_path / "b.txt")) == b"x y\nz\n"
    with _stdin(io.TextIOWrapper(io.BytesIO(b"s\xc3\xa9\n"))):
        assert open_input("-") == b"s\xc3\xa9\n"
    with _stdin(io.StringIO("s\xe9\n")):
        assert open_input("-") == "s\xe9\n".encode("utf-8")
    with pytest.raises(FileNotFoundError):
        open_input(tmp_path / "nope")
    with pytest.raises(IsADirectoryError):
        open_input(tmp_path)
    (tmp_path / "c.gz").write_bytes(gzip.compress(b"abc")[:-5])
    with pytest.raises(gzip.BadGzipFile, match=r"c\.gz: corrupt or truncated gzip data"):
        open_input(tmp_path / "c.gz")
    (tmp_path / "-").write_bytes(b"a file named -")
    assert open_input(tmp_path / "-") == b"a file named -"


# ------------------------------------------------------------------ write_output and write_arpa
def test_write_arpa_gz_is_deterministic_and_reads_back(tmp_path):
    lm = estimate(TINY, order=3, smoothing="wb")
    a, b = tmp_path / "a.arpa.gz", tmp_path / "b.arpa.gz"
    write_arpa(lm, a)
    write_arpa(lm, b)
    assert a.read_bytes() == b.read_bytes()
    raw = a.read_bytes()
    assert raw[:2] == b"\x1f\x8b"
    assert raw[3] & 0x08 == 0  # FLG.FNAME clear: no file name in the header
    assert raw[4:8] == b"\0\0\0\0"  # MTIME 0
    assert gzip.decompress(raw).decode() == arpa_text(lm)
    assert arpa_text(read_arpa(a)) == arpa_text(lm)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.arpa.gz", "b.arpa.gz"]


def test_write_output_dash_goes_to_stdout_text_and_binary(capsysbinary):
    lm = estimate(TINY, order=2, smoothing="wb")
    text = arpa_text(lm)
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):  # no .buffer: text written
        assert write_arpa(lm, "-") is None
    assert buf.getvalue() == text
    print("before", end="")  # a text write still pending is flushed before the bytes
    write_output("-", "é\n".encode("utf-8"))
    write_output("-", "after\n")
    assert capsysbinary.readouterr().out == "beforeé\nafter\n".encode("utf-8")


def test_write_output_plain_file_is_atomic_and_a_path_named_dash_is_a_file(tmp_path, monkeypatch):
    assert write_output(tmp_path / "x.txt", "héllo\n") == tmp_path / "x.txt"
    assert (tmp_path / "x.txt").read_bytes() == "héllo\n".encode()
    monkeypatch.chdir(tmp_path)
    write_output(Path("-"), b"dash")
    assert (tmp_path / "-").read_bytes() == b"dash"


def test_write_output_into_a_fifo_writes_in_place(tmp_path):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    got = []
    reader = threading.Thread(target=lambda: got.append(fifo.read_bytes()))
    reader.start()
    write_output(fifo, "through the pipe\n")
    reader.join(10)
    assert got == [b"through the pipe\n"]
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)  # not replaced by a regular file


# ------------------------------------------------------------------ atomic writes: failures and temp files
def _names(d: Path) -> list[str]:
    return sorted(p.name for p in d.iterdir())


@pytest.mark.parametrize("exc", [OSError("disk full"), KeyboardInterrupt()])
def test_a_failing_write_leaves_no_temp_and_the_old_file(tmp_path, monkeypatch, exc):
    target = tmp_path / "x.arpa"
    target.write_text("old\n")

    def boom(fd):
        raise exc

    monkeypatch.setattr(_io.os, "fsync", boom)
    with pytest.raises(type(exc)):
        atomic_write_text(target, "new\n")
    monkeypatch.undo()
    assert _names(tmp_path) == ["x.arpa"]
    assert target.read_text() == "old\n"


def test_a_failing_replace_leaves_no_temp(tmp_path, monkeypatch):
    def boom(a, b):
        raise PermissionError("no")

    monkeypatch.setattr(_io.os, "replace", boom)
    with pytest.raises(PermissionError):
        write_output(tmp_path / "m.arpa.gz", "x")
    monkeypatch.undo()
    assert _names(tmp_path) == []


def _dead_pid() -> int:
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    return p.pid


def test_stale_temps_of_dead_processes_are_removed_live_ones_kept(tmp_path):
    dead = _dead_pid()
    live = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        stale = tmp_path / f".x.arpa.{dead}.abc.tmp"
        busy = tmp_path / f".x.arpa.{live.pid}.def.tmp"
        other = tmp_path / f".y.arpa.{dead}.abc.tmp"  # another target's: left to that target's write
        mine = tmp_path / ".x.arpa.notapid.tmp"  # not our pattern
        for p in (stale, busy, other, mine):
            p.write_bytes(b"partial")
        atomic_write_text(tmp_path / "x.arpa", "new\n")
        assert _names(tmp_path) == sorted([busy.name, other.name, mine.name, "x.arpa"])
        atomic_write_text(tmp_path / "y.arpa", "new\n")
        assert _names(tmp_path) == sorted([busy.name, mine.name, "x.arpa", "y.arpa"])
        # a stale temp appearing later is found once the folder has changed
        late = tmp_path / f".x.arpa.{dead}.f00.tmp"
        late.write_bytes(b"partial")
        st = os.stat(tmp_path)
        os.utime(tmp_path, ns=(st.st_atime_ns, st.st_mtime_ns + 10**9))
        atomic_write_text(tmp_path / "x.arpa", "newer\n")
        assert not late.exists() and busy.exists()
        # the live writer dies: its temp goes on the next write
        live.kill()
        live.wait()
        atomic_write_text(tmp_path / "x.arpa", "newest\n")
        assert not busy.exists()
    finally:
        live.kill()
        live.wait()


def test_temp_left_by_a_killed_writer_is_removed_by_the_next_write(tmp_path):
    # a real SIGKILL in the middle of a write: the temp file stays, the target is untouched
    target = tmp_path / "m.arpa"
    target.write_text("old\n")
    code = textwrap.dedent(f"""
        import os, signal, sys
        sys.path.insert(0, {str(ROOT)!r})
        from motionlm import _io
        _io.os.fsync = lambda fd: os.kill(os.getpid(), signal.SIGKILL)
        _io.atomic_write_text({str(target)!r}, "half-written")
    """)
    rc = subprocess.run([sys.executable, "-c", code]).returncode
    assert rc == -signal.SIGKILL
    left = [n for n in _names(tmp_path) if n != "m.arpa"]
    assert len(left) == 1 and re.fullmatch(r"\.m\.arpa\.[0-9]+\.[0-9a-f]+\.tmp", left[0])
    assert target.read_text() == "old\n"
    atomic_write_text(target, "new\n")
    assert _names(tmp_path) == ["m.arpa"] and target.read_text() == "new\n"


# ------------------------------------------------------------------ modes, symlinks
@pytest.mark.parametrize("umask,mode", [(0o022, 0o644), (0o077, 0o600), (0o002, 0o664)])
def test_new_files_get_the_umask_mode_existing_files_keep_theirs(tmp_path, umask, mode):
    code = textwrap.dedent(f"""
        import os, sys
        sys.path.insert(0, {str(ROOT)!r})
        os.umask({umask})
        from motionlm._io import atomic_write_json, write_output
        atomic_write_json({str(tmp_path / "new.json")!r}, {{"a": 1}})
        write_output({str(tmp_path / "new.arpa.gz")!r}, "x")
        os.chmod({str(tmp_path / "old.txt")!r}, 0o640)
        write_output({str(tmp_path / "old.txt")!r}, "rewritten")
    """)
    (tmp_path / "old.txt").write_text("old")
    subprocess.run([sys.executable, "-c", code], check=True)
    assert stat.S_IMODE(os.stat(tmp_path / "new.json").st_mode) == mode
    assert stat.S_IMODE(os.stat(tmp_path / "new.arpa.gz").st_mode) == mode
    assert stat.S_IMODE(os.stat(tmp_path / "old.txt").st_mode) == 0o640
    assert (tmp_path / "old.txt").read_text() == "rewritten"


def test_writing_through_a_symlink_writes_its_target_and_keeps_the_link(tmp_path):
    real = tmp_path / "store" / "model.arpa"
    real.parent.mkdir()
    real.write_text("old\n")
    os.chmod(real, 0o640)
    link = tmp_path / "model.arpa"
    link.symlink_to(os.path.relpath(real, tmp_path))
    chain = tmp_path / "latest.arpa"
    chain.symlink_to(link.name)
    atomic_write_text(chain, "new\n")
    assert chain.is_symlink() and link.is_symlink()
    assert real.read_text() == "new\n" and stat.S_IMODE(os.stat(real).st_mode) == 0o640
    assert _names(tmp_path) == ["latest.arpa", "model.arpa", "store"] and _names(real.parent) == ["model.arpa"]
    dangling = tmp_path / "dangling.arpa"
    dangling.symlink_to("store/fresh.arpa")
    write_output(dangling, "fresh\n")
    assert dangling.is_symlink() and (real.parent / "fresh.arpa").read_text() == "fresh\n"


def test_a_symlink_loop_and_a_folder_target_are_refused(tmp_path):
    (tmp_path / "l1").symlink_to("l2")
    (tmp_path / "l2").symlink_to("l1")
    with pytest.raises(OSError):
        atomic_write_text(tmp_path / "l1", "x")
    (tmp_path / "d").mkdir()
    with pytest.raises(IsADirectoryError):
        atomic_write_text(tmp_path / "d", "x")
    assert _names(tmp_path) == ["d", "l1", "l2"] and _names(tmp_path / "d") == []


def test_atomic_writers_keep_their_contracts(tmp_path):
    p = atomic_write_json(tmp_path / "sub" / "m.json", {"b": np.int64(2), "a": np.float32(0.5)})
    assert p == tmp_path / "sub" / "m.json"
    assert p.read_text() == '{\n  "a": 0.5,\n  "b": 2\n}\n'
    assert atomic_write_bytes(tmp_path / "b.bin", b"\x00\x01") == tmp_path / "b.bin"
    assert (tmp_path / "b.bin").read_bytes() == b"\x00\x01"
