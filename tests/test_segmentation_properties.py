"""Property tests (Hypothesis) of the segmentation invariants."""

from __future__ import annotations

import numpy as np
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from motionlm.motion.record import LIMBS, Motion, floor
from motionlm.segmentation import (
    ContactConfig,
    ContactTracks,
    ShapePoseCatalogue,
    detect_contacts,
    samples_from_motion,
    segment_support,
)
from motionlm.segmentation.taxonomy import support_limbs, token_support

FPS = 100.0

# a contact pattern: runs of (4-bit limb code, run length in frames)
runs_st = st.lists(st.tuples(st.integers(0, 15), st.integers(1, 25)), min_size=1, max_size=25)


def _tracks(runs) -> ContactTracks:
    codes = np.concatenate([np.full(n, c) for c, n in runs])
    times = np.arange(codes.size) / FPS
    return ContactTracks.from_bool(times, {limb: (codes >> b) & 1 for b, limb in enumerate(LIMBS)})


def _check_cover(intervals, n_frames):
    assert intervals[0].start_index == 0 and intervals[-1].end_index == n_frames
    for a, b in zip(intervals, intervals[1:]):
        assert a.end_index == b.start_index  # in order, no gap, no overlap
        assert a.end_s == b.start_s
        assert a.support != b.support  # neighbours differ
    for iv in intervals:
        assert iv.start_index <= iv.mid_index < iv.end_index


@settings(max_examples=150, deadline=None)
@given(runs_st)
def test_without_a_filter_intervals_are_exactly_the_runs_of_the_contacts(runs):
    tracks = _tracks(runs)
    names = tracks.support_names()
    intervals = segment_support(None, tracks)
    _check_cover(intervals, tracks.n_frames)
    for iv in intervals:
        assert set(names[iv.start_index:iv.end_index]) == {iv.support}
    # maximal: the frame before each interval has another support
    for iv in intervals[1:]:
        assert names[iv.start_index - 1] != iv.support


@settings(max_examples=150, deadline=None)
@given(runs_st, st.floats(0.0, 0.3), st.sampled_from(["keep", "merge"]))
def test_with_a_filter_intervals_cover_in_order_differ_and_are_long_enough(runs, min_duration_s, unsupported):
    tracks = _tracks(runs)
    names = tracks.support_names()
    intervals = segment_support(None, tracks, min_duration_s=min_duration_s, unsupported=unsupported)
    _check_cover(intervals, tracks.n_frames)
    if len(intervals) > 1:
        for iv in intervals:
            assert iv.duration_s >= min_duration_s - 1e-9
            if unsupported == "merge":
                assert support_limbs(iv.support) & {"LF", "RF"}
    for iv in intervals:
        # the label is a support pose the contacts really show inside the interval
        assert iv.support in set(names[iv.start_index:iv.end_index])


@settings(max_examples=60, deadline=None)
@given(runs_st, st.integers(0, 2**32 - 1), st.sampled_from(["code", "cluster"]))
def test_every_token_has_the_support_pose_of_its_contacts(runs, seed, method):
    tracks = _tracks(runs)
    T = tracks.n_frames
    assume(T >= 2)  # a Motion has at least two frames
    rng = np.random.default_rng(seed)
    pts = {name: rng.normal(0, 0.3, (T, 3)) for name in LIMBS + ("pelvis",)}
    motion = Motion(times_s=tracks.times_s, points_world_m=pts, com_world_m=pts["pelvis"],
                    R_world_body=np.broadcast_to(np.eye(3), (T, 3, 3)), surfaces=(floor(),))
    intervals = segment_support(motion, tracks)
    samples = samples_from_motion(motion, intervals)
    cat = ShapePoseCatalogue(method, random_state=seed).fit(samples)
    for iv, token in zip(intervals, cat.classify_samples(samples)):
        assert token_support(token) == iv.support
        at_mid = {limb for limb in LIMBS if tracks.tracks[limb][iv.mid_index]}
        assert support_limbs(token_support(token)) == at_mid


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 3), st.integers(8, 40)), min_size=1, max_size=10), st.integers(0, 2**32 - 1))
def test_detected_contacts_segment_into_tokens_matching_the_detected_support(runs, seed):
    """Feet that rest on the floor or hover 20 cm above it: the whole pipeline stays consistent."""
    codes = np.concatenate([np.full(n, c) for c, n in runs])
    T = codes.size
    rng = np.random.default_rng(seed)
    pts = {}
    for b, limb in enumerate(("LF", "RF")):
        z = np.where((codes >> b) & 1, 0.0, 0.2) + rng.normal(0, 0.002, T)
        pts[limb] = np.stack([np.zeros(T), np.full(T, 0.1 - 0.2 * b), z], 1)
    pts["LH"] = np.tile([0.0, 0.3, 0.9], (T, 1))
    pts["RH"] = np.tile([0.0, -0.3, 0.9], (T, 1))
    pts["pelvis"] = np.tile([0.0, 0.0, 1.0], (T, 1))
    motion = Motion(times_s=np.arange(T) / FPS, points_world_m=pts, com_world_m=pts["pelvis"],
                    R_world_body=np.broadcast_to(np.eye(3), (T, 3, 3)), surfaces=(floor(),))
    tracks = detect_contacts(motion, ContactConfig())
    intervals = segment_support(motion, tracks, min_duration_s=0.0)
    _check_cover(intervals, T)
    cat = ShapePoseCatalogue().fit(samples_from_motion(motion, intervals))
    for iv, token in zip(intervals, cat.classify_samples(samples_from_motion(motion, intervals))):
        at_mid = {limb for limb in LIMBS if tracks.tracks[limb][iv.mid_index]}
        assert support_limbs(token_support(token)) == at_mid
