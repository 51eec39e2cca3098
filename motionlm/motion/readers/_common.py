"""Helpers shared by the readers: error wording, validation, number rows, rotations, body frames,
the segment-mass CoM (:func:`winter_com`, from :mod:`motionlm.motion.com`).

Every reader converts to SI units and the world frame (metres, z up) here, at the edge; nothing
after the readers knows about millimetres or y-up files.

Validation rules every reader keeps (docs/readers.md, "Bad input"): values are finite and within
the bounds below (no real recording comes near them; a value beyond them is a corrupt file or a
wrong unit), frame rates are finite and in (0, ``MAX_RATE_HZ``], times finite and strictly
increasing, frame counts equal the header's where it has one, and a last row cut short is a
truncated file. :func:`guarded` wraps each reader so that what escapes is a MotionFormatError
(or ConfigError / FileNotFoundError), never a builtin exception or a half-read Motion.
"""

from __future__ import annotations

import functools
import os
from pathlib import Path
from typing import Callable, Iterable, Iterator

import numpy as np
from numpy.typing import NDArray

from motionlm.errors import InvalidRecordError, MotionFormatError, ShapeError
from motionlm.motion.com import WINTER_SEGMENTS, winter_com  # noqa: F401 - the readers' CoM, shared with the generator

MM_PER_M = 1000.0
LENGTH_UNITS_M: dict[str, float] = {"mm": 1e-3, "cm": 1e-2, "dm": 0.1, "m": 1.0, "in": 0.0254, "ft": 0.3048}

#: Unit inference (:func:`infer_length_unit`): the body extent (:func:`body_extent`) of a typical
#: adult, and the range of extents a human recording can have (a small child to a tall adult with
#: raised arms). The nearest candidate units differ by 2.54x (cm, in), so the estimate may be off by
#: a factor 1.5 either way and still pick the right unit.
TYPICAL_BODY_EXTENT_M = 1.7
PLAUSIBLE_BODY_EXTENT_M: tuple[float, float] = (0.6, 3.0)

#: Largest |coordinate| accepted, after conversion to metres (100 km: a recording beyond it is
#: corrupt or read with the wrong unit).
MAX_ABS_POSITION_M = 1e5
#: Largest |angle| accepted (rad; 1e5 rad is about 16,000 turns: unwrapped angles of a long spin
#: stay far below it).
MAX_ABS_ANGLE_RAD = 1e5
#: Largest |time| accepted (s, about 116 days).
MAX_ABS_TIME_S = 1e7
#: Highest frame rate accepted (Hz); so the shortest frame time is 1 microsecond.
MAX_RATE_HZ = 1e6

#: A y-up file (OpenSim, BVH, DeepMimic) to the world frame: x_w = x, y_w = -z, z_w = y.
R_WORLD_YUP: NDArray[np.float64] = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])


def fail(path: str | os.PathLike, where: str | None, message: str, *, cause: BaseException | None = None) -> MotionFormatError:
    """A MotionFormatError that names the file and the place in it (line or element)."""
    loc = f"{path}" if where is None else f"{path}: {where}"
    err = MotionFormatError(f"{loc}: {message}")
    if cause is not None:
        err.__cause__ = cause
    return err


def length_scale_m(path: str | os.PathLike, units: str, where: str) -> float:
    """Metres per file length unit; unknown unit names raise MotionFormatError."""
    key = units.strip().lower()
    if key not in LENGTH_UNITS_M:
        raise fail(path, where, f"unknown length unit {units!r}; expected one of {sorted(LENGTH_UNITS_M)}")
    return LENGTH_UNITS_M[key]


