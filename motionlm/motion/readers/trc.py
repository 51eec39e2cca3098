"""TRC marker files (OpenSim / Motion Analysis) and MOT force-plate files.

TRC layout: 5 tab-separated header lines (``PathFileType``; the keys ``DataRate ... Units ...``;
their values; ``Frame# Time`` and the marker names, one per X/Y/Z triple; the ``X1 Y1 Z1 ...``
labels), then one row per frame. Lengths are in the header's ``Units`` (mm here) and y is up;
the reader converts to metres, z up (x_w = x, y_w = -z, z_w = y).

Up axis: ``read_trc_data(path, up_axis=...)`` takes ``"y"`` (the default: OpenSim files, converted
as above), ``"z"`` (the file is already z up: kept as it is) or ``"auto"``; ``read_trc`` defaults
to ``"auto"``: a file that carries the motionlm export's marker set (all of ``EXPORT_MARKERS``:
``pelvis, LF, RF, LH, RH, com``; see ``motionlm.motion.export``) is read z up, any other file
y up. The marker names decide, not a header comment (the export keeps OpenSim's exact header,
so other TRC tools read it): no OpenSim or Vicon marker set uses those six names together.
Pass ``up_axis="y"`` or ``"z"`` to override.

motionlm exports: when the file has the export's marker set (and no ``markers=`` role mapping
is given), ``read_trc`` takes the markers as the Motion directly: ``LF, RF, LH, RH, pelvis`` as
its points, ``com`` as its CoM, and every other marker (``pelvis`` included, as the root) as a
skeleton joint. Parents are rebuilt from the synthetic generator's ``SKELETON_NAMES`` /
``SKELETON_PARENTS`` for joints of that skeleton (a joint whose parent is absent hangs from its
nearest present ancestor); any other joint hangs from ``pelvis`` (a star: the TRC file carries
no hierarchy). The body frame is the heading of ``hip_L - hip_R`` where both joints exist,
else the mean walking direction; surfaces: the floor only (the sidecar JSON has the rest).

MOT layout: header lines up to ``endheader``, then a line of column names and rows of numbers.
``read_grf`` reads the plates' vertical forces; ``plate_stance_intervals`` gives the stance
intervals at the plates' own rate; ``read_trc(..., grf=mot)`` fills ``Motion.contacts_truth``.

Force plates cover only part of the walkway: a foot on the floor off the plates shows zero force.
So the truth is only *known* on some frames: ``meta["contacts_truth_valid"]`` (limb -> (T,) bool)
marks them (inside a plate stance, and the swing between two plate stances of the same foot);
outside them a False in ``contacts_truth`` means "no plate saw this foot", not "swing".
"""

from __future__ import annotations

import itertools
import os
import re
from dataclasses import dataclass
from typing import Callable, Collection, Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

from motionlm.errors import ConfigError, ShapeError
from motionlm.motion.readers._common import (
    MAX_ABS_POSITION_M,
    check_bounded,
    check_rate_hz,
    check_times_s,
    fail,
    frame_from_left,
    hand_over,
    guarded,
    readonly,
    heading_frame,
    length_scale_m,
    parse_rows,
    read_text,
    resolve,
    text_lines,
    winter_com,
)
from motionlm.motion.readers.markersets import (  # noqa: F401 - REQUIRED_ROLES re-exported
    MARKER_SETS,
    REQUIRED_ROLES,
    ROLES,
    MarkerSetMatch,
    missing_markers_message,
    rank_marker_sets,
)
from motionlm.motion.record import Motion, Skeleton, floor, true_runs

#: Every candidate name per role, over all recognised marker sets (``markersets.MARKER_SETS``,
#: in their order); ``markersets`` decides which set a file uses.
DEFAULT_MARKERS: dict[str, tuple[str, ...]] = {
    role: tuple(dict.fromkeys(c for s in MARKER_SETS for c in s.roles.get(role, ()))) for role in ROLES
}
#: How far beside the pelvis the stand-in hands of a file without hand markers sit.
UNTRACKED_HAND_SIDE_M = 0.2
#: Distance from the wrist marker to the hand centre, along the elbow -> wrist direction.
HAND_OFFSET_M = 0.08
GRF_THRESHOLD_N = 20.0

#: The markers a motionlm export carries besides its joints (``motionlm.motion.export``); a file
#: with all of them is read as an export (z up, markers used directly).
EXPORT_MARKERS: tuple[str, ...] = ("pelvis", "LF", "RF", "LH", "RH", "com")
#: Export markers that are not skeleton joints.
EXPORT_POINT_MARKERS: tuple[str, ...] = ("LF", "RF", "LH", "RH", "com")
UP_AXES: tuple[str, ...] = ("y", "z", "auto")


def is_motionlm_export(marker_names) -> bool:
    """Whether a TRC file's marker names are a motionlm export's (all of EXPORT_MARKERS)."""
    names = set(marker_names)
    return all(n in names for n in EXPORT_MARKERS)


