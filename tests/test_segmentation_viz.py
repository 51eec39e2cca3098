"""The skeleton and timeline figures of the segmentation stage."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import LineCollection  # noqa: E402
import pytest  # noqa: E402

from motionlm.errors import ConfigError, NotFittedError, ShapeError  # noqa: E402
from motionlm.segmentation import ContactTracks, ShapePoseCatalogue, ShapeSample, segment_support  # noqa: E402
from motionlm.viz.skeleton import CONTACT_COLOUR, draw_pose, plot_catalogue  # noqa: E402
from motionlm.viz.timeline import plot_timeline  # noqa: E402

VEC = np.array([0.3, 0.1, -0.95, -0.3, -0.1, -0.95, 0.4, 0.3, -0.1, 0.0, -0.3, -0.1])


def _bones(artists):
    """(colour hex, ((x0, y0), (x1, y1))) per bone: draw_pose's LineCollection, segment by segment."""
    (coll,) = [a for a in artists if isinstance(a, LineCollection)]
    colours = [matplotlib.colors.to_hex(c) for c in coll.get_colors()]
    return list(zip(colours, coll.get_segments()))


def _markers(artists):
    """The contact points: (colour hex, x (n,), y (n,)) of the Line2D of markers, None when none."""
    lines = [a for a in artists if hasattr(a, "get_xdata")]
    assert len(lines) <= 1
    return [(matplotlib.colors.to_hex(a.get_color()), a.get_xdata(), a.get_ydata()) for a in lines]


def test_limbs_in_contact_are_red_and_the_pose_stands_at_its_offset():
    fig, ax = plt.subplots()
    artists = draw_pose(ax, VEC, in_contact="LFLH_2", forward_offset_m=2.0)
    red_hex = matplotlib.colors.to_hex(CONTACT_COLOUR)
    bones = _bones(artists)
    assert len(bones) == 10  # pelvis-neck, neck-head, and root + limb per limb
    assert sum(c == red_hex for c, _ in bones) == 2  # the two limbs in contact
    ((colour, mx, my),) = _markers(artists)
    assert colour == red_hex and len(mx) == 2  # a marker at each contact
    xs = np.concatenate([np.asarray(s)[:, 0] for _, s in bones] + [mx])
    ys = np.concatenate([np.asarray(s)[:, 1] for _, s in bones] + [my])
    assert xs.min() == pytest.approx(2.0 - 0.3) and xs.max() == pytest.approx(2.0 + 0.4)
    assert ys.min() == pytest.approx(0.0)  # the soles stand on the ground line
    assert artists[0] in ax.collections and artists[0].get_zorder() == 2  # above the window spans, as lines
    plt.close(fig)


def test_a_skeleton_colours_the_bones_of_the_contact_limb_chain():
    names = ("pelvis", "l_knee", "l_foot", "r_knee", "r_foot", "neck", "l_hand", "r_hand")
    parents = (-1, 0, 1, 0, 3, 0, 5, 5)
    p = np.array([[0, 0, 0], [0.15, 0.1, -0.5], VEC[0:3], [-0.15, -0.1, -0.5], VEC[3:6], [0, 0, 0.5], VEC[6:9],
                  VEC[9:12]], dtype=float)
    fig, ax = plt.subplots()
    artists = draw_pose(ax, VEC, in_contact={"RF"}, skeleton=(names, parents, p))
    red_hex = matplotlib.colors.to_hex(CONTACT_COLOUR)
    bones = _bones(artists)
    assert len(bones) == 7  # one per joint with a parent, in joint order
    assert [i + 1 for i, (c, _) in enumerate(bones) if c == red_hex] == [3, 4]  # r_knee, r_foot bones
    assert [len(m[1]) for m in _markers(artists)] == [1]  # the right foot's contact marker
    plt.close(fig)


def test_draw_pose_rejects_bad_input():
    fig, ax = plt.subplots()
    with pytest.raises(ShapeError, match=r"vec12 must have shape \(12,\), got \(4,\)"):
        draw_pose(ax, np.zeros(4))
    with pytest.raises(ConfigError, match="view must be one of"):
        draw_pose(ax, VEC, view="iso")
    with pytest.raises(ShapeError, match="skeleton must be"):
        draw_pose(ax, VEC, skeleton=(("a",), (-1, 0), np.zeros((1, 3))))
    plt.close(fig)


def test_catalogue_figure_has_one_figure_per_token(tmp_path):
    samples = [ShapeSample(support=s, vec12=VEC + d) for s, d in
               (("LFRF", 0.0), ("LFRF", np.r_[-0.6, np.zeros(11)]), ("RF", 0.0))]
    cat = ShapePoseCatalogue(min_count=1).fit(samples)
    fig = plot_catalogue(cat)
    texts = [t.get_text() for ax in fig.axes for t in ax.texts]
    assert sorted(t.split()[0] for t in texts) == ["LFRF_1", "LFRF_2", "RF_1"]
    fig.savefig(tmp_path / "catalogue.png")
    assert (tmp_path / "catalogue.png").stat().st_size > 1000
    with pytest.raises(NotFittedError):
        plot_catalogue(ShapePoseCatalogue())
    plt.close(fig)


def test_timeline_draws_every_interval_and_limb(tmp_path):
    times = np.arange(40) / 100.0
    lf = np.r_[np.ones(25), np.zeros(15)]
    rf = np.r_[np.zeros(10), np.ones(30)]
    tracks = ContactTracks.from_bool(times, {"LF": lf, "RF": rf})
    intervals = segment_support(None, tracks)
    fig = plot_timeline(tracks, intervals, truth={"LF": lf}, title="t")
    ax = fig.axes[0]
    assert [t.get_text() for t in ax.texts] == ["LF", "LFRF", "RF"]
    assert [tick.get_text() for tick in ax.get_yticklabels()] == ["support", "RH", "LH", "RF", "LF"]
    fig.savefig(tmp_path / "timeline.png")
    plt.close(fig)
