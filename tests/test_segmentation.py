"""Contacts, support poses and shape poses on motions built here from explicit arrays."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from motionlm.errors import (
    ConfigError,
    CorpusFormatError,
    InvalidRecordError,
    NotFittedError,
    ShapeError,
    UnknownTokenError,
)
from motionlm.motion.record import Motion, Skeleton, Surface, floor
from motionlm.segmentation import (
    CatalogueFormatError,
    ContactConfig,
    ContactTracks,
    ShapePoseCatalogue,
    ShapeSample,
    SupportInterval,
    detect_contacts,
    frame_supports,
    sample_from_interval,
    samples_from_motion,
    segment_motion,
    segment_support,
    shape_code,
)
from motionlm.segmentation.contacts import hysteresis, remove_short_runs

FPS = 100.0


def _motion(points: dict, *, surfaces=(floor(),), R=None, skeleton=None) -> Motion:
    T = len(next(iter(points.values())))
    times = np.arange(T) / FPS
    pts = {name: np.zeros((T, 3)) for name in ("LF", "RF", "LH", "RH", "pelvis")}
    pts["LH"][:] = (0.0, 0.3, 0.9)
    pts["RH"][:] = (0.0, -0.3, 0.9)
    pts["pelvis"][:] = (0.0, 0.0, 1.0)
    pts["LF"][:] = (0.0, 0.1, 0.0)
    pts["RF"][:] = (0.0, -0.1, 0.0)
    pts.update({k: np.asarray(v, dtype=float) for k, v in points.items()})
    if R is None:
        R = np.broadcast_to(np.eye(3), (T, 3, 3))
    return Motion(times_s=times, points_world_m=pts, com_world_m=pts["pelvis"], R_world_body=R,
                  surfaces=surfaces, skeleton=skeleton)


def _walk(n_cycles: int = 3, cycle_s: float = 1.0, stance_frac: float = 0.6, stride_m: float = 1.2,
          swing_height_m: float = 0.08):
    """A gait: each foot stands still for stance_frac of a cycle, then swings forward by a stride.

    Returns (motion, truth) with truth: limb -> (T,) bool (the planted frames)."""
    T = int(round(n_cycles * cycle_s * FPS))
    t = np.arange(T) / FPS
    v = stride_m / cycle_s
    pts, truth = {}, {}
    for limb, offset, y in (("LF", 0.0, 0.1), ("RF", 0.5, -0.1)):
        phase = (t / cycle_s + offset) % 1.0
        cycle = np.floor(t / cycle_s + offset)
        stance = phase < stance_frac
        s = np.clip((phase - stance_frac) / (1 - stance_frac), 0, 1)
        smooth = s * s * (3 - 2 * s)
        x = (cycle + np.where(stance, 0.0, smooth)) * stride_m - offset * stride_m
        z = np.where(stance, 0.0, swing_height_m * np.sin(np.pi * s))
        pts[limb] = np.stack([x, np.full(T, y), z], 1)
        truth[limb] = stance
    pelvis = np.stack([v * t - 0.2, np.zeros(T), np.full(T, 0.95)], 1)
    pts["pelvis"] = pelvis
    pts["LH"] = pelvis + np.stack([0.25 * np.sin(2 * np.pi * t / cycle_s), np.full(T, 0.3), np.full(T, -0.1)], 1)
    pts["RH"] = pelvis + np.stack([-0.25 * np.sin(2 * np.pi * t / cycle_s), np.full(T, -0.3), np.full(T, -0.1)], 1)
    return _motion(pts), truth


def _events(track):
    d = np.diff(track.astype(int))
    return np.flatnonzero(d == 1) + 1, np.flatnonzero(d == -1) + 1


# --------------------------------------------------------------------------------------------
# contacts
# --------------------------------------------------------------------------------------------


def test_planted_feet_of_a_walk_are_detected_within_three_frames_of_the_truth():
    motion, truth = _walk()
    tracks = detect_contacts(motion, ContactConfig())
    for limb in ("LF", "RF"):
        on_t, off_t = _events(truth[limb])
        on_d, off_d = _events(tracks.tracks[limb])
        assert len(on_d) == len(on_t) and len(off_d) == len(off_t), limb
        assert np.all(np.abs(on_d - on_t) <= 3) and np.all(np.abs(off_d - off_t) <= 3), limb
        assert (tracks.tracks[limb] == truth[limb]).mean() > 0.95
    assert not tracks.tracks["LH"].any() and not tracks.tracks["RH"].any()  # swinging hands
    assert set(tracks.surface["LF"][tracks.tracks["LF"]]) == {"floor"}
    assert set(tracks.surface["LF"][~tracks.tracks["LF"]]) == {""}


def test_a_limb_is_in_contact_when_any_of_its_points_is():
    T = 50
    high = np.tile([0.0, 0.1, 0.3], (T, 1))  # the sole point is 30 cm up ...
    toe = np.tile([0.1, 0.1, 0.0], (T, 1))  # ... but the toe rests on the floor
    cfg = ContactConfig(calibrate_offsets=False)
    assert not detect_contacts(_motion({"LF": high}), cfg).tracks["LF"].any()
    tracks = detect_contacts(_motion({"LF": high, "LF/toe": toe}), cfg)
    assert tracks.tracks["LF"].all()
    assert not detect_contacts(_motion({"LF": high, "marker/toe": toe}), cfg).tracks["LF"].any()


def test_hysteresis_keeps_the_state_between_the_enter_and_leave_thresholds():
    # a resting foot that rises to 4 cm (between enter 3 cm and leave 5 cm) stays in contact ...
    T = 60
    z = np.zeros(T)
    z[20:40] = 0.04
    z[10:11] = 0.0
    p = np.stack([np.zeros(T), np.full(T, 0.1), z], 1)
    # speed thresholds out of the way: this test is about distance only
    feet = dataclasses.replace(ContactConfig().feet, enter_speed_m_s=100.0, leave_speed_m_s=100.0)
    cfg = ContactConfig(calibrate_offsets=False, speed_window_s=0.0, min_contact_duration_s=0, min_gap_duration_s=0,
                        feet=feet)
    assert detect_contacts(_motion({"LF": p}), cfg).tracks["LF"].all()
    # ... but a foot that starts at 4 cm never enters
    p2 = p.copy()
    p2[:20, 2] = 0.04
    tr = detect_contacts(_motion({"LF": p2}), cfg).tracks["LF"]
    assert not tr[:20].any() and tr[40:].all() and not tr[20:40].any()


def test_hysteresis_function_is_vectorised_state_logic():
    enter = np.array([0, 1, 0, 0, 0, 0, 1, 0], bool)
    leave = np.array([1, 0, 0, 1, 0, 0, 0, 0], bool)
    assert hysteresis(enter, leave).tolist() == [False, True, True, False, False, False, True, True]
    assert hysteresis(np.zeros(3, bool), np.zeros(3, bool), initial=True).tolist() == [True] * 3


def test_short_gaps_are_filled_and_short_contacts_dropped():
    times = np.arange(20) / FPS
    track = np.array([1] * 6 + [0] * 2 + [1] * 6 + [0] * 4 + [1] * 2, bool)
    filled = remove_short_runs(track, times, value=False, min_duration_s=0.03)
    assert filled[:14].all() and not filled[14:18].any()
    dropped = remove_short_runs(filled, times, value=True, min_duration_s=0.03)
    assert not dropped[18:].any() and dropped[:14].all()
    # gaps touching the ends are kept (the recording cut them)
    edge = np.array([0, 1, 1, 1, 1, 1], bool)
    assert remove_short_runs(edge, times[:6], value=False, min_duration_s=0.05).tolist() == edge.tolist()


def test_fast_points_near_a_surface_are_not_in_contact():
    T = 50
    x = np.linspace(0, 2.0, T)  # 4 m/s just above the floor
    p = np.stack([x, np.full(T, 0.1), np.full(T, 0.01)], 1)
    assert not detect_contacts(_motion({"LF": p})).tracks["LF"].any()


def test_surfaces_are_attributed_and_limited_per_limb_kind():
    T = 40
    beam = Surface(name="beam", kind="beam", shape="box", center_m=(1.0, 0.0, 0.1), half_extent_m=(2.0, 0.05))
    rail = Surface(name="rail_left", kind="handrail", shape="segment", p0_m=(-1, 0.5, 0.95), p1_m=(3, 0.5, 0.95),
                   radius_m=0.02)
    on_beam = np.tile([0.5, 0.0, 0.1], (T, 1))
    on_floor = np.tile([0.5, -0.3, 0.0], (T, 1))
    on_rail = np.tile([0.5, 0.5, 0.97], (T, 1))
    hand_on_floor = np.tile([0.5, -0.5, 0.0], (T, 1))
    m = _motion({"LF": on_beam, "RF": on_floor, "LH": on_rail, "RH": hand_on_floor}, surfaces=(floor(), beam, rail))
    tr = detect_contacts(m)
    assert set(tr.surface["LF"]) == {"beam"} and set(tr.surface["RF"]) == {"floor"}
    assert set(tr.surface["LH"]) == {"rail_left"} and set(tr.surface["RH"]) == {"floor"}
    no_floor_hands = ContactConfig.from_dict({"hands": {"surfaces": ["handrail", "table"]}})
    tr2 = detect_contacts(m, no_floor_hands)
    assert tr2.tracks["LH"].all() and not tr2.tracks["RH"].any()
    # a motion without any allowed surface has no contact for that limb kind
    assert not detect_contacts(_motion({"LH": on_rail}), no_floor_hands).tracks["LH"].any()


def test_marker_offsets_are_calibrated_only_when_enabled():
    motion, truth = _walk()
    lifted = {k: motion.points_world_m[k] + np.array([0, 0, 0.045]) for k in ("LF", "RF")}  # heel markers
    m = _motion({**{k: motion.points_world_m[k] for k in ("pelvis", "LH", "RH")}, **lifted})
    calibrated = detect_contacts(m)
    assert (calibrated.tracks["LF"] == truth["LF"]).mean() > 0.95
    assert calibrated.offsets_m["LF"] == pytest.approx(0.045, abs=0.005)
    assert calibrated.offsets_m["LH"] == 0.0  # free hands are not "resting" on anything
    assert not detect_contacts(m, ContactConfig(calibrate_offsets=False)).tracks["LF"].any()


def test_support_names_follow_the_taxonomy_order():
    times = np.arange(3) / FPS
    tr = ContactTracks.from_bool(times, {"RH": [1, 0, 0], "LF": [1, 1, 0], "RF": [0, 1, 0]})
    assert tr.support_names().tolist() == ["LFRH", "LFRF", "NONE"]
    assert tr.intervals("LF") == [(0, 2)]


def test_contact_config_rejects_contradictory_or_unknown_settings():
    with pytest.raises(ConfigError, match="enter_distance_m .* must not exceed leave_distance_m"):
        ContactConfig.from_dict({"feet": {"enter_distance_m": 0.1, "leave_distance_m": 0.05}})
    with pytest.raises(ConfigError, match=r"segmentation.contacts.min_contact_s: Key 'min_contact_s' not in 'ContactConfig'"):
        ContactConfig.from_dict({"min_contact_s": 0.1})
    with pytest.raises(ConfigError, match=r"segmentation.contacts.hands.radius: Key 'radius' not in 'LimbContactConfig'"):
        ContactConfig.from_dict({"hands": {"radius": 1}})
    with pytest.raises(ConfigError, match=r"segmentation.contacts.calibrate_offsets: Value 'maybe' is not a valid bool"):
        ContactConfig.from_dict({"calibrate_offsets": "maybe"})
    with pytest.raises(ConfigError, match="'wall'.* are not surface kinds"):
        ContactConfig.from_dict({"feet": {"surfaces": ["floor", "wall"]}})
    with pytest.raises(ConfigError, match="min_gap_duration_s must be >= 0"):
        ContactConfig(min_gap_duration_s=-1)
    with pytest.raises(ConfigError, match="must be a ContactConfig"):
        detect_contacts(_walk()[0], {"feet": {}})


def test_contact_config_round_trips_through_a_plain_dict():
    cfg = ContactConfig.from_dict({"feet": {"enter_speed_m_s": 0.4}, "min_gap_duration_s": 0.1})
    assert ContactConfig.from_dict(cfg.to_dict()) == cfg
    assert cfg.feet.enter_speed_m_s == 0.4 and cfg.feet.leave_speed_m_s == ContactConfig().feet.leave_speed_m_s


def test_contact_tracks_reject_wrong_shapes():
    with pytest.raises(ShapeError, match=r"tracks\['LF'\]: expected shape \(3,\), got \(4,\)"):
        ContactTracks.from_bool(np.arange(3.0), {"LF": [1, 0, 1, 1]})
    with pytest.raises(InvalidRecordError, match=r"unknown limb\(s\) \['LF/toe'\]"):
        ContactTracks.from_bool(np.arange(3.0), {"LF/toe": [1, 0, 1]})
    with pytest.raises(InvalidRecordError, match="unknown limb 'XX'"):
        ContactTracks.from_bool(np.arange(3.0), {}).events_s("XX")
    with pytest.raises(InvalidRecordError, match="lacks limb"):
        ContactTracks(times_s=np.arange(3.0), tracks={"LF": [1, 0, 1]})


# --------------------------------------------------------------------------------------------
# support poses
# --------------------------------------------------------------------------------------------


def _tracks_from_supports(supports: list[str]) -> ContactTracks:
    times = np.arange(len(supports)) / FPS
    tracks = {limb: [limb in s for s in supports] for limb in ("LF", "RF", "LH", "RH")}
    return ContactTracks.from_bool(times, tracks)


def test_walk_segments_into_alternating_single_and_double_support():
    motion, _ = _walk()
    tracks, intervals = segment_motion(motion, ContactConfig(), min_duration_s=0.05)
    names = [iv.support for iv in intervals]
    assert len(names) >= 10
    for a, b in zip(names, names[1:]):
        assert {len(a), len(b)} == {2, 4}  # LF/RF alternate with LFRF
    assert {"LF", "RF", "LFRF"} == set(names)


def test_intervals_are_maximal_and_carry_times_and_middle_frames():
    tr = _tracks_from_supports(["LF"] * 4 + ["LFRF"] * 3 + ["RF"] * 5)
    ivs = segment_support(None, tr)
    assert [(iv.support, iv.start_index, iv.end_index, iv.mid_index) for iv in ivs] == [
        ("LF", 0, 4, 2), ("LFRF", 4, 7, 5), ("RF", 7, 12, 9)]
    assert ivs[1].start_s == pytest.approx(0.04) and ivs[1].end_s == pytest.approx(0.07)
    assert ivs[-1].end_s == pytest.approx(0.12)  # last frame + one step
    assert frame_supports(ivs, 12).tolist() == ["LF"] * 4 + ["LFRF"] * 3 + ["RF"] * 5


def test_a_short_interval_between_equal_neighbours_merges_them_into_one():
    tr = _tracks_from_supports(["LF"] * 10 + ["LFRH"] * 2 + ["LF"] * 10 + ["LFRF"] * 10)
    ivs = segment_support(None, tr, min_duration_s=0.05)
    assert [(iv.support, iv.start_index, iv.end_index) for iv in ivs] == [("LF", 0, 22), ("LFRF", 22, 32)]


def test_a_short_interval_joins_its_longer_neighbour_and_the_first_joins_the_second():
    tr = _tracks_from_supports(["LF"] * 2 + ["LFRF"] * 10 + ["RFRH"] * 3 + ["RF"] * 12)
    ivs = segment_support(None, tr, min_duration_s=0.05)
    assert [(iv.support, iv.start_index, iv.end_index) for iv in ivs] == [("LFRF", 0, 12), ("RF", 12, 27)]


def test_flight_is_kept_by_default_and_merged_on_request():
    tr = _tracks_from_supports(["LF"] * 10 + [""] * 10 + ["RF"] * 12 + ["LH"] * 10)
    kept = segment_support(None, tr, min_duration_s=0.05)
    assert [iv.support for iv in kept] == ["LF", "NONE", "RF", "LH"]
    merged = segment_support(None, tr, min_duration_s=0.05, unsupported="merge")
    assert [iv.support for iv in merged] == ["LF", "RF"]
    assert merged[-1].end_index == 42
    only_flight = segment_support(None, _tracks_from_supports([""] * 5), unsupported="merge")
    assert [iv.support for iv in only_flight] == ["NONE"]


def test_segment_support_rejects_bad_arguments():
    motion, _ = _walk(n_cycles=1)
    tr = _tracks_from_supports(["LF"] * 5)
    with pytest.raises(InvalidRecordError, match="the motion has 100 frames but the contact tracks 5"):
        segment_support(motion, tr)
    with pytest.raises(ConfigError, match="unsupported must be 'keep' or 'merge', got 'drop'"):
        segment_support(None, tr, unsupported="drop")
    with pytest.raises(ConfigError, match="min_duration_s must be >= 0"):
        segment_support(None, tr, min_duration_s=-0.1)
    with pytest.raises(InvalidRecordError, match="mid_index 9 outside"):
        SupportInterval(support="LF", start_index=0, end_index=5, start_s=0, end_s=0.05, mid_index=9)
    with pytest.raises(UnknownTokenError, match="'FL' is not a support-pose name"):
        SupportInterval(support="FL", start_index=0, end_index=5, start_s=0, end_s=0.05, mid_index=2)


# --------------------------------------------------------------------------------------------
# shape samples and the catalogue
# --------------------------------------------------------------------------------------------


def _vec(lf=0.0, rf=0.0, lh=0.0, rh=0.0, z_feet=-0.95, z_hands=-0.1) -> np.ndarray:
    return np.array([lf, 0.1, z_feet, rf, -0.1, z_feet, lh, 0.3, z_hands, rh, -0.3, z_hands])


def test_sample_from_interval_is_the_body_frame_vector_at_the_middle_frame():
    T = 10
    # walking along +y: body forward = world +y, body left = world -x
    R = np.broadcast_to(np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]), (T, 3, 3))
    pelvis = np.tile([1.0, 2.0, 1.0], (T, 1))
    pelvis[:, 1] += np.arange(T) * 0.01
    lf = pelvis + np.array([0.0, 0.3, -1.0])  # 0.3 m ahead of the pelvis in the world's +y
    joints = np.stack([pelvis, lf], axis=1)
    m = _motion({"pelvis": pelvis, "LF": lf}, R=R,
                skeleton=Skeleton(names=("pelvis", "lfoot"), parents=(-1, 0), p_world_m=joints))
    iv = SupportInterval(support="LF", start_index=2, end_index=8, start_s=0.02, end_s=0.08, mid_index=5)
    s = sample_from_interval(m, iv)
    assert s.support == "LF"
    np.testing.assert_allclose(s.vec12[:3], [0.3, 0.0, -1.0], atol=1e-12)
    np.testing.assert_allclose(s.skeleton_body_m[1], [0.3, 0.0, -1.0], atol=1e-12)
    np.testing.assert_allclose(s.vec12, m.end_effectors_body_m(5))
    assert s.skeleton_parents == (-1, 0)
    bad = SupportInterval(support="LF", start_index=20, end_index=30, start_s=0.2, end_s=0.3, mid_index=25)
    with pytest.raises(InvalidRecordError, match="outside the motion's 10 frames"):
        sample_from_interval(m, bad)


def test_shape_code_is_front_near_behind_along_the_forward_axis():
    assert shape_code(_vec(lf=0.3, rf=-0.3, lh=0.0, rh=0.5), foot_near_m=0.12, hand_near_m=0.15) == "FBNF"
    assert shape_code(_vec(lf=0.1, rf=-0.1, lh=-0.2), foot_near_m=0.12, hand_near_m=0.15) == "NNBN"


def _samples(support: str, xs: list[tuple], *, jitter: float = 0.0, rng=None) -> list[ShapeSample]:
    out = []
    for i, x in enumerate(xs):
        v = _vec(*x)
        if jitter:
            v = v + rng.normal(0, jitter, 12)
        out.append(ShapeSample(support=support, vec12=v, source=f"{support}#{i}"))
    return out


def test_code_catalogue_names_tokens_by_descending_frequency_then_code():
    samples = (_samples("LFRF", [(0.3, -0.3)] * 3 + [(-0.3, 0.3)] * 5 + [(0.0, 0.0)] * 3)
               + _samples("LF", [(0.0, 0.0)] * 2))
    cat = ShapePoseCatalogue("code").fit(samples)
    assert cat.tokens_ == ("LF_1", "LFRF_1", "LFRF_2", "LFRF_3")
    assert [cat.codes_[t] for t in ("LFRF_1", "LFRF_2", "LFRF_3")] == ["BFNN", "FBNN", "NNNN"]
    assert cat.counts_ == {"LF_1": 2, "LFRF_1": 5, "LFRF_2": 3, "LFRF_3": 3}
    assert cat.shape_counts() == {"LF": 1, "LFRF": 3}
    assert cat.classify("LFRF", _vec(0.25, -0.28)) == "LFRF_2"
    assert cat.classify("LF", _vec(0.5, -0.5)) == "LF_1"  # the only shape pose of LF


def test_the_representative_is_the_medoid_of_its_code():
    xs = [(0.2, -0.3), (0.25, -0.3), (0.3, -0.3), (0.35, -0.3), (0.9, -0.3)]  # 1-D: the medoid is the median
    cat = ShapePoseCatalogue("code").fit(_samples("LFRF", xs))
    np.testing.assert_array_equal(cat.representatives_["LFRF_1"], _vec(0.3, -0.3))


def test_min_count_drops_rare_codes_but_keeps_one_token_per_support():
    samples = _samples("LFRF", [(0.3, -0.3)] * 4 + [(0.0, 0.0)]) + _samples("RF", [(0.0, 0.3), (0.0, -0.3)])
    cat = ShapePoseCatalogue("code", min_count=2).fit(samples)
    assert cat.support_tokens_ == {"LFRF": ("LFRF_1",), "RF": ("RF_1",)}
    assert cat.codes_["RF_1"] == "NBNN"  # equal counts: the code order decides (B < F)
    assert cat.counts_["LFRF_1"] == 5  # the rare sample is classified to the nearest token


def test_cluster_catalogue_finds_well_separated_groups_deterministically():
    rng = np.random.default_rng(1)
    samples = _samples("LFRF", [(0.3, -0.3)] * 30 + [(-0.3, 0.3)] * 20 + [(0.0, 0.0, 0.4, -0.4)] * 10,
                       jitter=0.01, rng=rng)
    samples += _samples("LF", [(0.0, 0.0)] * 15, jitter=0.01, rng=rng)
    cat = ShapePoseCatalogue("cluster", cluster_radius_m=0.1, random_state=7).fit(samples)
    assert cat.shape_counts() == {"LF": 1, "LFRF": 3}
    assert [cat.counts_[f"LFRF_{k}"] for k in (1, 2, 3)] == [30, 20, 10]
    assert cat.codes_["LFRF_1"] is None
    again = ShapePoseCatalogue("cluster", cluster_radius_m=0.1, random_state=7).fit(samples)
    assert again.to_dict() == cat.to_dict()
    assert cat.classify("LFRF", _vec(-0.28, 0.31)) == "LFRF_2"


def test_unseen_support_raises_or_maps_to_the_unknown_shape():
    cat = ShapePoseCatalogue().fit(_samples("LFRF", [(0.0, 0.0)]))
    with pytest.raises(UnknownTokenError, match=r"support pose 'RFRH' was not seen .*\(it knows \['LFRF'\]"):
        cat.classify("RFRH", _vec())
    unk = ShapePoseCatalogue(unseen_support="unk").fit(_samples("LFRF", [(0.0, 0.0)]))
    assert unk.classify("RFRH", _vec()) == "RFRH_0"
    with pytest.raises(UnknownTokenError, match="'XX' is not a support-pose name"):
        unk.classify("XX", _vec())


def test_catalogue_bad_use_raises_specific_errors():
    with pytest.raises(NotFittedError, match="not fitted yet. Call 'fit'"):
        ShapePoseCatalogue().classify("LF", _vec())
    with pytest.raises(NotFittedError):
        ShapePoseCatalogue().save("/nonexistent/never-written.json")
    with pytest.raises(ConfigError, match="method must be 'code' or 'cluster', got 'kmeans'"):
        ShapePoseCatalogue("kmeans").fit(_samples("LF", [(0, 0)]))
    with pytest.raises(ConfigError, match="min_count must be an int >= 1"):
        ShapePoseCatalogue(min_count=0).fit(_samples("LF", [(0, 0)]))
    with pytest.raises(InvalidRecordError, match="no samples"):
        ShapePoseCatalogue().fit([])
    with pytest.raises(InvalidRecordError, match=r"samples\[0\] is a ndarray, expected ShapeSample"):
        ShapePoseCatalogue().fit([_vec()])
    cat = ShapePoseCatalogue().fit(_samples("LF", [(0, 0)]))
    with pytest.raises(ShapeError, match=r"vec12 must have shape \(12,\), got \(11,\)"):
        cat.classify("LF", np.zeros(11))
    with pytest.raises(ShapeError, match=r"expected shape \(12,\), got \(3,\)"):
        ShapeSample(support="LF", vec12=np.zeros(3), source="m#0")
    with pytest.raises(InvalidRecordError, match="NaN"):
        ShapeSample(support="LF", vec12=np.full(12, np.nan))


def test_catalogue_save_load_round_trips_exactly(tmp_path):
    motion, _ = _walk(n_cycles=2)
    joints = np.stack([motion.points_world_m["pelvis"], motion.points_world_m["LF"]], axis=1)
    motion = Motion(times_s=motion.times_s, points_world_m=motion.points_world_m, com_world_m=motion.com_world_m,
                    R_world_body=motion.R_world_body, surfaces=motion.surfaces,
                    skeleton=Skeleton(names=("pelvis", "lfoot"), parents=(-1, 0), p_world_m=joints),
                    meta={"source": "walk"})
    _, ivs = segment_motion(motion, ContactConfig(), min_duration_s=0.05)
    samples = samples_from_motion(motion, ivs)
    assert samples[0].source == "walk#0"
    cat = ShapePoseCatalogue().fit(samples)
    path = cat.save(tmp_path / "catalogue.json")
    back = ShapePoseCatalogue.load(path)
    assert back.tokens_ == cat.tokens_ and back.counts_ == cat.counts_ and back.get_params() == cat.get_params()
    for t in cat.tokens_:
        np.testing.assert_array_equal(back.representatives_[t], cat.representatives_[t])
        np.testing.assert_array_equal(back.skeletons_[t][2], cat.skeletons_[t][2])
    assert back.classify_samples(samples) == cat.classify_samples(samples)
    back.save(tmp_path / "again.json")
    assert (tmp_path / "again.json").read_bytes() == path.read_bytes()
    assert json.loads(path.read_text())["version"] == 1


@pytest.mark.parametrize("mutate, message", [
    (lambda d: d.update(format="tokenizer"), "'format' must be 'motionlm.shape_pose_catalogue'"),
    (lambda d: d.update(version=99), "catalogue version 99 is not supported"),
    (lambda d: d["tokens"]["LF_1"].update(vec12=[0.0] * 11), r"tokens\['LF_1'\].vec12: expected 12 finite numbers"),
    (lambda d: d["tokens"].update({"LX_1": d["tokens"]["LF_1"]}), r"tokens\['LX_1'\]: .*not a shape-pose token"),
    (lambda d: d["params"].update(colour="red"), "'params' must be a mapping with keys among"),
    (lambda d: d.update(tokens={}), "'tokens' must be a non-empty mapping"),
])
def test_loading_a_damaged_catalogue_names_the_file_and_element(tmp_path, mutate, message):
    cat = ShapePoseCatalogue().fit(_samples("LF", [(0, 0)]))
    d = cat.to_dict()
    mutate(d)
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(d))
    with pytest.raises(CatalogueFormatError, match=message) as info:
        ShapePoseCatalogue.load(path)
    assert str(path) in str(info.value)
    assert isinstance(info.value, CorpusFormatError)


def test_loading_a_file_that_is_not_json_says_so(tmp_path):
    path = tmp_path / "catalogue.json"
    path.write_text("LF_1 0.0 0.1\n")
    with pytest.raises(CatalogueFormatError, match=f"{path}: not a JSON file"):
        ShapePoseCatalogue.load(path)


def test_the_default_yaml_is_the_library_default_and_builds_every_object():
    from conftest import compose_app

    cfg = compose_app("prepare")["segmentation"]
    assert ContactConfig.from_dict(cfg["contacts"]) == ContactConfig()
    assert ShapePoseCatalogue(**cfg["catalogue"]).get_params() == ShapePoseCatalogue().get_params()
    motion, _ = _walk(n_cycles=1)
    assert segment_motion(motion, ContactConfig.from_dict(cfg["contacts"]), **cfg["support"])[1]