@dataclass(frozen=True, eq=False, kw_only=True)
class TrcData:
    """The raw content of a TRC file, converted to metres and z up.

    times_s (T,); markers_world_m: name -> (T, 3), NaN where the file has a gap;
    frame_rate_hz from the header; units as written in the header.
    """

    times_s: NDArray[np.float64]
    markers_world_m: Mapping[str, NDArray[np.float64]]
    frame_rate_hz: float
    units: str
    data_start_line: int  # 1-based line of the first frame row
    up_axis: str = "y"  # the file's up axis as applied ("y": converted, "z": kept)


def _split(line: str) -> list[str]:
    return line.rstrip("\r\n").split("\t")


@guarded
def read_trc_data(path: str | os.PathLike, *, up_axis: str = "y") -> TrcData:
    """Parse a TRC file into metres, z up. Raises MotionFormatError naming the line and what was expected.

    up_axis: the file's up axis: "y" (OpenSim; x_w = x, y_w = -z, z_w = y), "z" (kept as it is),
    or "auto" ("z" for a motionlm export, see ``is_motionlm_export``, else "y").
    Checks (docs/readers.md): DataRate and CameraRate finite and > 0; NumFrames rows, each of
    2 + 3 NumMarkers columns; Frame# and Time finite, times strictly increasing; coordinates
    finite (an empty field or NaN is a gap) and within +-MAX_ABS_POSITION_M after conversion;
    a last row cut inside its last number is a truncated file.
    """
    if up_axis not in UP_AXES:
        raise ConfigError(f"up_axis must be one of {UP_AXES}, got {up_axis!r}")
    path = resolve(path)
    text = read_text(path, "a TRC marker file")
    lines = text_lines(text)
    head = [line.rstrip("\r\n") for _, line in itertools.islice(lines, 5)]
    if len(head) < 5 or not head[0].startswith("PathFileType"):
        raise fail(path, "line 1", "expected a TRC header starting with 'PathFileType' and 5 header lines")
    keys = [k.strip() for k in _split(head[1])]
    vals = [v.strip() for v in _split(head[2])]
    keys_nz = [k for k in keys if k]
    vals_nz = [v for v in vals if v]
    if len(keys_nz) != len(vals_nz):
        raise fail(path, "line 3", f"expected {len(keys_nz)} header values for {keys_nz}, got {len(vals_nz)}")
    header = dict(zip(keys_nz, vals_nz))
    for need in ("DataRate", "NumFrames", "NumMarkers", "Units"):
        if need not in header:
            raise fail(path, "line 2", f"header lacks {need!r}; expected DataRate, NumFrames, NumMarkers, Units")
    try:
        rate_hz = float(header["DataRate"])
        camera_hz = float(header.get("CameraRate", rate_hz))
        n_frames = int(header["NumFrames"])
        n_markers = int(header["NumMarkers"])
    except ValueError as exc:
        raise fail(path, "line 3", f"header values {header} are not numbers; expected DataRate (Hz), NumFrames, NumMarkers", cause=exc) from exc
    check_rate_hz(path, "line 3 (DataRate)", rate_hz, name="DataRate")
    check_rate_hz(path, "line 3 (CameraRate)", camera_hz, name="CameraRate")
    if n_frames < 2 or n_markers < 1:
        raise fail(path, "line 3", f"NumFrames={n_frames}, NumMarkers={n_markers}; expected at least 2 frames and 1 marker")
    scale = length_scale_m(path, header["Units"], "line 3 (Units)")
    names_row = _split(head[3])
    if len(names_row) < 2 or names_row[0].strip() != "Frame#" or names_row[1].strip() != "Time":
        raise fail(path, "line 4", "expected 'Frame#<TAB>Time<TAB>' followed by marker names")
    names = [n.strip() for n in names_row[2:] if n.strip()]
    if len(names) != n_markers:
        raise fail(path, "line 4", f"header says NumMarkers={n_markers} but the line names {len(names)} markers")
    if len(set(names)) != len(names):
        dup = sorted({n for n in names if names.count(n) > 1})
        raise fail(path, "line 4", f"duplicate marker names {dup}; expected unique names")
    n_cols = 2 + 3 * n_markers

    def column(j: int) -> str:
        return "Frame#" if j == 0 else "Time" if j == 1 else f"{names[(j - 2) // 3]}.{'XYZ'[(j - 2) % 3]}"

    data, line_nos = parse_rows(path, lines, n_cols=n_cols, split=_split, column_name=column, n_expected=n_frames,
                                gaps_from=2, what=f"tab-separated columns (Frame#, Time, 3 x {n_markers} markers)")
    del text, lines
    if len(data) == 0:
        raise fail(path, "line 6", "no frame rows after the 5 header lines; is the file truncated?")
    if len(data) != n_frames:
        raise fail(path, f"line {line_nos[-1]}", f"header says NumFrames={n_frames} but the file holds {len(data)} frame rows; is it truncated?")
    first_line = int(line_nos[0])
    times = np.array(data[:, 1])
    check_times_s(path, times, lambda k: f"line {line_nos[k]}, column 2 (Time)")
    xyz = data[:, 2:]
    xyz *= scale
    check_bounded(path, xyz, MAX_ABS_POSITION_M, lambda k: f"line {line_nos[k]}", "a marker coordinate", "m", allow_nan=True)
    if up_axis == "auto":
        up_axis = "z" if is_motionlm_export(names) else "y"
    markers = {}
    for k, name in enumerate(names):
        x, y, z = xyz[:, 3 * k], xyz[:, 3 * k + 1], xyz[:, 3 * k + 2]
        world = np.stack([x, -z, y] if up_axis == "y" else [x, y, z], axis=-1)  # yup_to_world, one marker at a time
        world.flags.writeable = False
        markers[name] = world
    del data, xyz
    return TrcData(times_s=readonly(times), markers_world_m=markers, frame_rate_hz=rate_hz, units=header["Units"],
                   data_start_line=first_line, up_axis=up_axis)


