"""The synthetic supported-walking scene generator: the default corpus's motions.

The paper's 140 recordings (seven tasks x 20 trials, half in each direction) are not available
here, so this package generates their equivalent from continuous kinematics of one skeleton with
fixed segment lengths, deterministically from a seed. The facts it is built on are in
``shared/docs/gait-facts.md``; where it departs from them, the docstrings and ``docs/corpus.md``
say so. One module per job:

- :mod:`~motionlm.motion.synthetic.config`: every parameter, typed, units in the names;
- :mod:`~motionlm.motion.synthetic.scene`: floor, beam, handrails and tables;
- :mod:`~motionlm.motion.synthetic.locomotion`: footsteps, swing feet, the CoM plan, the pelvis height;
- :mod:`~motionlm.motion.synthetic.hands`: posture for the supports, free arm swing, holds within reach;
- :mod:`~motionlm.motion.synthetic.body`: the skeleton, its IK and its CoM;
- :mod:`~motionlm.motion.synthetic.trials`: which trials, their random streams, one trial end to end.

Output: :class:`~motionlm.motion.record.Motion` records exactly like the readers give (points LF,
RF, LH, RH, pelvis; com; R_world_body; surfaces with the floor; skeleton; meta), with
``contacts_truth`` from the generator's own contact schedule. Support poses and shape poses are
NOT generated: they emerge when the segmentation stage detects contacts on these trajectories.
There is no token- or support-level Markov chain anywhere in this package.

Entry points: :class:`SyntheticConfig` (``conf/data/synthetic.yaml`` mirrors the defaults),
:func:`generate_trial` (one Motion from an explicit rng), :func:`generate_motions` (the whole
corpus from a seed), :func:`trial_plan` (task/direction/lead foot per trial), :func:`trial_rngs`.
"""

from motionlm.motion.synthetic.body import (
    SEGMENT_MASS_MODEL,
    SKELETON_NAMES,
    SKELETON_PARENTS,
    BodyModel,
    com_from_skeleton,
    two_link_ik,
)
from motionlm.motion.synthetic.config import (
    GAIT_CLASSES_DEFAULT,
    TASKS_DEFAULT,
    BodyParams,
    GaitParams,
    GeometryParams,
    HandParams,
    PostureParams,
    SyntheticConfig,
    TaskSpec,
)
from motionlm.motion.synthetic.hands import RAIL_GRIP_LATERAL_M
from motionlm.motion.synthetic.trials import TrialSpec, generate_motions, generate_trial, trial_plan, trial_rngs

__all__ = [
    "BodyModel", "BodyParams", "GAIT_CLASSES_DEFAULT", "GaitParams", "GeometryParams", "HandParams", "PostureParams",
    "RAIL_GRIP_LATERAL_M", "SEGMENT_MASS_MODEL", "SKELETON_NAMES", "SKELETON_PARENTS", "SyntheticConfig", "TASKS_DEFAULT",
    "TaskSpec", "TrialSpec", "com_from_skeleton", "generate_motions", "generate_trial", "trial_plan", "trial_rngs",
    "two_link_ik",
]
