"""Is a recording plausible as a human motion in metres, z up, on a floor? One row per motion.

:func:`measure_plausibility` gives the figures of one motion, :func:`plausibility_warnings` the
ones outside :data:`PLAUSIBLE_RANGES`. The prepare app writes one row per motion to
``plausibility.csv`` (columns :data:`PLAUSIBILITY_COLUMNS`; ``motion_id`` and ``body_height_m`` are
read by other tools) and prints it; ``data.strict=true`` turns a warning into an error.

Measures (``nan`` / empty where the motion cannot say):

- ``body_height_m``: the subject height the file declares (``meta["subject_height_m"]``,
  ``body_height_from: file``), else the top of the body (every point and skeleton node) above the
  floor level at its most upright frames (the 99th percentile over frames; ``measured``). A motion
  that is never upright (a crawl: never taller than wide, :data:`UPRIGHT_MIN_RATIO`) reads low and
  is not checked against the range.
- ``floor_offset_m``, ``floor_tilt_deg``: ``meta["floor"]`` where the floor was estimated
  (``height_m``, ``tilt_deg``; ``floor_from: estimated``), else the offset is the floor level (the
  5th percentile over frames of the lower foot's height) above the motion's floor surface, and
  the tilt is left empty (``floor_from: feet``). Foot points that are markers rest 2-5 cm above the
  floor, so a few centimetres here are normal.
- ``frame_rate_hz`` (from the frame times), ``duration_s``, ``n_frames``;
- ``fastest_point``, ``fastest_speed_m_s``: the point with the highest frame-to-frame speed (no
  smoothing: a marker glitch shows here);
- ``units``, ``units_inferred`` (``meta["units"]``/``meta["units_inferred"]``, or the TRC header's
  ``units_in_file``), ``treadmill``, ``belt_speed_m_s`` (``meta["treadmill"]``);
- ``unsupported_share``, ``flight_tokens``: the share of the motion's time in flight (no limb in
  contact) and the number of flight intervals; the segmentation measures these, so the caller
  passes them (:func:`motionlm.prepare.plausibility_row`).
"""

from __future__ import annotations

import math
from typing import Any, Mapping

import numpy as np

from motionlm.motion.record import Motion

#: name -> (low, high), None: unbounded. Ranges for adult and adolescent humans in metres on a
#: level floor: a person 1.0-2.3 m tall, recorded at >= 20 Hz, no point faster than 15 m/s (a
#: thrown hand reaches about 10), the floor within 10 cm of z = 0 (sole markers add 2-5 cm) and
#: tilted by at most 5 deg, at most half of the time without any contact (a sprint's flight is
#: about 40 %; more is a detector that lost the contacts: a treadmill, wrong units).
PLAUSIBLE_RANGES: dict[str, tuple[float | None, float | None]] = {
    "body_height_m": (1.0, 2.3),
    "frame_rate_hz": (20.0, None),
    "fastest_speed_m_s": (None, 15.0),
    "floor_offset_m": (-0.10, 0.10),
    "floor_tilt_deg": (None, 5.0),
    "unsupported_share": (None, 0.5),
}

#: a frame is upright when the body's vertical extent is at least this multiple of its horizontal
#: extent (walking and standing: 1.3-2.8; on hands and knees: about 0.25); a motion with no upright
#: frame (99th percentile) has no standing height to check
UPRIGHT_MIN_RATIO = 1.0

#: what to check when a value is out of range
_HINTS = {
    "body_height_m": "check the length units (a file in inches or cm read as another unit), or a motion that never stands",
    "frame_rate_hz": "check the frame times / DataRate of the file",
    "fastest_speed_m_s": "a marker glitch or swapped labels, or wrong length units",
    "floor_offset_m": "the floor is not at z = 0: give floor_height_m, or check the up axis and a BVH root offset",
    "floor_tilt_deg": "the floor is tilted: check the up axis or the calibration",
    "unsupported_share": "the contacts were lost: a treadmill, a drifting floor or wrong units",
}

PLAUSIBILITY_COLUMNS: tuple[str, ...] = (
    "motion_id", "source", "format", "body_height_m", "body_height_from", "floor_offset_m", "floor_tilt_deg",
    "floor_from", "frame_rate_hz", "duration_s", "n_frames", "unsupported_share", "flight_tokens", "fastest_point",
    "fastest_speed_m_s", "units", "units_inferred", "treadmill", "belt_speed_m_s", "warnings",
)


def _number(value: Any) -> float:
    try:
        out = float(value)
    except (TypeError, ValueError):
        return math.nan
    return out if math.isfinite(out) else math.nan