def _role_overrides(markers: Mapping[str, Sequence[str] | str] | None) -> dict[str, tuple[str, ...]]:
    """A ``markers={role: name or [names]}`` option as role -> candidates; unknown roles raise ConfigError."""
    out: dict[str, tuple[str, ...]] = {}
    for role, names in (markers or {}).items():
        if role not in ROLES:
            raise ConfigError(f"markers: unknown role {role!r}; roles are {sorted(ROLES)}")
        out[role] = (names,) if isinstance(names, str) else tuple(names)
    return out


def _roles(path, names: Sequence[str], markers: Mapping[str, Sequence[str] | str] | None, *,
           hands_tracked: bool | None, where: str) -> MarkerSetMatch:
    """The marker set of the file's marker ``names`` with its roles filled (``markers=`` first).

    Raises MotionFormatError at ``where`` naming every role no marker fills, the closest names in
    the file and the sets considered (``markersets.missing_markers_message``).
    """
    overrides = _role_overrides(markers)
    best = rank_marker_sets(names, overrides, hands=hands_tracked)[0]
    if not best.complete:
        raise fail(path, where, missing_markers_message(best, list(names), overrides))
    return best


@guarded
def read_trc(
    path: str | os.PathLike,
    *,
    grf: str | os.PathLike | None = None,
    grf_threshold_n: float = GRF_THRESHOLD_N,
    grf_columns: Mapping[str, str] | None = None,
    markers: Mapping[str, Sequence[str] | str] | None = None,
    body_frame: str = "pelvis",
    hand_offset_m: float = HAND_OFFSET_M,
    floor_height_m: float = 0.0,
    subject_height_m: float | None = None,
    up_axis: str = "auto",
    hands_tracked: bool | None = None,
) -> Motion:
    """A TRC marker file as a Motion (metres, z up), optionally with force-plate contact truth.

    up_axis: "auto" (z for a motionlm export, y otherwise), "y" or "z"; see the module docstring.
    A motionlm export (its marker set, no ``markers=`` mapping) is read by its markers directly
    (module docstring); ``hand_offset_m`` does not apply to it. Any other file is read through
    marker roles (:func:`motion_from_markers`): its marker set is recognised by the names
    (``markersets``), ``markers={role: name}`` maps the rest. grf: a MOT force-plate file of the
    same trial; see the module docstring for the truth tracks.
    grf_columns: limb -> the MOT column of its vertical force (``{"LF": "FP2_vy", "RF": "FP1_vy"}``)
    where the file does not name them ``ground_force_<r|l>_v<axis>`` (:func:`read_grf`'s ``columns``).
    """
    path = resolve(path)
    if body_frame not in ("pelvis", "walking"):
        raise ConfigError(f"body_frame must be 'pelvis' or 'walking', got {body_frame!r}")
    data = read_trc_data(path, up_axis=up_axis)
    if markers is None and is_motionlm_export(data.markers_world_m):
        return _read_export(path, data, grf=grf, grf_threshold_n=grf_threshold_n, grf_columns=grf_columns, body_frame=body_frame,
                            floor_height_m=floor_height_m, subject_height_m=subject_height_m)
    meta = {"source": str(path), "format": "trc", "frame_rate_hz": data.frame_rate_hz, "units_in_file": data.units,
            "units": data.units.strip().lower(), "units_inferred": False}
    truth = _grf_truth(grf, data.times_s, grf_threshold_n, meta, columns=grf_columns)
    return motion_from_markers(
        path, data.times_s, data.markers_world_m, meta=meta, contacts_truth=truth, markers=markers,
        names_where="line 4", frame_where=lambda k: f"line {data.data_start_line + k}",
        body_frame=body_frame, hand_offset_m=hand_offset_m, floor_height_m=floor_height_m,
        subject_height_m=subject_height_m, hands_tracked=hands_tracked)