def body_extent(p: NDArray[np.float64]) -> float:
    """A pose-robust size of a body, in the points' own units: the 95th percentile over frames of
    each frame's largest distance between two of its points (joints or markers).

    p: (T, P, 3) (or (P, 3) for one pose, e.g. a BVH rest pose); NaN points (marker gaps) are
    ignored. A standing or lying adult measures about its height; a clip that crouches throughout
    measures less (about 0.7x), which :func:`infer_length_unit` tolerates.
    """
    p = np.asarray(p, dtype=np.float64)
    if p.ndim == 2:
        p = p[None]
    extents = []
    for frame in p:
        pts = frame[np.all(np.isfinite(frame), axis=1)]
        if len(pts) >= 2:
            extents.append(float(np.max(np.linalg.norm(pts[:, None, :] - pts[None, :, :], axis=-1))))
    return float(np.percentile(extents, 95)) if extents else 0.0


def infer_length_unit(extent: float, *, path: str | os.PathLike, what: str = "the body") -> str:
    """The length unit of a file that does not name one, from the body's size in file units.

    extent: :func:`body_extent` of the body in file units. Returns the unit of
    ``LENGTH_UNITS_M`` whose implied extent in metres is nearest to ``TYPICAL_BODY_EXTENT_M`` in
    log scale, among those inside ``PLAUSIBLE_BODY_EXTENT_M``.
    Raises MotionFormatError (naming the file and the sizes each unit implies) where no unit
    gives a human size: a wrong unit that runs is worse than a crash.

    Good: infer_length_unit(body_extent(rest_pose), path=p)   # 67 -> "in" (1.70 m)
    """
    fits = {u: extent * s for u, s in LENGTH_UNITS_M.items()
            if PLAUSIBLE_BODY_EXTENT_M[0] <= extent * s <= PLAUSIBLE_BODY_EXTENT_M[1]}
    if not np.isfinite(extent) or extent <= 0 or not fits:
        implied = ", ".join(f"{u}: {extent * s:.3g} m" for u, s in LENGTH_UNITS_M.items())
        raise fail(path, None, f"cannot infer the length unit: {what} measures {extent:.6g} file units, which is no "
                               f"human size in any unit ({implied}; plausible {PLAUSIBLE_BODY_EXTENT_M[0]}-"
                               f"{PLAUSIBLE_BODY_EXTENT_M[1]} m); pass units= explicitly")
    return min(fits, key=lambda u: abs(np.log(fits[u] / TYPICAL_BODY_EXTENT_M)))


def yup_to_world(p: NDArray[np.float64]) -> NDArray[np.float64]:
    """(..., 3) points of a y-up file to the z-up world frame (x_w = x, y_w = -z, z_w = y)."""
    return np.stack([p[..., 0], -p[..., 2], p[..., 1]], axis=-1)


def rot_x(a: NDArray[np.float64]) -> NDArray[np.float64]:
    """(...,) angles in rad -> (..., 3, 3) rotations about x."""
    c, s = np.cos(a), np.sin(a)
    o, z = np.ones_like(a), np.zeros_like(a)
    return np.stack([o, z, z, z, c, -s, z, s, c], axis=-1).reshape(np.shape(a) + (3, 3))


def rot_y(a: NDArray[np.float64]) -> NDArray[np.float64]:
    c, s = np.cos(a), np.sin(a)
    o, z = np.ones_like(a), np.zeros_like(a)
    return np.stack([c, z, s, z, o, z, -s, z, c], axis=-1).reshape(np.shape(a) + (3, 3))


def rot_z(a: NDArray[np.float64]) -> NDArray[np.float64]:
    c, s = np.cos(a), np.sin(a)
    o, z = np.ones_like(a), np.zeros_like(a)
    return np.stack([c, -s, z, s, c, z, z, z, o], axis=-1).reshape(np.shape(a) + (3, 3))


ROT_BY_AXIS = {"x": rot_x, "y": rot_y, "z": rot_z}


def rot_axis_angle(axis: NDArray[np.float64], angle_rad: NDArray[np.float64]) -> NDArray[np.float64]:
    """Rodrigues: a unit axis (3,) and (T,) angles -> (T, 3, 3)."""
    k = np.asarray(axis, dtype=np.float64)
    k = k / np.linalg.norm(k)
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    a = np.asarray(angle_rad, dtype=np.float64)[..., None, None]
    return np.eye(3) + np.sin(a) * K + (1.0 - np.cos(a)) * (K @ K)


