"""C3D marker files (Vicon, Qualisys, Motion Analysis; the KIT and CMU databases), read with the
``c3d`` package from PyPI.

Layout (the C3D standard): a 512-byte header (byte 0 the parameter block number, byte 1 the key
0x50), a parameter section of groups (``POINT:LABELS``, ``POINT:UNITS``, ``POINT:RATE``,
``POINT:SCALE``, ``POINT:X_SCREEN``/``Y_SCREEN``, ``ANALOG:*``, ``FORCE_PLATFORM:*``), then one
record per frame: per point x, y, z and a residual word (negative: the point is invalid in that
frame), then the analog samples.

What the reader does:

- **markers**: ``POINT:LABELS`` (trailing spaces dropped; a label prefix ``Subject:`` is matched
  as in TRC, see ``markersets``); the same marker-role mapping and marker-set recognition as TRC
  (``trc.motion_from_markers``: one code path), options ``markers=``, ``hands_tracked=``, ...
- **units**: ``POINT:UNITS`` (mm, cm, m, in, ...); a file without it gets the unit whose
  body size is human (``_common.infer_length_unit``, as BVH): ``meta["units"]`` the unit applied,
  ``meta["units_inferred"]`` True, ``meta["units_in_file"]`` None.
- **frame rate**: ``POINT:RATE`` (else the header's); times are ``k / rate`` from 0;
  ``meta["first_frame"]`` keeps the file's first frame number.
- **gaps**: a negative residual (or a non-finite coordinate) is a gap (NaN); a gap in a marker a
  role uses raises MotionFormatError, as in TRC.
- **up axis**: ``up_axis="auto"`` takes the vertical from ``POINT:Y_SCREEN`` (the axis drawn
  upwards: ``+Z`` for most lab files, ``+Y`` for y-up exporters) and the forward axis from
  ``X_SCREEN``; a file without them is taken as z up (most lab C3D files), and
  ``meta["up_axis_in_file"]`` says ``"+Z (assumed)"``. ``up_axis="y"`` or ``"z"`` overrides.
- **not read**: analog channels and force plates (``FORCE_PLATFORM``): no ``contacts_truth``
  from a C3D file; pass a MOT file to the TRC reader for plate truth.

Every malformed, truncated or inconsistent file raises MotionFormatError naming the file and
the header field, parameter or frame; the library's own exceptions and warnings are wrapped.
The frame count is checked against the file size before anything is allocated, so memory stays
a small multiple of the file.
"""

from __future__ import annotations

import os
import warnings
from typing import Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

from motionlm.errors import ConfigError, MotionFormatError
from motionlm.motion.readers._common import (LENGTH_UNITS_M, body_extent, fail, first_bad_row, infer_length_unit,
                                             length_scale_m, resolve)
from motionlm.motion.readers.trc import HAND_OFFSET_M, marker_block_layout, motion_from_markers
from motionlm.motion.record import Motion

C3D_KEY = 0x50
PROCESSORS = {84: "Intel", 85: "DEC", 86: "MIPS"}
UP_AXES: tuple[str, ...] = ("auto", "y", "z")
#: A coordinate farther than this from the origin (after conversion to metres) is not a body marker.
MAX_COORDINATE_M = 1.0e4
MAX_FRAME_RATE_HZ = 1.0e5
_BLOCK = 512


def sniff(head: str) -> bool:
    """Whether a file's first bytes (decoded as in ``detect_format``) look like C3D: byte 1 is the
    key 0x50 ('P') and byte 0, the parameter block number, is a control character other than a
    tab or line break (no text format starts like that)."""
    return len(head) >= 2 and head[1] == "P" and 0 < ord(head[0]) < 32 and head[0] not in "\t\n\r"


