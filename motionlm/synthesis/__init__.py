"""Plan -> whole-body motion, and the closed loop back to tokens (issue 13, part 1).

- :func:`synthesise_plan` (:mod:`~motionlm.synthesis.synthesise`): a planned pose sequence as a
  :class:`~motionlm.motion.record.Motion` of the synthetic generator's skeleton, with the task's
  rails or tables as surfaces;
- :func:`resegment`, :func:`token_accuracy`, :func:`support_sequence`, :func:`motion_checks`,
  :func:`support_durations_s` (:mod:`~motionlm.synthesis.closed_loop`): segment the motion as the
  prepare stage does and compare with the plan; the physical checks;
- :mod:`~motionlm.synthesis.layout`: the timeline, the holds and the placement solve.

Layer: between ``study`` and ``planning``; it imports planning, corpus, prepare, segmentation and
motion, and nothing below imports it.
"""

from motionlm.synthesis.closed_loop import (
    closed_loop,
    edit_distance,
    motion_checks,
    resegment,
    support_durations_s,
    support_sequence,
    token_accuracy,
)
from motionlm.synthesis.synthesise import DEFAULT_DURATIONS_S, SynthesisSettings, synthesise_plan

__all__ = [
    "DEFAULT_DURATIONS_S", "SynthesisSettings", "closed_loop", "edit_distance", "motion_checks", "resegment", "support_durations_s",
    "support_sequence", "synthesise_plan", "token_accuracy",
]