def motion_from_markers(
    path: str | os.PathLike,
    times_s: NDArray[np.float64],
    markers_world_m: Mapping[str, NDArray[np.float64]],
    *,
    meta: Mapping[str, object],
    names_where: str,
    frame_where: Callable[[int], str],
    contacts_truth: Mapping[str, NDArray[np.bool_]] | None = None,
    markers: Mapping[str, Sequence[str] | str] | None = None,
    body_frame: str = "pelvis",
    hand_offset_m: float = HAND_OFFSET_M,
    floor_height_m: float = 0.0,
    subject_height_m: float | None = None,
    hands_tracked: bool | None = None,
    skeleton_out: NDArray[np.float64] | None = None,
) -> Motion:
    """A Motion from named marker trajectories (metres, world frame z up): the part TRC and C3D share.

    times_s (T,); markers_world_m: name -> (T, 3), NaN where the file has a gap; meta: the
    reader's keys (source, format, frame_rate_hz, units_in_file, ...), extended here.
    names_where / frame_where(k): how an error names the place of the marker names and of frame k.
    markers: role -> name (or names, first present wins; ``"A+B"`` = midpoint), over the
    recognised marker set's (``markersets``). hands_tracked: None (as the marker set says), True
    (wrist markers required), False (read without hands).

    Points: ``LF``/``RF`` the sole centre (mean of heel, toe and, where present, MT5 markers),
    with contact points ``LF/heel``, ``LF/toe``, ``LF/mt5``; ``LH``/``RH`` the hand centre,
    ``hand_offset_m`` beyond the wrist marker along elbow -> wrist (the wrist itself where there
    is no elbow marker), with ``LH/wrist``; ``pelvis`` the mean of the ASIS (and PSIS) markers.
    Every gap-free marker is also kept as ``marker/<name>``; a gap in a marker a role uses raises
    MotionFormatError. body_frame: "pelvis" (left = L.ASIS - R.ASIS) or "walking" (the mean
    horizontal pelvis velocity). CoM: Winter's segment masses over marker-defined segments (an
    estimate, about +-3 cm).

    Without hands (a lower-body marker set, or ``hands_tracked=False``): ``LH``/``RH`` are
    stand-ins 0.2 m left/right of the pelvis (so shape vectors stay finite and constant), with no
    ``LH/wrist`` point; ``meta["hands_tracked"] = False`` and ``meta["untracked_limbs"] =
    ("LH", "RH")``, which the contact detector reads: those limbs are never in contact. The CoM
    then hangs the arms straight down from the shoulders.

    skeleton_out: for a reader holding its markers in one (T, C, 3) block laid out by
    :func:`marker_block_layout`: the block's first J columns (writeable); the skeleton is written
    into them and the block is then handed over (frozen), so the skeleton costs no copy. The
    marker arrays passed must then be read-only views of that block.
    """
    if body_frame not in ("pelvis", "walking"):
        raise ConfigError(f"body_frame must be 'pelvis' or 'walking', got {body_frame!r}")
    names = list(markers_world_m)
    match = _roles(path, names, markers, hands_tracked=hands_tracked, where=names_where)
    for role, used in match.roles.items():
        for name in used:
            _require_complete(path, markers_world_m[name], name, f"(role {role})", frame_where, " (fill gaps first)")
    m = {role: (markers_world_m[used[0]] if len(used) == 1 else np.mean([markers_world_m[n] for n in used], axis=0))
         for role, used in match.roles.items()}
    hands = match.hands
    T = len(times_s)
    pts: dict[str, NDArray] = {}
    pelvis = np.mean([m["L.ASIS"], m["R.ASIS"]] + [m[k] for k in ("L.PSIS", "R.PSIS") if k in m], axis=0)
    if body_frame == "pelvis":
        R = frame_from_left(m["L.ASIS"] - m["R.ASIS"])
    else:
        R = heading_frame(np.broadcast_to(pelvis[-1] - pelvis[0], (T, 3)))
    for side in "LR":
        foot = [m[f"{side}.Heel"], m[f"{side}.Toe"]] + ([m[f"{side}.MT5"]] if f"{side}.MT5" in m else [])
        pts[f"{side}F"] = np.mean(foot, axis=0)
        pts[f"{side}F/heel"] = m[f"{side}.Heel"]
        pts[f"{side}F/toe"] = m[f"{side}.Toe"]
        if f"{side}.MT5" in m:
            pts[f"{side}F/mt5"] = m[f"{side}.MT5"]
        if not hands:
            sign = 1.0 if side == "L" else -1.0
            pts[f"{side}H"] = pelvis + sign * UNTRACKED_HAND_SIDE_M * R[:, :, 1]
            continue
        wrist = m[f"{side}.Wrist"]
        if f"{side}.Elbow" in m:
            d = wrist - m[f"{side}.Elbow"]
            d = d / np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-9)
            pts[f"{side}H"] = wrist + hand_offset_m * d
        else:
            pts[f"{side}H"] = wrist
        pts[f"{side}H/wrist"] = wrist
    pts["pelvis"] = pelvis
    for name, arr in markers_world_m.items():
        if np.all(np.isfinite(arr)):
            pts[f"marker/{name}"] = arr
    com = _marker_com(m, pts, hands=hands)
    skel_names, skel_parents, skel_pts = _skeleton(m, pts, hands=hands, out=skeleton_out)
    if skeleton_out is not None:  # the reader's block, now complete: frozen down to its base
        base = skeleton_out
        while isinstance(base, np.ndarray):
            base.flags.writeable = False
            base = base.base
    meta = {
        **dict(meta), "markers": sorted(markers_world_m), "marker_set": match.name,
        "marker_roles": {role: "+".join(used) for role, used in match.roles.items()},
        "hands_tracked": hands, "body_frame": body_frame,
        "com_method": "winter segments over markers (estimate)" + ("" if hands else "; arms assumed hanging"),
        "subject_height_m": subject_height_m,
    }
    if not hands:
        meta["untracked_limbs"] = ("LH", "RH")
    given = {id(a) for a in markers_world_m.values()} | {id(a) for a in m.values()}  # the caller's arrays (or views): copied
    return Motion(
        times_s=times_s, points_world_m={k: v if id(v) in given else hand_over(v) for k, v in pts.items()},
        com_world_m=hand_over(com),
        R_world_body=hand_over(R), surfaces=(floor(floor_height_m),),
        skeleton=Skeleton(names=skel_names, parents=skel_parents, p_world_m=hand_over(skel_pts)),
        contacts_truth=contacts_truth, meta=meta,
    )


