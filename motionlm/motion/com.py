"""Whole-body centre of mass from segment end points, with Winter's segment masses.

Shared by the readers (TRC, DeepMimic: :mod:`motionlm.motion.readers`) and the synthetic
generator (:mod:`motionlm.motion.synthetic.body`), neither of which imports the other for it.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
from numpy.typing import NDArray

# Segment masses (fraction of body mass) and CoM positions along each segment (proximal ->
# distal), after Winter, Biomechanics and Motor Control of Human Movement, Table 4.1.
WINTER_SEGMENTS: tuple[tuple[str, float, float], ...] = (
    ("head", 0.081, 1.0),  # head and neck: its CoM is taken at the given point
    ("trunk", 0.497, 0.5),
    ("upper_arm", 0.028, 0.436),
    ("forearm", 0.016, 0.430),
    ("hand", 0.006, 1.0),
    ("thigh", 0.100, 0.433),
    ("shank", 0.0465, 0.433),
    ("foot", 0.0145, 0.5),
)


def winter_com(segments: Sequence[tuple[str, NDArray[np.float64], NDArray[np.float64]]]) -> NDArray[np.float64]:
    """Whole-body CoM (T, 3) from (kind, proximal (T,3), distal (T,3)) segments with Winter's masses.

    ``kind`` is a WINTER_SEGMENTS name; bilateral kinds appear twice. Masses are renormalised over
    the segments given, so a partial body still gives a weighted mean.
    """
    table = {name: (mass, frac) for name, mass, frac in WINTER_SEGMENTS}
    total = 0.0
    acc = None
    for kind, prox, dist in segments:
        mass, frac = table[kind]
        c = prox + frac * (dist - prox)
        acc = mass * c if acc is None else acc + mass * c
        total += mass
    return acc / total
