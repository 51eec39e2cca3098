"""Small I/O helpers shared by every stage: safe (atomic) writes, SRILM-like inputs and outputs,
and run provenance.

Writes (:func:`atomic_write_bytes` and the text/JSON wrappers, :func:`write_output`)
------------------------------------------------------------------------------------
* The data goes to a temp file ``.NAME.<pid>.<random>.tmp`` beside the target, is flushed and
  fsynced, then renamed over the target (``os.replace``): a reader never sees a partial file and a
  failed write leaves the old file untouched.
* The temp file is removed on every exit path Python sees (any exception, KeyboardInterrupt,
  ``SystemExit``). Nothing is installed globally: under Python's default SIGTERM action (and
  always on SIGKILL) the process dies without unwinding, so the temp file stays behind. Such a
  leftover is removed by the next write into the same folder: ``.NAME.<pid>.<random>.tmp`` whose
  ``<pid>`` is no longer a live process goes; one of a live process (another writer at work) is
  never touched. A program that wants SIGTERM to clean up at once can turn it into an exception
  (``signal.signal(signal.SIGTERM, lambda *a: sys.exit(143))``): the write then unwinds normally.
  (A pid is only meaningful on this machine: do not share one output folder between writers on
  several hosts, e.g. over NFS.)
* A new file gets the mode a plain ``open(path, "w")`` gives (``0o666 & ~umask``, and a default
  ACL if the folder has one): the temp file is created with mode ``0o666`` and the kernel applies
  the umask, so the process-wide umask is never read or changed. Replacing an existing file keeps
  its permission bits (and, where allowed, its owner and group). Hard links to the old file keep
  the old contents (the name gets a new inode; SRILM rewrites in place instead).
* A target that is a symbolic link: the file it points to is replaced, the link stays a link.
* A target that exists but is not a regular file (``/dev/null``, ``/dev/stdout``, a named pipe) is
  opened and written in place, as SRILM does; nothing is renamed over it.

Outputs and inputs of the n-gram command lines
----------------------------------------------
* :func:`write_output` -- ``-`` is standard output, ``NAME.gz`` is gzip-compressed
  (deterministically), anything else an atomic write as above.
* :func:`open_input` -- ``-`` is standard input; gzip data is recognised by its magic bytes
  (whatever the name); returns the (decompressed) bytes.
"""

from __future__ import annotations

import errno
import gzip
import io
import json
import os
import re
import stat
import sys
import threading
import zlib
from pathlib import Path
from typing import Any, Mapping

# secrets (through hmac: hashlib and OpenSSL's libcrypto, about 3.6 MB resident) and subprocess
# (0.5 MB) are not imported here: motionlm-ngram-count reads this module and its peak memory starts
# from what the interpreter holds (tests/test_ngram_memory.py checks sys.modules)

#: the name that means standard input (:func:`open_input`) or standard output (:func:`write_output`)
STDIO = "-"

_GZIP_MAGIC = b"\x1f\x8b"
_TMP_RE = re.compile(r"\.(.+)\.([0-9]+)\.([A-Za-z0-9]+)\.tmp\Z", re.DOTALL)


# ------------------------------------------------------------------ atomic writes
# ------------------------------------------------------------------ SRILM text
#: SRILM's word separators (Vocab.h ``wordSeparators``): space, tab, carriage return, newline. Other
#: Unicode spaces (NBSP, U+3000, ...) are part of a word, in every reader of the project alike
#: (SRILM text, vocabulary, counts and ARPA files, the pose corpus).
WORD_SEPARATORS = " \t\r\n"
_SEP_TABLE = str.maketrans({"\t": " ", "\r": " "})
BOM = "\ufeff"


def split_words(line: str) -> list[str]:
    """The words of one line as SRILM's strtok(line, " \\t\\r\\n") finds them."""
    return [w for w in line.translate(_SEP_TABLE).split(" ") if w]


def text_lines(text: str) -> list[str]:
    """The lines of a text file: split on "\\n" only (a CR is a word separator, so CRLF files read
    as LF files), a final newline ends the last line, a UTF-8 BOM at the very start is dropped."""
    if text.startswith(BOM):
        text = text[1:]
    lines = text.split("\n")
    if lines and lines[-1] == "":
        lines.pop()
    return lines