def _grf_truth(grf, times_s, threshold_n: float, meta: dict, *,
               columns: Mapping[str, str] | None = None) -> dict[str, NDArray[np.bool_]] | None:
    """Force-plate truth at ``times_s`` (None without a MOT file); records its provenance in meta."""
    if grf is None:
        return None
    truth, valid, intervals = contact_truth_from_grf(grf, times_s, threshold_n=threshold_n, columns=columns)
    meta["grf_source"] = str(grf)
    meta["contacts_truth_valid"] = valid
    meta["contacts_truth_intervals_s"] = intervals
    meta["grf_threshold_n"] = threshold_n
    return truth


def _synthetic_parent_names() -> dict[str, str | None]:
    """joint -> parent joint (None for the root) of the synthetic generator's skeleton; {} where
    the generator does not publish SKELETON_NAMES / SKELETON_PARENTS (then exports get a star)."""
    try:
        from motionlm.motion import synthetic  # imported here: synthetic itself imports the readers' helpers
    except ImportError:
        return {}
    names = getattr(synthetic, "SKELETON_NAMES", None)
    parents = getattr(synthetic, "SKELETON_PARENTS", None)
    if names is None or parents is None or len(names) != len(parents):
        return {}
    return {n: (names[p] if p >= 0 else None) for n, p in zip(names, parents)}


def export_skeleton_parents(names: Sequence[str]) -> tuple[int, ...]:
    """Parents (-1 for ``pelvis``) of an export's joints: the synthetic hierarchy where it knows a
    joint (its nearest present ancestor), else ``pelvis`` (a star). ``names`` must hold ``pelvis``."""
    table = _synthetic_parent_names()
    index = {n: i for i, n in enumerate(names)}
    root = index["pelvis"]
    parents = []
    for n in names:
        if n == "pelvis":
            parents.append(-1)
            continue
        p = table.get(n)
        while p is not None and p not in index:
            p = table.get(p)
        parents.append(index[p] if p is not None else root)
    return tuple(parents)


def _read_export(path, data: TrcData, *, grf, grf_threshold_n: float, body_frame: str, grf_columns=None,
                 floor_height_m: float, subject_height_m: float | None) -> Motion:
    """A motionlm export (module docstring): its markers are the Motion's points, CoM and joints."""
    mk = data.markers_world_m
    for name in EXPORT_MARKERS:
        _require_complete(path, mk[name], name, "of a motionlm export", lambda k: f"line {data.data_start_line + k}")
    pts = {n: mk[n] for n in EXPORT_MARKERS if n != "com"}
    joints = [n for n in mk if n not in EXPORT_POINT_MARKERS]
    with_gaps = [n for n in joints if not np.all(np.isfinite(mk[n]))]
    joints = [n for n in joints if n not in with_gaps]
    T = len(data.times_s)
    used_frame = body_frame
    if body_frame == "pelvis" and "hip_L" in mk and "hip_R" in mk and _all_finite(mk["hip_L"], mk["hip_R"]):
        R = frame_from_left(mk["hip_L"] - mk["hip_R"])
    else:
        used_frame = "walking"
        v = pts["pelvis"][-1] - pts["pelvis"][0]
        R = heading_frame(np.broadcast_to(v, (T, 3)))
    parents = export_skeleton_parents(joints)
    meta: dict[str, object] = {
        "source": str(path), "format": "trc", "layout": "motionlm-export", "frame_rate_hz": data.frame_rate_hz,
        "units_in_file": data.units, "units": data.units.strip().lower(), "units_inferred": False, "up_axis_in_file": data.up_axis, "markers": list(mk), "body_frame": used_frame,
        "com_method": "the file's com marker", "subject_height_m": subject_height_m,
        "skeleton_parents": _parents_method(joints),
        "joints_with_gaps": with_gaps,
    }
    truth = _grf_truth(grf, data.times_s, grf_threshold_n, meta, columns=grf_columns)
    return Motion(
        times_s=data.times_s, points_world_m=pts, com_world_m=mk["com"], R_world_body=R,
        surfaces=(floor(floor_height_m),),
        skeleton=Skeleton(names=tuple(joints), parents=parents, p_world_m=np.stack([mk[n] for n in joints], axis=1)),
        contacts_truth=truth, meta=meta,
    )


