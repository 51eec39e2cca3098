"""Where a plan puts each contact along the walk: the geometry of the slip constraint (``Task.max_slip_m``).

A plan gives every pose w_j a CoM position x_j along the walk; the whole-body synthesis
(:func:`motionlm.synthesis.synthesise_plan`) places pose j's pelvis so that its CoM (its
catalogue skeleton's) is at x_j, and every limb at the pose's representative offset from the
pelvis. The world x of limb l's contact in pose j is therefore

    c_j(l) = x_j + scale * (rep_j[l].x - com_j.x)                         (metres along the walk)

with ``rep_j[l].x`` the forward offset of l from the pelvis in w_j's representative (body frame),
``com_j.x`` the CoM's forward offset from the pelvis in w_j's skeleton (0 without one) and
``scale`` the plan's translation scale. A limb held from pose a to pose b stays at one world
point, so the executed motion can only agree with the poses when c_a(l) .. c_b(l) nearly
coincide: the *slip* of the hold is max - min of c_j(l) over its run, and ``max_slip_m`` bounds it.

Good: off = contact_offsets_x_m(catalogue.representatives_, catalogue.skeletons_)   # token -> (4,)
      x_contact = position_m + off["LFRH_2"][LIMB_ORDER.index("RH")]
"""

from __future__ import annotations

from typing import Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

from motionlm.errors import ConfigError
from motionlm.motion.record import LIMBS
from motionlm.motion.synthetic.body import SKELETON_NAMES, com_of


def skeleton_com_x_m(skeleton: object | None) -> float:
    """The forward (body-frame x) offset of the CoM from the pelvis in a catalogue skeleton
    (``skeletons_[token]``: names, parents, (J, 3) joints relative to the pelvis); 0 where there
    is none or its joints are not the synthetic generator's (the CoM model needs them)."""
    return float(skeletons_com_x_m([skeleton])[0])


def skeletons_com_x_m(skeletons: Sequence[object | None]) -> NDArray[np.float64]:
    """(n,) :func:`skeleton_com_x_m` of each skeleton (None: none), every CoM in one vectorised
    call (the same arithmetic per skeleton)."""
    out = np.zeros(len(skeletons))
    with_skel = [i for i, sk in enumerate(skeletons) if sk is not None and tuple(sk[0]) == SKELETON_NAMES]
    if with_skel:
        p = np.stack([np.asarray(skeletons[i][2], dtype=np.float64) for i in with_skel])  # (n, J, 3), pelvis frame
        out[with_skel] = com_of({name: p[:, j] for j, name in enumerate(SKELETON_NAMES)})[:, 0]
    return out


def contact_offsets_x_m(representatives: Mapping[str, object], skeletons: Mapping[str, object] | None = None,
                        scale: float = 1.0) -> dict[str, NDArray[np.float64]]:
    """token -> (4,) the forward offset of LF, RF, LH, RH from the pose's CoM (module docstring:
    ``scale * (rep.x - com.x)``, metres): add a pose's planned position to get where it puts each
    contact along the walk. representatives: the catalogue's ``representatives_`` (token -> (12,)
    LF, RF, LH, RH xyz relative to the pelvis, body frame); skeletons: its ``skeletons_``
    (default: the CoM at the pelvis). ConfigError for a representative that is not 12 finite numbers."""
    toks = list(representatives)
    reps = [np.asarray(representatives[tok], dtype=np.float64).reshape(-1) for tok in toks]
    if any(a.shape != (12,) for a in reps) or (reps and not np.isfinite(np.stack(reps)).all()):
        for tok, a in zip(toks, reps):
            if a.shape != (12,) or not np.all(np.isfinite(a)):
                raise ConfigError(f"max_slip_m: the representative of {tok} must be 12 finite numbers (LF, RF, LH, "
                                  f"RH xyz relative to the pelvis), got shape {a.shape}")
    com_x = skeletons_com_x_m([(skeletons or {}).get(tok) for tok in toks])
    x = np.stack(reps)[:, 0::3] if reps else np.zeros((0, len(LIMBS)))  # (T, 4) the limbs' forward offsets
    return {tok: scale * (x[i] - com_x[i]) for i, tok in enumerate(toks)}


__all__ = ["contact_offsets_x_m", "skeleton_com_x_m", "skeletons_com_x_m"]