def srilm_lines(text: str) -> list[tuple[int, list[str], list[str]]]:
    """(line number, words as written, sentence words) of every non-empty line of SRILM text; the
    sentence is the line's words with an explicit ``<s>`` first or ``</s>`` last dropped (SRILM adds
    them only where they are missing; in mid-line they stay). A line of tags only (``<s>``,
    ``</s>``, ``<s> </s>``) is an empty sentence, scored and counted as ``<s> </s>``, as SRILM's
    countSentence and pplFile take every non-empty line."""
    out = []
    for i, ln in enumerate(text_lines(text), start=1):
        words = split_words(ln)
        if not words:
            continue
        ws = words[1:] if words[0] == "<s>" else words
        if ws and ws[-1] == "</s>":
            ws = ws[:-1]
        out.append((i, words, ws))
    return out


def srilm_sentences(text: str) -> list[tuple[int, list[str]]]:
    """(line number, sentence words) of every non-empty line of SRILM text (:func:`srilm_lines`)."""
    return [(i, ws) for i, _, ws in srilm_lines(text)]


def atomic_write_bytes(path: str | os.PathLike, data) -> Path:
    """Write ``data`` (bytes, or an iterable of bytes pieces, written in turn: the whole never needs
    to be in memory) to ``path`` atomically; returns ``Path(path)``.

    See the module doc: temp file beside the target (removed on failure), fsync, rename; mode as a
    plain ``open()`` would give (an existing file's mode is kept); a symlink's target is written;
    stale temp files of dead processes are cleaned up; a non-regular existing target (a device, a
    pipe) is written in place.
    """
    path = Path(path)
    target = _resolve_target(path)
    parent = target.parent
    parent.mkdir(parents=True, exist_ok=True)
    try:
        st = os.stat(target)
    except FileNotFoundError:
        st = None
    if st is not None and stat.S_ISDIR(st.st_mode):
        raise IsADirectoryError(errno.EISDIR, "is a directory, cannot write a file over it", str(path))
    if st is not None and not stat.S_ISREG(st.st_mode):
        with open(target, "wb") as fh:  # /dev/null, /dev/stdout, a FIFO: write in place like SRILM
            _write_pieces(fh, data)
        return path
    _remove_stale_temps(parent, target.name)
    fd, tmp = _create_temp(parent, target.name)
    try:
        if st is not None:
            _copy_mode_and_owner(fd, st)
        with os.fdopen(fd, "wb") as fh:
            fd = -1  # the file object owns it now
            _write_pieces(fh, data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, target)
        tmp = None
    finally:
        if fd != -1:
            os.close(fd)
        if tmp is not None:
            try:
                os.unlink(tmp)
            except FileNotFoundError:
                pass
    _note_folder_state(parent)
    return path


def _pieces(data):
    """``(data,)`` for bytes-like ``data`` (anything with the buffer protocol), else ``data``
    itself: an iterable of bytes pieces."""
    try:
        memoryview(data)
    except TypeError:
        return data
    return (data,)


def _write_pieces(fh, data) -> None:
    """Write bytes, or each bytes piece of an iterable in turn, to the binary file ``fh``."""
    for piece in _pieces(data):
        fh.write(piece)


def atomic_write_text(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    return atomic_write_bytes(path, text.encode("utf-8"))


def atomic_write_json(path: str | os.PathLike, obj: Any, *, indent: int = 2) -> Path:
    """Write ``obj`` as JSON to ``path`` atomically, keys sorted so equal data gives equal bytes.

    Always valid JSON: a non-finite float (NaN, +-Infinity; numpy floats too, at any depth) is
    written as ``null`` -- readers take ``null`` where a number is missing (:func:`json_float`).
    """
    text = json.dumps(json_safe(obj), indent=indent, sort_keys=True, default=_json_default, allow_nan=False)
    return atomic_write_text(path, text + "\n")


def json_safe(obj: Any) -> Any:
    """``obj`` with every non-finite float (Python or numpy, in dicts, lists, tuples, arrays) turned
    into None, numpy scalars and arrays into Python values; other values are left as they are."""
    import math

    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, Mapping):
        return {k: json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_safe(v) for v in obj]
    if type(obj).__module__ == "numpy":
        import numpy as np

        if isinstance(obj, np.floating):
            return json_safe(float(obj))
        if isinstance(obj, np.ndarray):
            return json_safe(obj.tolist())
    return obj


def json_float(value: Any, default: float = float("nan")) -> float:
    """A number read back from a metrics JSON file: ``null`` (a non-finite value when written) or a
    missing value gives ``default`` (NaN), anything else ``float(value)``."""
    return default if value is None else float(value)


def _resolve_target(path: Path) -> Path:
    """The file a write to ``path`` must replace: a symlink's final target, else ``path`` itself."""
    if not os.path.islink(path):
        return path
    target = Path(os.path.realpath(path))
    if os.path.islink(target):  # realpath stops at a loop
        raise OSError(errno.ELOOP, "too many levels of symbolic links", str(path))
    return target