def _require_complete(path, arr: NDArray, name: str, what: str, frame_where: Callable[[int], str], hint: str = "") -> None:
    """Raise MotionFormatError at the first frame where the (T, 3) trajectory of marker ``name`` has a gap."""
    bad = ~np.isfinite(arr).all(axis=1)
    if np.any(bad):
        k = int(np.flatnonzero(bad)[0])
        raise fail(path, f"{frame_where(k)} (marker {name})",
                   f"marker {name!r} {what} has a gap or NaN at frame {k}; expected a complete trajectory{hint}")


def _all_finite(*arrs: NDArray) -> bool:
    return all(bool(np.all(np.isfinite(a))) for a in arrs)


def _parents_method(joints: Sequence[str]) -> str:
    """How ``export_skeleton_parents`` rebuilt the hierarchy (recorded in meta)."""
    known = set(_synthetic_parent_names())
    others = set(joints) - {"pelvis"}
    if others and others <= known:
        return "synthetic SKELETON_PARENTS"
    return "star on pelvis" if not others & known else "synthetic SKELETON_PARENTS where known, else star on pelvis"


def _marker_com(m: Mapping[str, NDArray], pts: Mapping[str, NDArray], *, hands: bool = True) -> NDArray:
    """Winter's segment-mass CoM (T, 3) over marker-defined segments; without hands the arms hang
    straight down from the shoulders (upper arm 0.30 m, forearm 0.27 m)."""
    pelvis = pts["pelvis"]
    segs = []
    have_sh = "L.Shoulder" in m and "R.Shoulder" in m
    shoulders = 0.5 * (m["L.Shoulder"] + m["R.Shoulder"]) if have_sh else pelvis + np.array([0.0, 0.0, 0.5])
    hips_mid = 0.5 * (m["L.ASIS"] + m["R.ASIS"]) + np.array([0.0, 0.0, -0.08])
    segs.append(("trunk", hips_mid, shoulders))
    head = shoulders + np.array([0.0, 0.0, 0.2])
    segs.append(("head", head, head))
    for s in "LR":
        hip = m[f"{s}.ASIS"] + np.array([0.0, 0.0, -0.08])  # hip joint centre lies ~8 cm below the ASIS
        knee = m.get(f"{s}.Knee")
        ankle = m.get(f"{s}.Ankle", pts[f"{s}F/heel"])
        if knee is None:
            knee = 0.5 * (hip + ankle)
        segs += [("thigh", hip, knee), ("shank", knee, ankle), ("foot", pts[f"{s}F/heel"], pts[f"{s}F/toe"])]
        sh = m.get(f"{s}.Shoulder", shoulders)
        if hands:
            wrist = pts[f"{s}H/wrist"]
            elbow = m.get(f"{s}.Elbow", 0.5 * (sh + wrist))
            hand = pts[f"{s}H"]
        else:
            elbow = sh + np.array([0.0, 0.0, -0.30])
            wrist = elbow + np.array([0.0, 0.0, -0.27])
            hand = wrist + np.array([0.0, 0.0, -HAND_OFFSET_M])
        segs += [("upper_arm", sh, elbow), ("forearm", elbow, wrist), ("hand", hand, hand)]
    return winter_com(segs)