def _axis_rotation(path, x_screen: str, y_screen: str) -> NDArray[np.float64]:
    """R (3, 3) taking file coordinates to the world (z up): world z = the Y_SCREEN axis, world x
    = the X_SCREEN axis (or the first file axis orthogonal to up), world y = z x x."""
    def unit(s: str, name: str) -> NDArray[np.float64]:
        s = s.strip().upper()
        if len(s) != 2 or s[0] not in "+-" or s[1] not in "XYZ":
            raise fail(path, f"parameter POINT:{name}", f"expected '+X', '-Y', ... (a sign and an axis), got {s!r}")
        v = np.zeros(3)
        v[" XYZ".index(s[1]) - 1] = 1.0 if s[0] == "+" else -1.0
        return v

    up = unit(y_screen, "Y_SCREEN")
    fwd = unit(x_screen, "X_SCREEN")
    if abs(float(fwd @ up)) > 0.5:
        fwd = next(e for e in np.eye(3) if abs(float(e @ up)) < 0.5)
    left = np.cross(up, fwd)
    return np.stack([fwd, left, up])  # rows: world x, y, z in file coordinates


def _param_string(reader, key: str) -> str | None:
    p = reader.get(key)
    if p is None:
        return None
    return p.string_value.strip()


def read_c3d(
    path: str | os.PathLike,
    *,
    markers: Mapping[str, Sequence[str] | str] | None = None,
    up_axis: str = "auto",
    body_frame: str = "pelvis",
    hand_offset_m: float = HAND_OFFSET_M,
    floor_height_m: float = 0.0,
    subject_height_m: float | None = None,
    hands_tracked: bool | None = None,
) -> Motion:
    """A C3D marker file as a Motion (metres, z up): see the module docstring.

    markers, body_frame, hand_offset_m, hands_tracked: as for ``read_trc`` (marker roles; the
    marker set is recognised by its names). up_axis: "auto" (from POINT:X_SCREEN/Y_SCREEN, z up
    where absent), "y" (x_w = x, y_w = -z, z_w = y, as TRC) or "z" (kept).
    Raises MotionFormatError (file, field or frame, what was expected) for malformed input.
    """
    if up_axis not in UP_AXES:
        raise ConfigError(f"up_axis must be one of {UP_AXES}, got {up_axis!r}")
    if body_frame not in ("pelvis", "walking"):
        raise ConfigError(f"body_frame must be 'pelvis' or 'walking', got {body_frame!r}")
    path = resolve(path)

    def layout(labels: list[str]) -> tuple[list[str | None], int]:
        return marker_block_layout(path, labels, markers=markers, hands_tracked=hands_tracked,
                                   where="parameter POINT:LABELS")

    times, block, columns, n_joints, meta = _read_points(path, up_axis, layout)
    labels = meta.pop("c3d_labels")
    views = {}
    for c, name in enumerate(columns):
        if name is not None:
            views[name] = v = block[:, c, :]
            v.flags.writeable = False  # frozen views of the block, which motion_from_markers then freezes
    return motion_from_markers(
        path, times, {name: views[name] for name in labels}, meta=meta, markers=markers,
        names_where="parameter POINT:LABELS", frame_where=lambda k: f"frame {int(meta['first_frame']) + k}",
        body_frame=body_frame, hand_offset_m=hand_offset_m, floor_height_m=floor_height_m,
        subject_height_m=subject_height_m, hands_tracked=hands_tracked, skeleton_out=block[:, :n_joints, :])