def _create_temp(parent: Path, name: str) -> tuple[int, str]:
    """Create ``parent/.name.<pid>.<random>.tmp`` exclusively, mode 0o666 less the umask."""
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_CLOEXEC", 0) | getattr(os, "O_BINARY", 0)
    for _ in range(100):
        tmp = os.path.join(parent, f".{name}.{os.getpid()}.{os.urandom(4).hex()}.tmp")
        try:
            return os.open(tmp, flags, 0o666), tmp
        except FileExistsError:
            continue
    raise FileExistsError(errno.EEXIST, "could not create a unique temp file", str(parent / f".{name}.*.tmp"))


def _copy_mode_and_owner(fd: int, st: os.stat_result) -> None:
    """Give the temp file the replaced file's permission bits (and owner/group where permitted)."""
    if hasattr(os, "fchown") and (st.st_uid, st.st_gid) != (os.geteuid(), os.getegid()):
        try:
            os.fchown(fd, st.st_uid, st.st_gid)
        except OSError:
            try:  # not root: the group may still be ours to give
                os.fchown(fd, -1, st.st_gid)
            except OSError:
                pass
    try:
        os.fchmod(fd, stat.S_IMODE(st.st_mode))
    except (AttributeError, OSError):  # no fchmod (Windows)
        pass


def pid_alive(pid: int) -> bool:
    """Whether ``pid`` is a live process on this machine (a process of another user counts as alive)."""
    if pid <= 0:
        return True  # never ours: treat as in use
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    except OSError:
        return True  # unknown: keep the file
    return True


# Per folder (st_dev, st_ino): (st_mtime_ns after our last write there, {NAME: [temp names left
# at the last scan]}). While a folder's mtime is unchanged nothing was created in it since, so a
# write need not list it again (a folder of 10,000 files costs milliseconds per listing).
_FOLDERS: dict[tuple[int, int], tuple[int, dict[str, list[str]]]] = {}
_FOLDERS_LOCK = threading.Lock()


def _folder_state(parent: Path) -> tuple[tuple[int, int], int] | None:
    """((device, inode), mtime_ns) of a folder, None where it cannot be read."""
    try:
        pst = os.stat(parent)
    except OSError:
        return None
    return (pst.st_dev, pst.st_ino), pst.st_mtime_ns


def _remove_stale_temps(parent: Path, name: str) -> None:
    """Remove ``parent/.name.<pid>.<random>.tmp`` files whose pid is dead (best effort, never raises)."""
    state = _folder_state(parent)
    if state is None:
        return
    key, mtime_ns = state
    with _FOLDERS_LOCK:
        known = _FOLDERS.get(key)
    if known is not None and known[0] == mtime_ns:
        candidates = known[1].pop(name, [])
    else:
        by_name: dict[str, list[str]] = {}
        try:
            with os.scandir(parent) as it:
                for entry in it:
                    n = entry.name
                    if n[:1] == "." and n[-4:] == ".tmp":
                        m = _TMP_RE.match(n)
                        if m:
                            by_name.setdefault(m.group(1), []).append(n)
        except OSError:
            return
        candidates = by_name.pop(name, [])
        with _FOLDERS_LOCK:
            _FOLDERS[key] = (mtime_ns, by_name)
    kept = []
    for n in candidates:
        m = _TMP_RE.match(n)
        if m and not pid_alive(int(m.group(2))):
            try:
                os.unlink(os.path.join(parent, n))
            except FileNotFoundError:
                pass
            except OSError:
                kept.append(n)
        else:
            kept.append(n)  # a live writer's: look again next time
    if kept:
        with _FOLDERS_LOCK:
            known = _FOLDERS.get(key)
            if known is not None:
                known[1].setdefault(name, []).extend(kept)


def _note_folder_state(parent: Path) -> None:
    state = _folder_state(parent)
    if state is None:
        return
    key, mtime_ns = state
    with _FOLDERS_LOCK:
        known = _FOLDERS.get(key)
        if known is not None:
            _FOLDERS[key] = (mtime_ns, known[1])


# ------------------------------------------------------------------ command-line outputs / inputs
def gzip_bytes(data: bytes) -> bytes:
    """gzip ``data`` deterministically: mtime 0, no file name, OS byte 255, level 6 (gzip's default)."""
    buf = io.BytesIO()
    with gzip.GzipFile(filename="", mode="wb", fileobj=buf, compresslevel=6, mtime=0) as gz:
        gz.write(data)
    return buf.getvalue()


