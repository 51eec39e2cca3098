"""Motion readers. ``read_motion(path, **options)`` picks the reader by the file's CONTENT.

| content starts with                         | reader            | options                                   |
|---------------------------------------------|-------------------|-------------------------------------------|
| ``<MMM`` (XML; ``version="2.0"`` or legacy)  | ``mmm.read_mmm``   | model, motion_name, subject_height_m, ... |
| ``PathFileType`` (TRC markers)               | ``trc.read_trc``   | grf (a MOT file), markers, up_axis, ...   |
| ``HIERARCHY`` (BVH)                          | ``bvh.read_bvh``   | mapping, units, up_axis, facing_axis      |
| ``{`` ... ``"Frames"`` (DeepMimic JSON)      | ``deepmimic.read_deepmimic`` | knee_contacts                  |
| bytes ``?? 50`` (C3D: block no., key 0x50)   | ``c3d.read_c3d``   | markers, up_axis, hands_tracked, ...      |

Anything else raises MotionFormatError naming the file and what was expected. Every reader
raises MotionFormatError (file, line or element, expectation) for malformed input and never
returns a half-read motion.

A folder of recordings (``data=folder``): :func:`scan_folder` finds every motion file by content
(:mod:`motionlm.motion.readers.folder`: force plates paired with their TRC, the MMM model beside
MMM motions, per-pattern options) and lists what it skipped and why; :func:`read_found` reads one.
"""

from __future__ import annotations

import inspect
import os
import re
from pathlib import Path

from motionlm.errors import ConfigError, MotionFormatError
from motionlm.motion.readers import bvh, c3d, deepmimic, mmm, trc
from motionlm.motion.readers.bvh import read_bvh
from motionlm.motion.readers.c3d import read_c3d
from motionlm.motion.readers.deepmimic import read_deepmimic
from motionlm.motion.readers.mmm import read_mmm
from motionlm.motion.readers.mmm_model import BodyModel, read_body_model
from motionlm.motion.readers.trc import contact_truth_from_grf, plate_stance_intervals, read_grf, read_trc
from motionlm.motion.record import Motion

__all__ = [
    "read_motion", "detect_format", "read_mmm", "read_trc", "read_grf", "plate_stance_intervals",
    "contact_truth_from_grf", "read_bvh", "read_deepmimic", "read_c3d", "read_body_model", "BodyModel", "READERS", "read_motions",
    "reader_options", "non_motion_reason", "scan_folder", "read_found", "FolderScan", "FoundMotion", "SkippedFile",
]

#: format name -> (sniffer over the first 4 KiB of text, reader)
READERS = {
    "mmm": (mmm.sniff, read_mmm),
    "trc": (trc.sniff, read_trc),
    "bvh": (bvh.sniff, read_bvh),
    "deepmimic": (deepmimic.sniff, read_deepmimic),
    "c3d": (c3d.sniff, read_c3d),
}
_SNIFF_BYTES = 4096
#: an XML file whose root element is <Robot> (after the declaration and comments)
_MODEL_RE = re.compile(r"\s*(?:<\?xml[^>]*\?>\s*)?(?:<!--.*?-->\s*)*<Robot\b", re.S)
#: a MOT header's 'endheader' line followed by column names with ground_force columns
_MOT_RE = re.compile(r"^endheader[ \t]*\r?$", re.I | re.M)
_GRF_RE = re.compile(r"^endheader[ \t]*\r?\n\s*time\b[^\n]*ground_force", re.I | re.M)


def _head(p: Path) -> str:
    """The first bytes of a file as text (a leading BOM dropped; undecodable bytes replaced)."""
    with open(p, "rb") as fh:  # the head only: a motion file may be hundreds of MB
        raw = fh.read(_SNIFF_BYTES)
    if raw.startswith(b"\xef\xbb\xbf"):
        raw = raw[3:]
    return raw.decode("utf-8", errors="replace")


def non_motion_reason(head: str) -> str | None:
    """What a file that holds no motion is, from its first bytes: 'model' (an MMM/Simox
    ``<Robot>``), 'grf' (a MOT force-plate file: ``ground_force`` columns), 'mot' (another MOT
    file: an ``endheader`` line) or None (unknown content)."""
    if _MODEL_RE.match(head):
        return "model"
    if _GRF_RE.search(head):
        return "grf"
    if _MOT_RE.search(head):
        return "mot"
    return None


