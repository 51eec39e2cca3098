"""A folder of recordings as a data source (``data=folder data.path=DIR``).

:func:`scan_folder` walks the folder recursively in sorted order (hidden files and folders, whose
names start with ``.``, are left out) and sorts every file by its CONTENT
(:func:`motionlm.motion.readers.detect_format`), never its name:

- a motion file of a supported format becomes a :class:`FoundMotion`: its path, its path relative
  to the folder, its format, the reader options for it and a motion id made from the relative path
  (``kit-mmm/walking_medium01_motion395.xml`` -> ``kit-mmm_walking_medium01_motion395``);
- anything else is a :class:`SkippedFile` with its reason: an MMM model (``<Robot>``), a MOT
  force-plate file (used for its TRC, or unpaired), a text file of no motion format (README,
  PROVENANCE.md, URDF, SHA256SUMS), a binary file, an empty file.

Reader options of one motion, lowest priority first:

1. what the folder itself supplies: ``grf=`` for an OpenSim ``X.trc`` beside ``X_grf.mot`` (any MOT
   file: name other force columns with ``grf_columns`` in a pattern) or an ``X.mot`` holding
   ``ground_force`` columns, ``model=`` for an MMM motion (``mmm_model`` when
   given, else the one model file in the motion's own folder; with several there, the reader
   picks the one the motion names);
2. ``options``: given to every reader that takes them, and to no other (``floor_height_m`` goes to
   every reader, ``grf_threshold_n`` only to TRC files). A key that no reader takes is a ConfigError;
3. ``options_by_pattern``: ``{glob: {option: value}}``, each glob matched (``fnmatch``, ``*``
   crosses folders) against the relative path; several may match, later ones win. These are strict:
   an option the file's reader does not take is a ConfigError naming the file, the pattern and
   that reader's options.

:func:`read_found` reads one found motion (``meta["motion_id"]``, ``meta["relative_path"]`` added).
"""

from __future__ import annotations

import dataclasses
import os
import re
from dataclasses import dataclass, field
from fnmatch import fnmatchcase
from pathlib import Path
from typing import Any, Mapping

from motionlm.errors import ConfigError, MotionFormatError
from motionlm.motion.record import Motion

#: MOT files paired with ``<stem>.trc``: ``<stem>_grf.mot`` first, then ``<stem>.mot``
GRF_SUFFIXES = ("_grf.mot", ".mot")


@dataclass(frozen=True, kw_only=True)
class FoundMotion:
    """A motion file found in a folder: where it is, its format and the options it is read with."""

    path: Path
    relative_path: str  # POSIX, relative to the scanned folder
    format: str  # a key of motionlm.motion.readers.READERS
    options: Mapping[str, Any] = field(default_factory=dict)
    motion_id: str = ""


@dataclass(frozen=True, kw_only=True)
class SkippedFile:
    """A file of the folder that is not read as a motion, and why."""

    relative_path: str
    reason: str


@dataclass(frozen=True, kw_only=True)
class FolderScan:
    """What :func:`scan_folder` found: the motions (sorted by relative path) and the skipped files."""

    folder: Path
    motions: tuple[FoundMotion, ...]
    skipped: tuple[SkippedFile, ...]


def motion_id_from_path(relative_path: str) -> str:
    """``kit-mmm/walk01.xml`` -> ``kit-mmm_walk01``: the relative path without its last suffix,
    folders joined by ``_``, characters outside ``[A-Za-z0-9_.-]`` replaced by ``_``."""
    stem = relative_path[: -len(Path(relative_path).suffix)] if Path(relative_path).suffix else relative_path
    return re.sub(r"[^A-Za-z0-9_.-]", "_", stem.replace("/", "_")).strip("._") or "motion"


def _walk(folder: Path) -> tuple[list[Path], list[SkippedFile]]:
    """Every file below ``folder`` in sorted order, hidden files and folders left out (and listed)."""
    files: list[Path] = []
    hidden: list[SkippedFile] = []
    for root, dirs, names in os.walk(folder):
        rootp = Path(root)
        for d in sorted(d for d in dirs if d.startswith(".")):
            hidden.append(SkippedFile(relative_path=(rootp / d).relative_to(folder).as_posix() + "/",
                                      reason="hidden folder (not searched)"))
        dirs[:] = sorted(d for d in dirs if not d.startswith("."))
        for n in sorted(names):
            p = rootp / n
            if n.startswith("."):
                hidden.append(SkippedFile(relative_path=p.relative_to(folder).as_posix(), reason="hidden file"))
            elif p.is_file():
                files.append(p)
    return sorted(files, key=lambda p: p.relative_to(folder).as_posix()), hidden


def _what(p: Path) -> tuple[str | None, str]:
    """(format, '') for a motion file, else (None, kind): 'model', 'grf' or why it is no motion."""
    from motionlm.motion import readers

    try:
        return readers.detect_format(p), ""
    except MotionFormatError:
        pass
    raw = p.read_bytes()[:4096]
    if not raw:
        return None, "empty file"
    kind = readers.non_motion_reason(readers._head(p))
    if kind:
        return None, kind
    if b"\0" in raw:
        return None, "binary file of no supported motion format"
    first = raw.decode("utf-8", errors="replace").strip().splitlines()[0][:40] if raw.strip() else ""
    return None, f"text of no supported motion format (starts with {first!r})"


def _check_global_options(options: Mapping[str, Any]) -> None:
    from motionlm.motion import readers

    taken = {fmt: readers.reader_options(fmt) for fmt in readers.READERS}
    unknown = sorted(k for k in options if not any(k in names for names in taken.values()))
    if unknown:
        raise ConfigError(f"data.options: {unknown} is an option of no reader; the readers take {taken}")