def write_output(path: str | os.PathLike, data: str | bytes) -> Path | None:
    """Write a command-line output the way SRILM's tools do (``-lm``, ``-write``, ``-write-lm``).

    * ``"-"`` (the string): standard output -- the bytes go to ``sys.stdout.buffer`` (after flushing
      ``sys.stdout``); when ``sys.stdout`` has no buffer (``io.StringIO``, pytest's capture,
      ``contextlib.redirect_stdout``) the UTF-8 text is written with ``sys.stdout.write``. Returns None.
    * a name ending in ``.gz``: gzip-compressed (:func:`gzip_bytes`, byte-identical across runs),
      then written atomically.
    * anything else: :func:`atomic_write_bytes`.

    ``data`` is text (encoded as UTF-8), bytes, or an iterable of bytes pieces (written piece by
    piece, so that the whole output need not be in memory at once; joined first for ``.gz``).
    Returns ``Path(path)`` for a file. A file literally named ``-`` is written by passing
    ``Path("-")`` or ``"./-"``.
    """
    pieces = (data,) if isinstance(data, str) else _pieces(data)
    if isinstance(path, str) and path == STDIO:
        out = sys.stdout
        buf = getattr(out, "buffer", None)
        out.flush()
        for piece in pieces:
            if buf is not None:
                buf.write(piece.encode("utf-8") if isinstance(piece, str) else piece)
            else:
                out.write(piece if isinstance(piece, str) else bytes(piece).decode("utf-8", errors="surrogateescape"))
        (buf if buf is not None else out).flush()
        return None
    if isinstance(data, str):
        data = data.encode("utf-8")
    if os.fspath(path).endswith(".gz"):
        data = gzip_bytes(data if isinstance(data, bytes) else b"".join(pieces))
    return atomic_write_bytes(path, data)


def input_name(path: str | os.PathLike) -> str:
    """How messages name an input: ``<stdin>`` for ``"-"``, else the path as given."""
    return "<stdin>" if isinstance(path, str) and path == STDIO else os.fspath(path)


def open_input(path: str | os.PathLike) -> bytes:
    """The bytes of a command-line input, the way SRILM's tools open ``-text``, ``-read``, ``-lm``, ``-ppl``.

    * ``"-"`` (the string): standard input, read to the end (``sys.stdin.buffer``; when
      ``sys.stdin`` has no buffer, e.g. an ``io.StringIO``, its text encoded as UTF-8).
    * data starting with the gzip magic bytes ``1f 8b`` is decompressed, whatever the name
      (concatenated gzip members are read in turn); other data is returned as is.

    Raises ``FileNotFoundError`` for a missing file, ``IsADirectoryError`` for a folder (other
    ``OSError`` as the OS reports it), and ``gzip.BadGzipFile`` (an ``OSError``) naming the input
    for corrupt or truncated gzip data; callers turn them into their own error types. A file
    literally named ``-`` is read by passing ``Path("-")`` or ``"./-"``.
    """
    if isinstance(path, str) and path == STDIO:
        inp = sys.stdin
        buf = getattr(inp, "buffer", None)
        if buf is not None:
            data = buf.read()
        else:
            txt = inp.read()
            data = txt.encode("utf-8", errors="surrogateescape") if isinstance(txt, str) else bytes(txt)
    else:
        p = Path(path)
        if p.is_dir():  # read_bytes() on a folder raises IsADirectoryError on Linux, PermissionError on Windows
            raise IsADirectoryError(errno.EISDIR, "is a directory", str(path))
        data = p.read_bytes()
    if data[:2] == _GZIP_MAGIC:
        try:
            data = gzip.decompress(data)
        except (OSError, EOFError, zlib.error) as e:
            raise gzip.BadGzipFile(f"{input_name(path)}: corrupt or truncated gzip data ({e})") from None
    return data


# ------------------------------------------------------------------ JSON, provenance
def _json_default(obj: Any) -> Any:
    import numpy as np

    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.floating):
        return float(obj)
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"cannot serialise {type(obj).__name__} to JSON")


def git_commit(cwd: str | os.PathLike | None = None) -> str | None:
    """The current git commit of the project, or None outside a repository."""
    import subprocess

    try:
        out = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=cwd or Path(__file__).resolve().parent,
            capture_output=True, text=True, timeout=5, check=False,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() or None


def provenance(seed: int | None = None) -> dict[str, Any]:
    """What every run directory records beside its outputs: package version, git commit, seed."""
    from motionlm import __version__

    return {"motionlm_version": __version__, "git_commit": git_commit(), "seed": seed}