def quat_wxyz_to_matrix(q: NDArray[np.float64]) -> NDArray[np.float64]:
    """(..., 4) quaternions (w, x, y, z), normalised here -> (..., 3, 3)."""
    q = np.asarray(q, dtype=np.float64)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    return np.stack(
        [
            1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
            2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
            2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y),
        ],
        axis=-1,
    ).reshape(q.shape[:-1] + (3, 3))


def heading_frame(forward_world: NDArray[np.float64], fallback_world: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
    """Body frames (T, 3, 3) from a per-frame forward direction (T, 3): columns forward, left, up.

    The frame is the heading only: up is the world z axis and forward the horizontal part of
    ``forward_world``. Where that is shorter than 0.3 (the body faces up or down, e.g. lying
    prone), the horizontal part of ``fallback_world`` is used; frames where both vanish take the
    nearest valid heading.
    """
    f = np.array(forward_world, dtype=np.float64, copy=True)
    f[:, 2] = 0.0
    n = np.linalg.norm(f, axis=1)
    if fallback_world is not None:
        g = np.array(fallback_world, dtype=np.float64, copy=True)
        g[:, 2] = 0.0
        gn = np.linalg.norm(g, axis=1)
        use = (n < 0.3) & (gn > n)
        f[use], n[use] = g[use], gn[use]
    ok = n > 1e-9
    if not np.any(ok):
        f[:] = (1.0, 0.0, 0.0)
        n[:] = 1.0
    elif not np.all(ok):
        idx = np.flatnonzero(ok)
        nearest = idx[np.clip(np.searchsorted(idx, np.arange(len(f))), 0, len(idx) - 1)]
        f[~ok], n[~ok] = f[nearest[~ok]], n[nearest[~ok]]
    f = f / n[:, None]
    up = np.broadcast_to(np.array([0.0, 0.0, 1.0]), f.shape)
    left = np.cross(up, f)
    return np.stack([f, left, up], axis=-1)


def frame_from_left(left_world: NDArray[np.float64]) -> NDArray[np.float64]:
    """Heading frames (T, 3, 3) from a per-frame left direction (e.g. left hip - right hip)."""
    up = np.array([0.0, 0.0, 1.0])
    forward = np.cross(left_world, up)
    return heading_frame(forward)


def readonly(arr: NDArray) -> NDArray:
    """A read-only copy of an array (records never share writeable buffers)."""
    out = np.array(arr, copy=True)
    out.flags.writeable = False
    return out


def hand_over(arr: NDArray) -> NDArray:
    """``arr`` made read-only in place and returned, for a reader passing arrays it built (and will
    not touch again) to a record: a float64 array frozen down to its base is kept by the record
    without a copy (``motion.record._readonly``), so a large recording is not held twice. Views of
    a writeable array stay writeable (the record copies those)."""
    if isinstance(arr, np.ndarray) and arr.base is None:
        arr.flags.writeable = False
    return arr


def resolve(path: str | os.PathLike) -> Path:
    p = Path(path)
    if not p.exists():
        raise FileNotFoundError(f"{p}: no such motion file")
    return p


def is_number(v: str) -> bool:
    """Whether ``float(v)`` accepts the string (to name the bad field after a failed conversion)."""
    try:
        float(v)
        return True
    except ValueError:
        return False


def read_text(path: Path, expected: str) -> str:
    """The UTF-8 text of a file (a leading BOM dropped); a file that is not UTF-8 raises
    MotionFormatError "not a UTF-8 text file; expected <expected>"."""
    try:
        return path.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError as exc:
        raise fail(path, None, f"not a UTF-8 text file; expected {expected}", cause=exc) from exc


def read_xml(path: Path, root_tag: str, *, malformed_hint: str, root_hint: str = ""):
    """The root element of an XML file, parsed without entity expansion or network access.

    Malformed XML raises MotionFormatError "malformed XML (<msg>); <malformed_hint>" at its line;
    a root other than ``<root_tag>`` raises "root element is <x>; expected <root_tag><root_hint>".
    """
    from lxml import etree

    try:
        root = etree.parse(str(path), etree.XMLParser(resolve_entities=False, no_network=True)).getroot()
    except etree.XMLSyntaxError as exc:
        raise fail(path, f"line {exc.lineno}", f"malformed XML ({exc.msg}); {malformed_hint}", cause=exc) from exc
    except (OSError, UnicodeError, ValueError) as exc:  # lxml reports a bad byte past its first buffer as OSError
        raise fail(path, None, f"unreadable XML ({exc}); {malformed_hint}", cause=exc) from exc
    if root.tag != root_tag:
        raise fail(path, f"line {root.sourceline}", f"root element is <{root.tag}>; expected <{root_tag}>{root_hint}")
    return root


# --------------------------------------------------------------------------------------------
# Validation
# --------------------------------------------------------------------------------------------


def check_rate_hz(path: str | os.PathLike, where: str, rate_hz: float, *, name: str) -> float:
    """A frame rate from a header: finite and in (0, MAX_RATE_HZ], else MotionFormatError."""
    if not (np.isfinite(rate_hz) and 0.0 < rate_hz <= MAX_RATE_HZ):
        raise fail(path, where, f"{name} is {float(rate_hz):g}; expected a frame rate in (0, {MAX_RATE_HZ:g}] Hz")
    return float(rate_hz)


def first_bad_row(values: NDArray[np.float64], bound: float, *, allow_nan: bool = False) -> int | None:
    """Index (axis 0) of the first row holding a non-finite value or one beyond ``bound``, else None.

    values: (T, ...); allow_nan: NaN counts as a gap (allowed), +-inf never does. Checked in blocks
    of rows, so the temporaries stay small next to a large recording."""
    n = len(values)
    per_row = max(1, int(np.prod(np.shape(values)[1:])))
    step = max(1, (1 << 18) // per_row)
    for a in range(0, n, step):
        block = values[a:a + step]
        with np.errstate(invalid="ignore"):
            ok = np.abs(block) <= bound
        if allow_nan:
            ok |= np.isnan(block)
        bad = ~ok.reshape(len(block), -1).all(axis=1)
        if np.any(bad):
            return a + int(np.flatnonzero(bad)[0])
    return None


def check_bounded(path: str | os.PathLike, values: NDArray[np.float64], bound: float, where: Callable[[int], str],
                  what: str, unit: str, *, allow_nan: bool = False) -> None:
    """Raise MotionFormatError at the first row (axis 0) of ``values`` that is non-finite or beyond
    +-bound; ``where(row)`` names its place in the file (line or element)."""
    k = first_bad_row(values, bound, allow_nan=allow_nan)
    if k is None:
        return
    row = np.asarray(values[k], dtype=np.float64).ravel()
    bad = float(row[~((np.abs(row) <= bound) | (allow_nan & np.isnan(row)))][0])
    holds = f"{what} holds" if what else "holds"
    raise fail(path, where(k), f"{holds} {bad:g}; expected finite values within +-{bound:.0e} {unit}".rstrip()
               + " (a corrupt number, or the wrong length unit?)")


def check_times_s(path: str | os.PathLike, times_s: NDArray[np.float64], where: Callable[[int], str]) -> None:
    """Times (T,) must be finite, within +-MAX_ABS_TIME_S and strictly increasing (a duplicate time
    is an error, not a frame to drop: which of the two is right cannot be known)."""
    check_bounded(path, times_s[:, None], MAX_ABS_TIME_S, where, "the time", "s")
    step = np.diff(times_s)
    if np.any(step <= 0):
        k = int(np.flatnonzero(step <= 0)[0]) + 1
        raise fail(path, where(k), f"time {float(times_s[k]):g} s after {float(times_s[k - 1]):g} s; expected strictly increasing times")


def check_motion(path: str | os.PathLike, motion):
    """The Motion a reader built, checked: every point, the CoM, the body frame and the skeleton
    finite, positions within +-MAX_ABS_POSITION_M. Returns it; raises MotionFormatError."""
    def where(name):
        return lambda k: f"frame {k} ({name})"

    for name, arr in motion.points_world_m.items():
        check_bounded(path, arr, MAX_ABS_POSITION_M, where(f"point {name!r}"), f"point {name!r}", "m")
    check_bounded(path, motion.com_world_m, MAX_ABS_POSITION_M, where("CoM"), "the CoM", "m")
    check_bounded(path, motion.R_world_body, 1.0 + 1e-6, where("body frame"), "the body frame", "")
    if motion.skeleton is not None:
        check_bounded(path, motion.skeleton.p_world_m, MAX_ABS_POSITION_M, where("skeleton"), "the skeleton", "m")
    return motion


def guarded(reader):
    """Wrap a reader ``reader(path, ...)``: a MemoryError, RecursionError or a record the data
    cannot make (InvalidRecordError, ShapeError) becomes a MotionFormatError naming the file, and
    a returned Motion is checked by :func:`check_motion`."""

    @functools.wraps(reader)
    def read(path, *args, **kwargs):
        try:
            out = reader(path, *args, **kwargs)
        except MemoryError as exc:
            size = _size_text(path)
            raise fail(path, None, f"out of memory reading this {size} file; expected a recording that fits in memory "
                       "(split it, or read it on a machine with more memory)", cause=exc) from None
        except RecursionError as exc:
            raise fail(path, None, "nested too deeply to read; expected a motion file (is it corrupt?)", cause=exc) from None
        except (InvalidRecordError, ShapeError) as exc:
            raise fail(path, None, f"the file's values do not make a valid motion ({exc})", cause=exc) from exc
        if hasattr(out, "points_world_m") and hasattr(out, "com_world_m"):
            check_motion(path, out)
        return out

    return read


def _size_text(path) -> str:
    try:
        return f"{os.path.getsize(path) / 2 ** 20:.1f} MiB"
    except (OSError, TypeError, ValueError):
        return "large"


# --------------------------------------------------------------------------------------------
# Rows of numbers (TRC, MOT, BVH)
# --------------------------------------------------------------------------------------------


def text_lines(text: str, start_line: int = 1) -> Iterator[tuple[int, str]]:
    """(1-based line number, line with its "\\n") over a text, lazily: one line in memory at a time
    (``io.StringIO`` would hold a 4-byte-per-character copy of the whole text). A ``\\r\\n`` line
    keeps its ``\\r`` (the callers strip it); a text of bare ``\\r`` breaks is split on those."""
    if "\n" not in text and "\r" in text:
        text = text.replace("\r", "\n")
    pos, ln, n = 0, start_line, len(text)
    while pos < n:
        end = text.find("\n", pos)
        end = n if end < 0 else end + 1
        yield ln, text[pos:end]
        pos, ln = end, ln + 1


def _number_shape(s: str) -> tuple[int, bool]:
    """How a number is written: (digits after the point, has an exponent): to spot a cut-off last value."""
    mant, _, exp = s.lower().partition("e")
    return (len(mant) - mant.index(".") - 1 if "." in mant else -1), bool(exp)


def parse_rows(
    path: str | os.PathLike,
    lines: Iterable[tuple[int, str]],
    *,
    n_cols: int,
    split: Callable[[str], list[str]],
    column_name: Callable[[int], str],
    n_expected: int | None = None,
    gaps_from: int | None = None,
    what: str = "columns",
    row_label: str | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Rows of numbers, one per non-blank line, parsed into one float64 block (no lists of floats).

    lines: (line number, text) pairs; split: a line -> its fields; column_name(j) names column j in
    messages; gaps_from: columns from this one on may be empty or NaN (a marker gap, read as NaN);
    elsewhere NaN and, in every column, +-inf are errors; row_label: messages say "<row_label> k: "
    after the line (e.g. "frame 3: "). Returns (values (N, n_cols), line numbers (N,)).

    Truncation: a row with another number of fields is an error; so is a last line without a line
    break whose last value is empty or written with fewer decimals (or without the exponent) than
    the same column in the row above: the file was cut inside its last number. A complete file
    without a final line break passes (its last value looks like the others).
    """
    size = os.path.getsize(path) if os.path.exists(path) else 0
    cap = max(16, size // max(2 * n_cols, 1) + 1)  # no row is shorter than a digit and a separator per column
    chunk = np.empty((min(n_expected, cap) if n_expected is not None and n_expected > 0 else min(4096, cap), n_cols))
    chunks: list[NDArray[np.float64]] = []
    line_nos: list[int] = []
    r = 0
    prev: list[str] | None = None
    last: tuple[int, str, list[str]] | None = None
    def where(ln: int, j: int | None) -> tuple[str, str, str]:
        """(place, message prefix, message suffix) of row ``n_rows`` at line ``ln``, column ``j``."""
        col = "" if j is None else f"column {j + 1} ({column_name(j)})"
        if row_label is None:
            return (f"line {ln}, {col}" if col else f"line {ln}"), "", ""
        return f"line {ln}", f"{row_label} {n_rows}: ", (f" (in {col})" if col else "")

    n_rows = 0
    for ln, line in lines:
        fields = split(line)
        if not fields or (len(fields) == 1 and not fields[0].strip()):
            continue
        while len(fields) > n_cols and not fields[-1].strip():
            fields.pop()
        if len(fields) != n_cols:
            place, pre, _ = where(ln, None)
            raise fail(path, place, f"{pre}expected {n_cols} {what}, got {len(fields)}; is the file truncated?")
        if r == len(chunk):
            chunks.append(chunk)
            chunk = np.empty((max(1024, min(sum(len(c) for c in chunks), cap)), n_cols))
            r = 0
        try:
            chunk[r] = fields
        except ValueError:
            chunk[r] = _slow_row(path, fields, gaps_from, lambda j: where(ln, j))
        row = chunk[r]
        if not np.all(np.isfinite(row)):
            fin = np.isfinite(row)
            if gaps_from is not None:
                fin[gaps_from:] |= np.isnan(row[gaps_from:])
            if not np.all(fin):
                j = int(np.flatnonzero(~fin)[0])
                place, pre, post = where(ln, j)
                raise fail(path, place, f"{pre}NaN or inf ({fields[j].strip()!r}){post}; expected a finite number")
        line_nos.append(ln)
        r += 1
        n_rows += 1
        if last is not None:
            prev = last[2]
        last = (ln, line, fields)
    chunks.append(chunk[:r])
    values = chunks[0] if len(chunks) == 1 else np.concatenate(chunks)
    del chunks, chunk
    if last is not None and not last[1].endswith("\n"):
        ln, _, fields = last
        cut = fields[-1].strip()
        above = prev[-1].strip() if prev is not None else cut
        if not cut or (above and _number_shape(cut) != _number_shape(above)):
            raise fail(path, f"line {ln}, column {n_cols} ({column_name(n_cols - 1)})",
                       f"the last line ends without a line break in {cut!r}, written unlike the row above ({above!r}); "
                       "the file looks cut inside its last number. If it is complete, end it with a line break")
    return values, np.asarray(line_nos, dtype=np.int64)


def _slow_row(path, fields: list[str], gaps_from: int | None, where) -> list[float]:
    """One row field by field, to name the bad field (or read the empty fields of a marker gap)."""
    out = []
    for j, f in enumerate(fields):
        s = f.strip()
        if s == "" and gaps_from is not None and j >= gaps_from:
            out.append(np.nan)
            continue
        try:
            out.append(float(s))
        except ValueError as exc:
            place, pre, post = where(j)
            raise fail(path, place, f"{pre}expected a number, got {s!r}{post}", cause=exc) from exc
    return out
