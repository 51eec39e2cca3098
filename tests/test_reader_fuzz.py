"""Fuzzed real files: every reader returns a complete, valid Motion or raises MotionFormatError.

Each format starts from a real recording in ../shared/data/real cut to a few dozen frames (the BVH
from the tests' humanoid, written as exporters write numbers): KIT motion 395 (legacy MMM), the
wave (MMM 2.0), the MMM reference model, the Rajagopal walk (TRC) and its force plates (MOT), the
DeepMimic walk. A mutation truncates the file at a byte, flips a bit, deletes or duplicates a line,
or replaces a number by NaN, inf, 1e308, -0, a huge or empty value. The reader must either return
a record whose arrays are finite and consistent, or raise MotionFormatError (ConfigError and
FileNotFoundError are the other documented classes); anything else fails. A file cut short
(more than trailing whitespace lost) must never read, nor one missing a data row of a format whose
header counts its rows (TRC, MOT, BVH).

The quick run tries QUICK_EXAMPLES mutations per format (derandomized: the same ones every run);
the slow run (``-m slow``) SLOW_EXAMPLES (500 per format, 3,500 files in all, about 45 s; set
``MOTIONLM_FUZZ_EXAMPLES=5000`` for a longer run).
"""

from __future__ import annotations

import json
import os
import re
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from conftest import shared_path
from motionlm.errors import ConfigError, MotionFormatError
from motionlm.motion.readers import read_body_model, read_bvh, read_deepmimic, read_grf, read_mmm, read_trc
from motionlm.motion.readers.mmm_model import BodyModel
from motionlm.motion.readers.trc import GrfData
from motionlm.motion.record import Motion

from test_readers_bvh import full_body_bvh

QUICK_EXAMPLES = 60
SLOW_EXAMPLES = int(os.environ.get("MOTIONLM_FUZZ_EXAMPLES", "500"))
DOCUMENTED = (MotionFormatError, ConfigError, FileNotFoundError)
REPLACEMENTS = (b"nan", b"NaN", b"inf", b"-inf", b"1e308", b"-1e308", b"-0", b"1e400", b"9" * 40, b"1e-320", b"", b"0x1F")
NUMBER = re.compile(rb"-?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?")
FORMATS = ("mmm-legacy", "mmm2", "mmm-model", "trc", "mot", "bvh", "deepmimic")


def _real(*parts) -> Path:
    return shared_path("data", "real", *parts)


def _small_legacy(n: int = 30) -> bytes:
    text = _real("kit-mmm", "walking_medium01_motion395.xml").read_text()
    a = text.index("<MotionFrame>")
    frames = re.findall(r"<MotionFrame>.*?</MotionFrame>", text, flags=re.S)
    end = text.rindex("</MotionFrame>") + len("</MotionFrame>")
    return (text[:a] + "\n\t\t\t".join(frames[:n]) + text[end:]).encode()


def _small_mmm2(n: int = 30) -> bytes:
    text = _real("kit-mmm", "wave_left01.mmm2.xml").read_text()
    parts = re.split(r"(<Data>|</Data>)", text)
    for k in range(2, len(parts)):
        if parts[k - 1] == "<Data>":
            ms = re.findall(r"<Measurement .*?</Measurement>", parts[k], flags=re.S)
            parts[k] = "\n" + "\n".join(ms[:n]) + "\n"
    return "".join(parts).encode()


def _small_trc(n: int = 40) -> bytes:
    lines = _real("opensim", "rajagopal_walk.trc").read_text().splitlines()
    lines[2] = lines[2].replace("238", str(n))
    return ("\n".join(lines[: 6 + n]) + "\n").encode()


def _small_mot(n: int = 60) -> bytes:
    lines = _real("opensim", "rajagopal_walk_grf.mot").read_text().splitlines()
    end = next(i for i, line in enumerate(lines) if line.strip().lower() == "endheader")
    head = [re.sub(r"^nRows=\d+", f"nRows={n}", line) for line in lines[: end + 2]]
    return ("\n".join(head + lines[end + 2: end + 2 + n]) + "\n").encode()


def _small_bvh(n: int = 30) -> bytes:
    head = full_body_bvh(2).split("MOTION")[0]
    vals = np.random.default_rng(0).uniform(-30.0, 30.0, (n, 54))
    vals[:, 1] = 100.0
    rows = "\n".join(" ".join(f"{v:.4f}" for v in r) for r in vals)
    return (head + f"MOTION\nFrames: {n}\nFrame Time: 0.0333333\n{rows}\n").encode()


class Inputs(dict):
    """format -> (original bytes, reader of a path, file name, first data line (0-based) of a
    format whose header counts its rows); ``tmp``: where the mutated files are written."""

    def __init__(self, items, tmp: Path) -> None:
        super().__init__(items)
        self.tmp = tmp

    def __repr__(self) -> str:  # hypothesis prints the arguments of a failing example
        return "<the small real inputs>"


def _first_data_line(data: bytes, fmt: str) -> int | None:
    lines = data.splitlines()
    if fmt == "trc":
        return 5
    if fmt == "mot":
        return next(i for i, line in enumerate(lines) if line.strip().lower() == b"endheader") + 2
    if fmt == "bvh":
        return next(i for i, line in enumerate(lines) if line.startswith(b"Frame Time:")) + 1
    return None


