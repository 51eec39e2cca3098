"""A run: alternating single support with flight phases, found by the detector and kept as the
named flight token class (``NONE``), not as missed contacts."""

from __future__ import annotations

import numpy as np

from motionlm.motion.normalize import normalise_motion
from motionlm.motion.plausibility import measure_plausibility
from motionlm.motion.record import Motion, floor
from motionlm.segmentation.support import segment_motion
from motionlm.segmentation.taxonomy import FLIGHT, support_class, support_label


def _run(speed_m_s=3.5, step_s=0.36, contact_s=0.24, n_steps=10, fps=200.0) -> Motion:
    """Feet fixed on their footprints in stance, a lifted minimum-jerk swing, both feet airborne for
    ``step_s - contact_s`` between two contacts; pelvis, CoM and hands move with the body."""
    t = np.arange(0.0, n_steps * step_s, 1.0 / fps)
    x_body = speed_m_s * t
    feet = {}
    for k, (foot, y) in enumerate((("LF", 0.1), ("RF", -0.1))):
        p = np.zeros((t.size, 3))
        p[:, 1] = y
        # foot `foot` lands at times (2j + k) * step_s, stays contact_s, then swings to its next landing
        lands = np.arange(k, 2 * n_steps + 2, 2) * step_s - step_s
        for i, ti in enumerate(t):
            j = np.searchsorted(lands, ti, side="right") - 1
            t0 = lands[j]
            x0 = speed_m_s * (t0 + contact_s / 2)  # footprint: under the body at mid-stance
            if ti - t0 < contact_s:
                p[i, 0], p[i, 2] = x0, 0.0
            else:
                tau = (ti - t0 - contact_s) / (2 * step_s - contact_s)
                s = 10 * tau**3 - 15 * tau**4 + 6 * tau**5
                p[i, 0] = x0 + s * 2 * speed_m_s * step_s
                p[i, 2] = 0.25 * np.sin(np.pi * tau)
        feet[foot] = p
    body = np.stack([x_body, np.zeros_like(t), np.full_like(t, 1.0)], axis=1)
    pts = {**feet, "pelvis": body,
           "LH": body + [0.0, 0.25, 0.0], "RH": body + [0.0, -0.25, 0.0]}
    R = np.broadcast_to(np.eye(3), (t.size, 3, 3))
    return Motion(times_s=t, points_world_m=pts, com_world_m=body + [0, 0, 0.05], R_world_body=R,
                  surfaces=(floor(0.0),), meta={"source": "test/run", "frame_rate_hz": fps})


def test_a_run_alternates_single_support_with_named_flight_phases():
    motion = normalise_motion(_run())
    _, intervals = segment_motion(motion)
    inner = [iv.support for iv in intervals][1:-1]  # the first and last may be cut by the clip
    assert len(inner) >= 12
    pattern = [s for s in inner if s != FLIGHT]
    assert all(a != b for a, b in zip(pattern, pattern[1:])), inner  # LF and RF alternate
    assert set(pattern) == {"LF", "RF"}
    assert all((a == FLIGHT) != (b == FLIGHT) for a, b in zip(inner, inner[1:])), inner  # flight between
    assert support_class(FLIGHT) == "flight" and support_label(FLIGHT) == "NONE (flight)"
    flight = [iv for iv in intervals[1:-1] if iv.support == FLIGHT]
    assert all(0.08 <= iv.duration_s <= 0.16 for iv in flight), [iv.duration_s for iv in flight]  # 0.12 s each
    row = measure_plausibility(motion, motion_id="run", unsupported_share=sum(iv.duration_s for iv in flight) / motion.times_s[-1],
                               flight_tokens=len(flight))
    assert 0.2 < row["unsupported_share"] < 0.45