def _read_points(path, up_axis: str, layout) -> tuple[NDArray, NDArray, list[str | None], int, dict]:
    """(times_s (T,), block (T, C, 3) metres world frame with NaN gaps, its columns (marker name,
    or None for a skeleton joint still to compute), the skeleton's joint count J, meta).

    ``layout(labels)`` orders the block (``trc.marker_block_layout``): the skeleton's joints first,
    so the skeleton is a view of the block (its joints that are markers are read in place). The
    block is left writeable for the joints still to compute."""
    import c3d  # the PyPI package; imported here so the other readers do not need it

    size = path.stat().st_size
    with open(path, "rb") as fh:
        head = fh.read(_BLOCK)
        if len(head) < _BLOCK or head[1] != C3D_KEY:
            raise fail(path, "header", f"not a C3D file: expected a 512-byte header with the key 0x50 at byte 1, "
                       f"got {len(head)} bytes starting {head[:4]!r}")
        param_block = head[0]
        if param_block < 1 or param_block * _BLOCK > size:
            raise fail(path, "header byte 0", f"parameter block {param_block} lies outside the {size}-byte file; is it truncated?")
        fh.seek((param_block - 1) * _BLOCK + 3)
        proc = fh.read(1)
        if not proc or proc[0] not in PROCESSORS:
            raise fail(path, "parameter section", f"processor type {proc[0] if proc else None}; expected 84 (Intel), 85 (DEC) or 86 (MIPS)")
        fh.seek(0)
        try:
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                reader = c3d.Reader(fh)
                info = _check_parameters(path, reader, size)
                if up_axis == "auto":
                    R, up = info["R_world_file"], info["up"]
                else:  # the same conventions as TRC: "y" up (x_w = x, y_w = -z, z_w = y) or "z" up (kept)
                    R, up = _axis_rotation(path, "+X", "+Y" if up_axis == "y" else "+Z"), f"+{up_axis.upper()} (given)"
                RT_m = R.T * info["scale_m"]  # file units -> metres, file axes -> world
                T = info["n_frames"]
                columns, n_joints = layout(info["labels"])  # missing marker roles fail here, before the frames
                col = {name: c for c, name in enumerate(columns) if name is not None}
                where = np.array([col[name] for name in info["labels"]])  # file point -> block column
                world = np.empty((T, len(columns), 3), dtype=np.float64)  # filled frame by frame: no second copy
                world[:, [c for c, name in enumerate(columns) if name is None]] = np.nan  # computed later
                k = 0
                for k_frame, (_, frame, _) in enumerate(reader.read_frames(copy=False, check_nan=True)):
                    if k_frame >= T:
                        raise fail(path, f"frame {info['first_frame'] + k_frame}", f"more frames than the header's {T}")
                    xyz = frame[:, :3] @ RT_m
                    xyz[frame[:, 3] < 0] = np.nan
                    world[k_frame, where] = xyz
                    k = k_frame + 1
        except MotionFormatError:
            raise
        except Exception as exc:  # noqa: BLE001 - the library raises asserts, ValueError, struct.error, KeyError...
            raise fail(path, None, f"malformed C3D file ({type(exc).__name__}: {exc}); expected a C3D file "
                       "as Vicon, Qualisys or the c3d package write it", cause=exc) from exc
    eof = [str(w.message) for w in caught if "end of file" in str(w.message).lower()]
    if k != T or eof:
        raise fail(path, f"frame {info['first_frame'] + k}", f"the header promises {T} frames but the file ends after {k}; is it truncated?")
    units_inferred = not info["units_given"]
    if units_inferred:  # no POINT:UNITS: the unit whose body size is human (the data were scaled as mm)
        mm = LENGTH_UNITS_M["mm"]
        unit = infer_length_unit(body_extent(world[:: max(1, T // 200)] / mm), path=path, what="the markers")
        world *= LENGTH_UNITS_M[unit] / mm
        info["units"] = unit
    t = first_bad_row(world, MAX_COORDINATE_M, allow_nan=True)  # NaN: a gap; checked in blocks of rows
    if t is not None:
        row = world[t]  # (C, 3)
        n = int(np.flatnonzero(~((np.abs(row) <= MAX_COORDINATE_M) | np.isnan(row)).all(axis=1))[0])
        raise fail(path, f"frame {info['first_frame'] + int(t)} (marker {columns[n]})",
                   f"coordinate {world[t, n].tolist()} m is beyond {MAX_COORDINATE_M:g} m; expected a marker position "
                   f"(check POINT:UNITS={info['units']!r} and POINT:SCALE)")
    times = np.arange(T, dtype=np.float64) / info["rate_hz"]
    meta = {"source": str(path), "format": "c3d", "frame_rate_hz": info["rate_hz"], "units_in_file": info["units"] if info["units_given"] else None,
            "units": info["units"], "units_inferred": units_inferred,
            "up_axis_in_file": up, "first_frame": info["first_frame"],
            "c3d_processor": PROCESSORS[proc[0]], "analog_channels_ignored": info["analog_used"],
            "c3d_labels": info["labels"]}
    return times, world, columns, n_joints, meta


def _check_parameters(path, reader, size: int) -> dict:
    """The point parameters of an opened c3d.Reader, checked: labels, rate, scale, units, axes,
    and that the frames the header promises fit in the file."""
    n_points = int(reader.point_used)
    if n_points < 1:
        raise fail(path, "parameter POINT:USED", f"{n_points} points; expected a marker file (POINT:USED >= 1)")
    lab = reader.get("POINT:LABELS")
    if lab is None:
        raise fail(path, "parameter POINT:LABELS", "missing; expected one label per point")
    labels = [str(s).strip() for s in lab.string_array.reshape(-1)][:n_points]
    if len(labels) < n_points:
        raise fail(path, "parameter POINT:LABELS", f"{len(labels)} labels for POINT:USED={n_points} points")
    if any(not s for s in labels):
        raise fail(path, "parameter POINT:LABELS", f"empty label for point {labels.index('') + 1}; expected a name per point")
    if len(set(labels)) != len(labels):
        dup = sorted({s for s in labels if labels.count(s) > 1})
        raise fail(path, "parameter POINT:LABELS", f"duplicate labels {dup}; expected unique names")
    rate = float(reader.point_rate)
    if not (np.isfinite(rate) and 0 < rate <= MAX_FRAME_RATE_HZ):
        raise fail(path, "parameter POINT:RATE", f"frame rate {rate} Hz; expected a finite rate in (0, {MAX_FRAME_RATE_HZ:g}]")
    scale = float(reader.point_scale)
    if not (np.isfinite(scale) and scale != 0):
        raise fail(path, "parameter POINT:SCALE", f"scale {scale}; expected a finite non-zero number (negative: float data)")
    first, last = int(reader.first_frame), int(reader.last_frame)
    n_frames = last - first + 1
    if n_frames < 2:
        raise fail(path, "header (first/last frame)", f"frames {first}..{last}; expected at least 2 frames")
    word = 4 if scale < 0 else 2
    analog_used = int(reader.analog_used)
    per_frame = 4 * n_points * word + analog_used * int(reader.analog_per_frame) * word
    data_block = int(reader.header.data_block)
    room = size - (data_block - 1) * _BLOCK
    if data_block < 2 or per_frame * n_frames > room:
        raise fail(path, "header (data block, frames)", f"{n_frames} frames of {per_frame} bytes from block {data_block} "
                   f"need {per_frame * n_frames} bytes, the file has {max(room, 0)}; is it truncated?")
    units_raw = _param_string(reader, "POINT:UNITS")
    units = units_raw if units_raw else "mm"  # without POINT:UNITS, read as mm, then inferred from the body's size
    scale_m = length_scale_m(path, units_raw or "mm", "parameter POINT:UNITS")
    screen = reader.get_screen_axis()
    if screen is None:
        x_s, y_s, up = "+X", "+Z", "+Z (assumed)"
    else:
        x_s, y_s = screen[0].strip(), screen[1].strip()
        up = y_s.upper()
    return {"n_points": n_points, "labels": labels, "rate_hz": rate, "n_frames": n_frames, "first_frame": first,
            "scale_m": scale_m, "units": units, "units_given": bool(units_raw), "R_world_file": _axis_rotation(path, x_s, y_s),
            "up": up, "analog_used": analog_used}
