"""Contact detection and support poses on the real recordings in ../shared/data/real.

Skipped with a reason where ../shared is absent or a reader is not available.
"""

from __future__ import annotations

import importlib

import numpy as np
import pytest

from conftest import shared_path
from motionlm.segmentation import ContactConfig, detect_contacts, segment_support

# Stance on the force plates of rajagopal_walk_grf.mot (vertical force above 20 N), from
# ../shared/data/real/PROVENANCE.md; the test cross-checks them against the reader's GRF truth.
PLATE_STANCE_S = {"RF": [(0.268, 1.024), (1.412, 2.168)], "LF": [(0.836, 1.590)]}
TOLERANCE_S = 0.050


def _read(path, reader: str, func: str, **options):
    """motionlm.motion.read_motion where it works, else the format's reader module directly."""
    try:
        from motionlm.motion.readers import read_motion  # noqa: F401  (the dispatcher exists)
    except ImportError:
        try:
            module = importlib.import_module(f"motionlm.motion.readers.{reader}")
        except ImportError:
            pytest.skip(f"no reader for {path.name} yet (motionlm.motion.readers.{reader})")
        return getattr(module, func)(path, **options)
    from motionlm.motion import read_motion

    return read_motion(path, **options)


@pytest.fixture(scope="module")
def opensim_walk():
    trc = shared_path("data", "real", "opensim", "rajagopal_walk.trc")
    grf = shared_path("data", "real", "opensim", "rajagopal_walk_grf.mot")
    return _read(trc, "trc", "read_trc", grf=grf)


def test_every_force_plate_onset_and_offset_is_matched_within_50_ms(opensim_walk):
    tracks = detect_contacts(opensim_walk, ContactConfig())
    for limb, stances in PLATE_STANCE_S.items():
        onsets, offsets = tracks.events_s(limb)
        for on_s, off_s in stances:
            assert np.min(np.abs(onsets - on_s)) <= TOLERANCE_S, f"{limb} onset {on_s}s: detected onsets {onsets}"
            assert np.min(np.abs(offsets - off_s)) <= TOLERANCE_S, f"{limb} offset {off_s}s: detected offsets {offsets}"


def test_contact_is_unbroken_through_every_plate_stance(opensim_walk):
    """One detected contact spans each stance: it starts within 50 ms of the plate's onset, ends within
    50 ms of its offset, and has no gap in between (zero force off the plates is not swing)."""
    tracks = detect_contacts(opensim_walk, ContactConfig())
    t = tracks.times_s
    for limb, stances in PLATE_STANCE_S.items():
        for on_s, off_s in stances:
            spans = [(t[s], t[e - 1]) for s, e in tracks.intervals(limb) if t[s] <= off_s and t[e - 1] >= on_s]
            assert len(spans) == 1, f"{limb} stance {on_s}-{off_s}s is covered by {spans}"
            start, end = spans[0]
            assert abs(start - on_s) <= TOLERANCE_S and abs(end - off_s) <= TOLERANCE_S, (limb, spans)
            inner = (t >= on_s + TOLERANCE_S) & (t <= off_s - TOLERANCE_S)
            assert tracks.tracks[limb][inner].all()


def test_the_plate_stances_used_here_are_the_ones_the_reader_finds(opensim_walk):
    truth = opensim_walk.meta.get("contacts_truth_intervals_s")
    if truth is None:
        pytest.skip("the TRC reader does not report force-plate stance intervals")
    for limb, stances in PLATE_STANCE_S.items():
        np.testing.assert_allclose(np.asarray(truth[limb], dtype=float), stances, atol=0.002)


def test_the_opensim_walk_alternates_single_and_double_foot_support(opensim_walk):
    intervals = segment_support(opensim_walk, detect_contacts(opensim_walk), min_duration_s=0.05)
    names = [iv.support for iv in intervals]
    assert len(names) >= 7
    assert all({a, b} in ({"LF", "LFRF"}, {"RF", "LFRF"}) for a, b in zip(names, names[1:])), names


def test_kit_motion_395_alternates_single_and_double_foot_support():
    path = shared_path("data", "real", "kit-mmm", "walking_medium01_motion395.xml")
    motion = _read(path, "mmm", "read_mmm")
    tracks = detect_contacts(motion, ContactConfig())
    names = [iv.support for iv in segment_support(motion, tracks, min_duration_s=0.05)]
    assert len(names) >= 8, names  # a 2.5 m walk: at least four steps
    assert all({a, b} in ({"LF", "LFRF"}, {"RF", "LFRF"}) for a, b in zip(names, names[1:])), names
    assert not tracks.tracks["LH"].any() and not tracks.tracks["RH"].any()


def test_the_standing_wave_is_double_foot_support_throughout():
    path = shared_path("data", "real", "kit-mmm", "wave_left01.mmm2.xml")
    motion = _read(path, "mmm", "read_mmm")
    intervals = segment_support(motion, detect_contacts(motion, ContactConfig()), min_duration_s=0.05)
    assert [(iv.support, iv.start_index, iv.end_index) for iv in intervals] == [("LFRF", 0, motion.n_frames)]


def test_the_deepmimic_crawl_shows_hand_contacts_with_the_floor():
    path = shared_path("data", "real", "deepmimic", "humanoid3d_crawl.txt")
    motion = _read(path, "deepmimic", "read_deepmimic")
    tracks = detect_contacts(motion, ContactConfig())
    for limb in ("LH", "RH"):
        assert tracks.tracks[limb].mean() > 0.2, f"{limb} in contact in {tracks.tracks[limb].mean():.0%} of frames"
        assert set(tracks.surface[limb][tracks.tracks[limb]]) == {"floor"}
    supports = {iv.support for iv in segment_support(motion, tracks, min_duration_s=0.05)}
    assert supports & {"LFRFLH", "LFRFRH", "LFRFLHRH", "RFLH", "LFRH"}, supports


def test_the_deepmimic_walk_has_no_hand_contact():
    path = shared_path("data", "real", "deepmimic", "humanoid3d_walk.txt")
    motion = _read(path, "deepmimic", "read_deepmimic")
    tracks = detect_contacts(motion, ContactConfig())
    assert not tracks.tracks["LH"].any() and not tracks.tracks["RH"].any()
    assert tracks.tracks["LF"].any() and tracks.tracks["RF"].any()