@pytest.fixture(scope="module")
def fuzz_inputs(tmp_path_factory):
    """The small real inputs (Inputs), built once per module."""
    body = read_body_model(_real("kit-mmm", "mmm_model_winter.xml"))
    raw = {
        "mmm-legacy": (_small_legacy(), lambda p: read_mmm(p, model=body), "legacy.xml"),
        "mmm2": (_small_mmm2(), lambda p: read_mmm(p, model=body), "wave.xml"),
        "mmm-model": (_real("kit-mmm", "mmm_model_winter.xml").read_bytes(), read_body_model, "model.xml"),
        "trc": (_small_trc(), read_trc, "walk.trc"),
        "mot": (_small_mot(), read_grf, "plates.mot"),
        "bvh": (_small_bvh(), read_bvh, "humanoid.bvh"),
        "deepmimic": (_real("deepmimic", "humanoid3d_walk.txt").read_bytes(), read_deepmimic, "walk.txt"),
    }
    return Inputs({fmt: (data, reader, name, _first_data_line(data, fmt)) for fmt, (data, reader, name) in raw.items()},
                  tmp_path_factory.mktemp("fuzz"))


MUTATIONS = st.tuples(
    st.sampled_from(("truncate", "flip", "delete_line", "duplicate_line", "number")),
    st.floats(0.0, 1.0, exclude_max=True),  # where, as a fraction of the file (or of its lines, numbers)
    st.integers(0, 7),  # which bit
    st.sampled_from(REPLACEMENTS),
)


def mutate(data: bytes, mutation, first_data_line: int | None = None) -> tuple[bytes, str]:
    """The mutated bytes and what must follow: "error" (must raise) or "either". A deleted or
    duplicated data row (from ``first_data_line`` on, where the header counts the rows) is an error."""
    kind, where, bit, repl = mutation
    if kind == "truncate":
        cut = data[: int(where * len(data))]
        return cut, ("either" if cut.rstrip() == data.rstrip() else "error")
    if kind == "flip":
        i = int(where * len(data))
        return data[:i] + bytes([data[i] ^ (1 << bit)]) + data[i + 1:], "either"
    if kind in ("delete_line", "duplicate_line"):
        lines = data.splitlines(keepends=True)
        j = int(where * len(lines))
        out = lines[:j] + ([] if kind == "delete_line" else [lines[j], lines[j]]) + lines[j + 1:]
        counted = first_data_line is not None and j >= first_data_line and lines[j].strip()
        return b"".join(out), "error" if counted else "either"
    spans = [m.span() for m in NUMBER.finditer(data)]
    a, b = spans[int(where * len(spans))]
    return data[:a] + repl + data[b:], "either"


def check_record(out) -> None:
    """A returned record is complete: finite arrays of consistent shapes."""
    if isinstance(out, Motion):
        T = out.n_frames
        assert out.times_s.shape == (T,) and T >= 2 and np.all(np.isfinite(out.times_s)) and np.all(np.diff(out.times_s) > 0)
        for name, p in out.points_world_m.items():
            assert p.shape == (T, 3) and np.all(np.isfinite(p)), name
        assert out.com_world_m.shape == (T, 3) and np.all(np.isfinite(out.com_world_m))
        assert out.R_world_body.shape == (T, 3, 3) and np.all(np.isfinite(out.R_world_body))
        if out.skeleton is not None:
            assert out.skeleton.p_world_m.shape[0] == T and np.all(np.isfinite(out.skeleton.p_world_m))
    elif isinstance(out, GrfData):
        N = len(out.times_s)
        assert N >= 2 and np.all(np.isfinite(out.times_s)) and np.all(np.diff(out.times_s) > 0)
        for f in out.vertical_force_n.values():
            assert f.shape == (N,) and np.all(np.isfinite(f))
    else:
        assert isinstance(out, BodyModel) and out.nodes
        for n in out.nodes:
            assert np.all(np.isfinite(n.T_parent_node)) and np.isfinite(n.mass_fraction)


def run_one(inputs: Inputs, fmt: str, mutation) -> None:
    original, reader, name, first_data_line = inputs[fmt]
    data, expect = mutate(original, mutation, first_data_line)
    path = inputs.tmp / name
    path.write_bytes(data)
    try:
        out = reader(path)
    except DOCUMENTED as exc:
        assert str(path) in str(exc) or isinstance(exc, ConfigError), str(exc)
        return
    assert expect == "either", f"{fmt}: {mutation} was read without an error"
    check_record(out)


FUZZ = dict(derandomize=True, deadline=None, database=None,
            suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])


@pytest.mark.parametrize("fmt", FORMATS)
@settings(max_examples=QUICK_EXAMPLES, **FUZZ)
@given(mutation=MUTATIONS)
def test_a_mutated_real_file_reads_completely_or_raises_a_format_error(fuzz_inputs, fmt, mutation):
    run_one(fuzz_inputs, fmt, mutation)


@pytest.mark.slow
@pytest.mark.parametrize("fmt", FORMATS)
@settings(max_examples=SLOW_EXAMPLES, **FUZZ)
@given(mutation=MUTATIONS)
def test_thousands_of_mutated_real_files_read_completely_or_raise_a_format_error(fuzz_inputs, fmt, mutation):
    run_one(fuzz_inputs, fmt, mutation)


def test_the_unmutated_small_inputs_read(fuzz_inputs):
    for fmt, (data, reader, name, _) in fuzz_inputs.items():
        path = fuzz_inputs.tmp / name
        path.write_bytes(data)
        check_record(reader(path))
    assert json.loads(fuzz_inputs["deepmimic"][0])["Frames"]