def _skeleton_spec(roles: Collection[str], hands: bool) -> list[tuple[str, str | None, str | None]]:
    """The marker skeleton's joints in order: (joint, parent joint or None for the root, the
    marker role the joint is, or None for a joint computed from others: the pelvis, the neck)."""
    spec: list[tuple[str, str | None, str | None]] = [("pelvis", None, None)]
    for s in "LR":
        knee = "pelvis"
        if f"{s}.Knee" in roles:
            spec.append((f"{s}_knee", "pelvis", f"{s}.Knee"))
            knee = f"{s}_knee"
        spec.append((f"{s}_ankle", knee, f"{s}.Ankle" if f"{s}.Ankle" in roles else f"{s}.Heel"))
        spec.append((f"{s}_heel", f"{s}_ankle", f"{s}.Heel"))
        spec.append((f"{s}_toe", f"{s}_ankle", f"{s}.Toe"))
    if "L.Shoulder" in roles and "R.Shoulder" in roles:
        spec.append(("neck", "pelvis", None))
        for s in "LR":
            spec.append((f"{s}_shoulder", "neck", f"{s}.Shoulder"))
            if not hands:
                continue
            if f"{s}.Elbow" in roles:
                spec.append((f"{s}_elbow", f"{s}_shoulder", f"{s}.Elbow"))
                spec.append((f"{s}_wrist", f"{s}_elbow", f"{s}.Wrist"))
            else:
                spec.append((f"{s}_wrist", f"{s}_shoulder", f"{s}.Wrist"))
    return spec


def marker_block_layout(path, names: Sequence[str], *, markers: Mapping[str, Sequence[str] | str] | None = None,
                        hands_tracked: bool | None = None, where: str) -> tuple[list[str | None], int]:
    """How a reader holding every marker in one (T, C, 3) block orders its columns so that the
    skeleton :func:`motion_from_markers` builds is a view of the block, not a copy of it:
    ``(columns, J)``, columns[c] the marker name of block column c, or None for a column the
    skeleton computes (the pelvis, the neck, a joint from two averaged markers or a marker that
    is a second joint too); the first J columns are the skeleton's joints. Pass the block's
    first J columns as ``skeleton_out``. Raises as ``motion_from_markers`` does for missing roles
    (before any frame is read)."""
    match = _roles(path, names, markers, hands_tracked=hands_tracked, where=where)
    spec = _skeleton_spec(match.roles, match.hands)
    columns: list[str | None] = []
    placed: set[str] = set()
    for _, _, role in spec:
        used = match.roles.get(role) if role is not None else None
        if used is not None and len(used) == 1 and used[0] not in placed:
            columns.append(used[0])
            placed.add(used[0])
        else:
            columns.append(None)
    return columns + [n for n in names if n not in placed], len(spec)


def _same_view(a: NDArray, b: NDArray) -> bool:
    """Whether ``a`` and ``b`` are the same memory seen the same way (one block column)."""
    return (a.shape == b.shape and a.strides == b.strides
            and a.__array_interface__["data"][0] == b.__array_interface__["data"][0])


def _skeleton(m, pts, *, hands: bool = True, out: NDArray | None = None):
    """(names, parents, (T, J, 3) joint positions) of the marker skeleton. With ``out`` (a
    writeable (T, J, 3) view whose columns already hold the joints that are markers, laid out by
    :func:`marker_block_layout`), the other joints are written into it and it is returned."""
    spec = _skeleton_spec(m, hands)
    names = tuple(j for j, _, _ in spec)
    parents = tuple(-1 if p is None else names.index(p) for _, p, _ in spec)

    def value(joint: str, role: str | None) -> NDArray:
        if role is not None:
            return m[role]
        return pts["pelvis"] if joint == "pelvis" else 0.5 * (m["L.Shoulder"] + m["R.Shoulder"])  # the neck

    if out is None:
        return names, parents, np.stack([value(j, r) for j, _, r in spec], axis=1)
    if out.shape[1] != len(spec):
        raise ShapeError(f"skeleton_out: {out.shape[1]} joint columns for a skeleton of {len(spec)} joints")
    for k, (joint, _, role) in enumerate(spec):
        v = value(joint, role)
        if not _same_view(v, out[:, k]):
            out[:, k] = v
    return names, parents, out


# --------------------------------------------------------------------------------------------
# MOT force plates
# --------------------------------------------------------------------------------------------

_VERTICAL_COLUMN = re.compile(r"^(?:\d+_)?ground_force_(?P<side>[rl])_v(?P<axis>[xyz])$")


@dataclass(frozen=True, eq=False, kw_only=True)
class GrfData:
    """Vertical ground reaction force per foot: times_s (N,), force_n: limb -> (N,) newtons."""

    times_s: NDArray[np.float64]
    vertical_force_n: Mapping[str, NDArray[np.float64]]
    sample_rate_hz: float