def measure_plausibility(motion: Motion, *, motion_id: str = "", unsupported_share: float = math.nan,
                         flight_tokens: int | None = None) -> dict[str, Any]:
    """The plausibility figures of one motion (module docstring), a dict keyed by
    :data:`PLAUSIBILITY_COLUMNS` with ``warnings`` ('; '-joined :func:`plausibility_warnings`)."""
    meta = motion.meta
    t = motion.times_s
    feet_z = np.minimum(motion.points_world_m["LF"][:, 2], motion.points_world_m["RF"][:, 2])  # (T,)
    floor_surface_m = next((s.height_m for s in motion.surfaces if s.kind == "floor"), 0.0)
    floor_level_m = float(np.percentile(feet_z, 5))
    floor_meta = meta.get("floor") if isinstance(meta.get("floor"), Mapping) else None
    if floor_meta is not None:
        floor_offset_m, floor_tilt_deg, floor_from = _number(floor_meta.get("height_m")), _number(floor_meta.get("tilt_deg")), "estimated"
    else:
        floor_offset_m, floor_tilt_deg, floor_from = floor_level_m - floor_surface_m, math.nan, "feet"
    declared = _number(meta.get("subject_height_m"))
    if math.isfinite(declared):
        height_m, height_from = declared, "file"
    else:
        clouds = [np.stack(list(motion.points_world_m.values()), axis=1)]  # (T, P, 3)
        if motion.skeleton is not None:
            clouds.append(np.asarray(motion.skeleton.p_world_m))  # (T, N, 3)
        cloud = np.concatenate(clouds, axis=1)  # (T, P + N, 3)
        top_z = np.max(cloud[:, :, 2], axis=1)  # (T,)
        height_m, height_from = float(np.percentile(top_z, 99)) - floor_level_m, "measured"
        # upright: taller than wide (a ratio, so a file in the wrong units is still checked)
        tall = (top_z - np.min(cloud[:, :, 2], axis=1)) / np.maximum(
            np.linalg.norm(np.ptp(cloud[:, :, :2], axis=1), axis=1), 1e-9)  # (T,)
        if float(np.percentile(tall, 99)) < UPRIGHT_MIN_RATIO:
            height_from = "measured, never upright (not checked)"
    dt_s = np.diff(t)  # (T-1,)
    fastest_point, fastest_m_s = "", math.nan
    for name, p in motion.points_world_m.items():
        v = float(np.max(np.linalg.norm(np.diff(p, axis=0), axis=1) / dt_s))
        if not v <= fastest_m_s:  # the first point, or a faster one
            fastest_point, fastest_m_s = name, v
    treadmill = meta.get("treadmill") if isinstance(meta.get("treadmill"), Mapping) else None
    belt = treadmill.get("belt_velocity_m_s") if treadmill else None
    belt_speed = float(np.linalg.norm(np.asarray(belt, dtype=float))) if belt is not None else math.nan
    units_inferred = meta.get("units_inferred")
    row: dict[str, Any] = {
        "motion_id": motion_id, "source": str(meta.get("source", "")), "format": str(meta.get("format", "")),
        "body_height_m": height_m, "body_height_from": height_from,
        "floor_offset_m": floor_offset_m, "floor_tilt_deg": floor_tilt_deg, "floor_from": floor_from,
        "frame_rate_hz": float((len(t) - 1) / (t[-1] - t[0])), "duration_s": float(t[-1] - t[0]), "n_frames": int(len(t)),
        "unsupported_share": float(unsupported_share), "flight_tokens": flight_tokens,
        "fastest_point": fastest_point, "fastest_speed_m_s": fastest_m_s,
        "units": str(meta.get("units") or meta.get("units_in_file") or ""),
        "units_inferred": "" if units_inferred is None else bool(units_inferred),
        "treadmill": "" if treadmill is None else bool(treadmill.get("detected")),
        "belt_speed_m_s": belt_speed,
    }
    row["warnings"] = "; ".join(plausibility_warnings(row))
    return row


def plausibility_warnings(row: Mapping[str, Any]) -> list[str]:
    """One message per figure of ``row`` outside :data:`PLAUSIBLE_RANGES` (nan: not checked), e.g.
    ``body_height_m = 0.61 is below 1.0 (check the length units ...)``."""
    out = []
    for name, (low, high) in PLAUSIBLE_RANGES.items():
        if name == "body_height_m" and "not checked" in str(row.get("body_height_from", "")):
            continue
        value = _number(row.get(name))
        if not math.isfinite(value):
            continue
        if low is not None and value < low:
            out.append(f"{name} = {value:.3g} is below {low:g} ({_HINTS[name]})")
        elif high is not None and value > high:
            out.append(f"{name} = {value:.3g} is above {high:g} ({_HINTS[name]})")
    return out


__all__ = ["PLAUSIBILITY_COLUMNS", "PLAUSIBLE_RANGES", "measure_plausibility", "plausibility_warnings"]