def detect_format(path: str | os.PathLike) -> str:
    """The format name of a motion file, from its first bytes (not its name)."""
    p = Path(path)
    if not p.is_file():
        raise FileNotFoundError(f"{p}: no such motion file")
    head = _head(p)
    for name, (sniff, _) in READERS.items():
        if sniff(head):
            return name
    snippet = head[:40].replace("\n", "\\n")
    kind = non_motion_reason(head)
    if kind == "model":
        raise MotionFormatError(f"{p}: line 1: this is an MMM/Simox model (<Robot>), not a motion; pass it as model= when reading an MMM motion")
    if kind == "grf":
        raise MotionFormatError(f"{p}: line 1: this is a MOT force-plate file, not a motion; pass it as grf= when reading its TRC file")
    raise MotionFormatError(
        f"{p}: line 1: not a known motion format (starts with {snippet!r}); expected an MMM XML "
        "('<MMM'), a TRC ('PathFileType'), a BVH ('HIERARCHY'), a C3D (binary, key 0x50 at byte 1) or a DeepMimic "
        "JSON clip ('{\"Frames\": ...}')"
    )


def reader_options(fmt: str) -> list[str]:
    """The keyword options the reader of format ``fmt`` takes (``READERS[fmt]``), in signature order."""
    reader = READERS[fmt][1]
    return [n for n, prm in inspect.signature(reader).parameters.items() if prm.kind is prm.KEYWORD_ONLY]


def read_motion(path: str | os.PathLike, **options) -> Motion:
    """Read any supported motion file; the reader is chosen by content. Options go to that reader.

    Good: read_motion("walk.trc", grf="walk_grf.mot")
    Bad:  read_motion("walk.trc", model="mmm.xml")   # ConfigError: the TRC reader takes no model
    """
    fmt = detect_format(path)
    reader = READERS[fmt][1]
    allowed = reader_options(fmt)
    extra = sorted(set(options) - set(allowed))
    if extra:
        raise ConfigError(f"{path}: the {fmt} reader does not take option(s) {extra}; it takes {allowed}")
    return reader(path, **options)


def read_motions(motions, options=None) -> list[Motion]:
    """Read a list of motion specs (the ``motions`` list of ``conf/data/{kit_mmm,opensim,deepmimic}.yaml``).

    motions: a list, each a path or a mapping ``{path: ..., options: {...}}``; a path that is a
    folder expands into the motion files found in it (:func:`scan_folder`, as ``data=folder``:
    its options go to the readers that take them). options: given to every reader call, under
    each spec's own options. Plain values only (no Hydra objects needed: pass
    ``OmegaConf.to_container(cfg.data, resolve=True)``'s lists and dicts).

    Good: read_motions(["walk.trc", {"path": "recordings/", "options": {"grf_threshold_n": 30}}])
    Bad:  read_motions("recordings/")   # ConfigError: a list is expected, not a string
    """
    if isinstance(motions, (str, bytes, os.PathLike)) or not isinstance(motions, (list, tuple)):
        raise ConfigError(f"motions: expected a list of files or folders (each a path or {{path: ..., options: {{...}}}}), "
                          f"got {type(motions).__name__} {motions!r}; write motions: [{motions!r}] (or data=folder data.path=DIR)")
    out = []
    for spec in motions:
        if isinstance(spec, (str, os.PathLike)):
            path, own = spec, {}
        else:
            if not hasattr(spec, "get") or "path" not in spec:
                raise ConfigError(f"motion spec {spec!r} lacks 'path'; expected {{path: ..., options: {{...}}}}")
            path, own = spec["path"], dict(spec.get("options") or {})
        merged = {**dict(options or {}), **own}
        if Path(path).is_dir():
            scan = scan_folder(path, options=merged)
            out.extend(read_found(found) for found in scan.motions)
        else:
            out.append(read_motion(path, **merged))
    return out


from motionlm.motion.readers.folder import FolderScan, FoundMotion, SkippedFile, read_found, scan_folder  # noqa: E402