@guarded
def read_grf(path: str | os.PathLike, *, vertical_axis: str = "y", columns: Mapping[str, str] | None = None) -> GrfData:
    """Read a MOT force-plate file's vertical forces (``ground_force_<r|l>_v<axis>`` by default).

    columns: limb -> column name, to override the default ``{"RF": "ground_force_r_vy", "LF": ...}``.
    Raises MotionFormatError naming the line and column: rows of another width, a row count other
    than the header's ``nRows``, NaN or inf, times not strictly increasing, a cut last number.
    """
    path = resolve(path)
    text = read_text(path, "a MOT file")
    lines = text_lines(text)
    n_header = None
    end = None
    for ln, line in lines:
        if line.strip().lower() == "endheader":
            end = ln
            break
        if line.startswith("nRows="):
            try:
                n_header = int(line.split("=", 1)[1])
            except ValueError as exc:
                raise fail(path, f"line {ln}", f"nRows must be an integer, got {line.strip()!r}", cause=exc) from exc
    if end is None:
        raise fail(path, f"line {text.count(chr(10)) + 1}", "no 'endheader' line; expected a MOT header ending in 'endheader'")
    names_line = next(lines, None)
    if names_line is None:
        raise fail(path, f"line {end}", "nothing after 'endheader'; expected a line of column names and data rows")
    names = names_line[1].split()
    if not names or names[0] != "time":
        raise fail(path, f"line {end + 1}", f"expected column names starting with 'time', got {names[:3]}")
    if columns is None:
        columns = {}
        for j, n in enumerate(names):
            mm = _VERTICAL_COLUMN.match(n)
            if mm and mm.group("axis") == vertical_axis:
                columns["RF" if mm.group("side") == "r" else "LF"] = n
    if not columns:
        raise fail(path, f"line {end + 1}", f"no vertical force column ground_force_<r|l>_v{vertical_axis}; "
                   f"name them: columns={{'LF': name, 'RF': name}} (read_grf), grf_columns={{...}} (read_trc, read_motion)")
    for limb, col in columns.items():
        if col not in names:
            raise fail(path, f"line {end + 1}", f"no column {col!r} for {limb}; the file has {names}")
    data, line_nos = parse_rows(path, lines, n_cols=len(names), split=str.split, column_name=lambda j: names[j],
                                n_expected=n_header, what="columns")
    del text, lines
    last_line = int(line_nos[-1]) if len(line_nos) else end + 1
    if n_header is not None and n_header != len(data):
        raise fail(path, f"line {last_line}", f"header says nRows={n_header} but the file holds {len(data)} rows; is it truncated?")
    if len(data) < 2:
        raise fail(path, f"line {last_line}", "fewer than 2 data rows; expected a force-plate recording")
    t = np.array(data[:, 0])
    check_times_s(path, t, lambda k: f"line {line_nos[k]}, column time")
    forces = {limb: readonly(data[:, names.index(col)]) for limb, col in columns.items()}
    return GrfData(times_s=readonly(t), vertical_force_n=forces, sample_rate_hz=float((len(t) - 1) / (t[-1] - t[0])))


def _stance_intervals_s(grf: GrfData, threshold_n: float) -> dict[str, list[tuple[float, float]]]:
    """Per foot, (first, last) sample time of each run of vertical force above the threshold."""
    return {limb: [(float(grf.times_s[a]), float(grf.times_s[b - 1])) for a, b in zip(*true_runs(f > threshold_n))]
            for limb, f in sorted(grf.vertical_force_n.items())}


def plate_stance_intervals(
    path: str | os.PathLike, *, threshold_n: float = GRF_THRESHOLD_N, vertical_axis: str = "y"
) -> dict[str, list[tuple[float, float]]]:
    """Stance intervals (start_s, end_s) per foot at the plates' own rate: vertical force > threshold.

    start_s is the first sample above the threshold, end_s the last one.
    Rajagopal walk: RF 0.268-1.024 s and 1.412-2.168 s, LF 0.836-1.590 s.
    """
    return _stance_intervals_s(read_grf(path, vertical_axis=vertical_axis), threshold_n)


def contact_truth_from_grf(
    path: str | os.PathLike, times_s: NDArray[np.float64], *, threshold_n: float = GRF_THRESHOLD_N,
    columns: Mapping[str, str] | None = None,
) -> tuple[dict[str, NDArray[np.bool_]], dict[str, NDArray[np.bool_]], dict[str, list[tuple[float, float]]]]:
    """Force-plate contact truth at the frames ``times_s``: (truth, valid, intervals_s) per limb.

    truth[limb][t]: a frame lies inside a plate stance interval (force > threshold, the 2000 Hz
    interval rounded to the nearest frame times). valid[limb][t]: the truth is known there: inside
    a plate stance, or in the gap between two plate stances of the same foot (a swing). Frames
    outside the plates' time range are never valid. columns: as :func:`read_grf`'s.
    """
    grf = read_grf(path, columns=columns)
    intervals = _stance_intervals_s(grf, threshold_n)
    truth, valid = {}, {}
    for limb, runs in intervals.items():
        tr = np.zeros(len(times_s), dtype=bool)
        for a_s, b_s in runs:
            tr |= (times_s >= a_s) & (times_s <= b_s)
        va = tr.copy()
        if runs:
            va |= (times_s >= runs[0][0]) & (times_s <= runs[-1][1])
        va &= (times_s >= grf.times_s[0]) & (times_s <= grf.times_s[-1])
        truth[limb], valid[limb] = tr, readonly(va)
    return truth, valid, intervals


def sniff(head: str) -> bool:
    return head.startswith("PathFileType")