def _file_options(found: FoundMotion, options: Mapping[str, Any],
                  options_by_pattern: Mapping[str, Mapping[str, Any]]) -> dict[str, Any]:
    """The options of one file: its own (found.options), the global ones its reader takes, the
    patterns that match (strict)."""
    from motionlm.motion import readers

    allowed = readers.reader_options(found.format)
    merged = dict(found.options)
    merged.update({k: v for k, v in options.items() if k in allowed})
    for pattern, opts in options_by_pattern.items():
        if not fnmatchcase(found.relative_path, pattern):
            continue
        if not isinstance(opts, Mapping):
            raise ConfigError(f"data.options_by_pattern[{pattern!r}]: expected a mapping of reader options, got {opts!r}")
        extra = sorted(set(opts) - set(allowed))
        if extra:
            raise ConfigError(f"{found.path}: data.options_by_pattern[{pattern!r}] gives option(s) {extra}, which the "
                              f"{found.format} reader does not take; it takes {allowed}")
        merged.update(opts)
    return merged


def scan_folder(folder: str | os.PathLike, *, options: Mapping[str, Any] | None = None,
                options_by_pattern: Mapping[str, Mapping[str, Any]] | None = None,
                mmm_model: str | os.PathLike | None = None) -> FolderScan:
    """The motion files of ``folder`` (recursive, by content) with their reader options, and the
    files skipped with their reasons (module docstring). A relative ``folder`` is taken from the
    working directory.

    Raises ConfigError: no such folder, no motion file in it, an option no reader takes
    (``options``) or one the matching file's reader does not take (``options_by_pattern``).
    """
    root = Path(folder).expanduser()
    if not root.is_dir():
        raise ConfigError(f"data.path: {root} is not a folder (a relative path is taken from {Path.cwd()})")
    root = root.resolve()
    options = dict(options or {})
    patterns = dict(options_by_pattern or {})
    _check_global_options(options)
    model = None
    if mmm_model is not None:
        model = Path(mmm_model).expanduser()
        if not model.is_file():
            raise ConfigError(f"data.mmm_model: {model} is not a file; expected the MMM reference model (mmm.xml)")
    files, skipped = _walk(root)
    kinds = {p: _what(p) for p in files}
    grf_files = {p for p, (_, kind) in kinds.items() if kind == "grf"}
    mot_files = {p for p, (_, kind) in kinds.items() if kind in ("grf", "mot")}
    models_in: dict[Path, list[Path]] = {}
    for p, (_, kind) in kinds.items():
        if kind == "model":
            models_in.setdefault(p.parent, []).append(p)
    paired: dict[Path, Path] = {}
    for p, (fmt, _) in kinds.items():
        if fmt == "trc":
            # X_grf.mot names itself force plates (its columns may be named otherwise: grf_columns);
            # an X.mot must hold ground_force columns (an OpenSim X.mot is often joint angles)
            mot = next((q for q, ok in ((p.with_name(p.stem + "_grf.mot"), mot_files), (p.with_name(p.stem + ".mot"), grf_files))
                        if q in ok), None)
            if mot is not None:
                paired[mot] = p
    found: list[FoundMotion] = []
    for p in files:
        rel = p.relative_to(root).as_posix()
        fmt, kind = kinds[p]
        if fmt is None:
            if kind == "model":
                reason = "MMM model (<Robot>): used as model= for the MMM motions beside it"
            elif kind == "mot" and p not in paired:
                reason = "MOT file without ground_force columns (not force plates of a TRC here)"
            elif kind in ("grf", "mot"):
                reason = (f"force plates (MOT): grf= of {paired[p].relative_to(root).as_posix()}" if p in paired
                          else f"force plates (MOT) with no TRC named {', '.join(p.name[: -len(s)] + '.trc' for s in GRF_SUFFIXES if p.name.endswith(s))}")
            else:
                reason = kind
            skipped.append(SkippedFile(relative_path=rel, reason=reason))
            continue
        own: dict[str, Any] = {}
        if fmt == "trc":
            mot = next((m for m, t in paired.items() if t == p), None)
            if mot is not None:
                own["grf"] = str(mot)
        if fmt == "mmm":
            beside = models_in.get(p.parent, [])
            if model is not None:
                own["model"] = str(model)
            elif len(beside) == 1:
                own["model"] = str(beside[0])
        spec = FoundMotion(path=p, relative_path=rel, format=fmt, options=own, motion_id=motion_id_from_path(rel))
        found.append(dataclasses.replace(spec, options=_file_options(spec, options, patterns)))
    if not found:
        listed = "; ".join(f"{s.relative_path}: {s.reason}" for s in skipped[:10]) or "the folder is empty"
        raise ConfigError(f"data.path: {root} holds no motion file of a supported format (MMM, TRC, BVH, DeepMimic); "
                          f"skipped: {listed}")
    return FolderScan(folder=root, motions=tuple(found), skipped=tuple(sorted(skipped, key=lambda s: s.relative_path)))


def read_found(found: FoundMotion) -> Motion:
    """Read one motion of a :class:`FolderScan` with its options; its meta gains ``motion_id`` and
    ``relative_path``. Raises what :func:`motionlm.motion.readers.read_motion` raises."""
    from motionlm.motion import readers

    motion = readers.read_motion(found.path, **found.options)
    return dataclasses.replace(motion, meta={**motion.meta, "motion_id": found.motion_id,
                                             "relative_path": found.relative_path})


__all__ = ["FolderScan", "FoundMotion", "SkippedFile", "GRF_SUFFIXES", "motion_id_from_path", "read_found", "scan_folder"]
