"""An independent checker of plans: re-derives everything from the plan's tokens and the task.

It shares no code with the search beyond the Task record and the taxonomy: positions are summed
again from the translations (looked up in the translation model when given), contacts are read
from the token names, holds are measured run by run, penalties recounted window by window. With
``Task.max_slip_m`` each contact's world x is recomputed from the representatives
(:mod:`motionlm.planning.slip`, the geometry the synthesis places poses with) and its spread measured
run by run.

Good: assert validate(plan, task, translation=tm, scorer=lm) == []
      assert_valid(plan, task)            # raises InvalidRecordError listing every violation
"""

from __future__ import annotations

import math
from typing import Mapping

from motionlm.errors import ConfigError, InvalidRecordError
from motionlm.lm.scoring import Scorer
from motionlm.planning.plan import Plan
from motionlm.planning.slip import contact_offsets_x_m
from motionlm.planning.task import LIMB_ORDER, Task
from motionlm.planning.translation import TranslationModel
from motionlm.segmentation.taxonomy import support_limbs, token_support

_TOL_M = 1e-6


def _limbs(token: str) -> frozenset[str]:
    return support_limbs(token_support(token))


def _available(task: Task, limb: str, x: float) -> bool:
    for w in task.windows:
        if w.limb == limb and w.start_m - _TOL_M <= x <= w.end_m + _TOL_M:
            return True
    if limb in ("LF", "RF") and not any(w.limb == limb for w in task.windows):
        return x >= -_TOL_M  # feet: the floor everywhere along the walk
    return False


def validate(plan: Plan, task: Task, *, translation: TranslationModel | None = None,
             scorer: Scorer | None = None, tol: float = 1e-6, representatives: Mapping[str, object] | None = None,
             skeletons: Mapping[str, object] | None = None) -> list[str]:
    """Every violation of constraints 1-4 and every inconsistent number in ``plan`` (empty: valid).

    For a task with ``max_slip_m``, also every hold whose poses put its contact further apart
    than that (needs the catalogue's ``representatives`` and ``skeletons``: ConfigError without
    the representatives, the constraint cannot be checked)."""
    if task.max_slip_m is not None and representatives is None:
        raise ConfigError(f"validate: task {task.name or '(unnamed)'} sets max_slip_m={task.max_slip_m}; pass "
                          "representatives=catalogue.representatives_ (and skeletons=catalogue.skeletons_) to check it")
    errs: list[str] = []
    toks = list(plan.tokens)
    if not toks:
        return ["the plan has no poses"]
    try:
        limbs = [_limbs(t) for t in toks]
    except Exception as exc:  # noqa: BLE001 - reported, not raised
        return [f"a pose is not a shape-pose token: {exc}"]
    # constraint 4
    if toks[0] != task.start_token:
        errs.append(f"w_1 is {toks[0]}, the task starts in {task.start_token}")
    if toks[-1] != task.end_token:
        errs.append(f"w_n is {toks[-1]}, the task ends in {task.end_token}")
    # positions
    scale = 1.0
    if translation is not None:
        scale = translation.scale(task.robot_height_m)
    x = [0.0]
    for i, st in enumerate(plan.steps):
        if (st.origin, st.destination) != (toks[i], toks[i + 1]):
            errs.append(f"step {i + 1} is {st.origin}->{st.destination}, the poses are {toks[i]}->{toks[i + 1]}")
        t = st.translation_m
        if translation is not None:
            known = translation.translation_m(toks[i], toks[i + 1])
            if known is None:
                errs.append(f"step {i + 1}: transition {toks[i]}->{toks[i + 1]} is unknown to the translation model")
            elif abs(known * scale - t) > tol:
                errs.append(f"step {i + 1}: translation {t:.6f} m, the model says {known * scale:.6f} m")
        if t < 0:
            errs.append(f"step {i + 1}: negative translation {t} m")
        x.append(x[-1] + t)
        if abs(x[-1] - st.distance_m) > tol:
            errs.append(f"step {i + 1}: distance {st.distance_m:.6f} m, the translations sum to {x[-1]:.6f} m")
    # constraint 1
    if x[-1] < task.distance_m - tol:
        errs.append(f"the plan covers {x[-1]:.4f} m of the {task.distance_m} m walk")
    # constraint 2 and the penalties
    pen_total = 0.0
    for j, (tok, lim, xj) in enumerate(zip(toks, limbs, x)):
        for limb in sorted(lim):
            if not _available(task, limb, xj):
                errs.append(f"pose {j + 1} ({tok}) at {xj:.4f} m uses {limb}, not available there")
        unused = [limb for limb in LIMB_ORDER if limb not in lim and _available(task, limb, xj)]
        pen = task.penalty_per_unused_contact * len(unused)
        pen_total += pen
        recorded = plan.start_penalty if j == 0 else plan.steps[j - 1].penalty
        if abs(recorded - pen) > tol:
            errs.append(f"pose {j + 1} ({tok}) at {xj:.4f} m: penalty {recorded}, expected {pen} (unused {unused})")
    # constraint 3: each run of consecutive poses using a limb
    for limb in LIMB_ORDER:
        run_start = None
        for j, lim in enumerate(limbs + [frozenset()]):
            if limb in lim:
                if run_start is None:
                    run_start = j
            elif run_start is not None:
                covered = x[j - 1] - x[run_start]
                if covered > task.max_hold_m[limb] + tol:
                    errs.append(f"{limb} holds one contact from pose {run_start + 1} to {j} over {covered:.4f} m, "
                                f"the limit is {task.max_hold_m[limb]} m")
                run_start = None
    if task.max_slip_m is not None:
        errs += _slip_violations(toks, limbs, x, task.max_slip_m, contact_offsets_x_m(
            representatives, skeletons, scale if translation is not None else plan.translation_scale), tol)
    if abs(plan.penalty - pen_total) > tol:
        errs.append(f"plan penalty {plan.penalty}, the poses add up to {pen_total}")
    # model probabilities
    if scorer is not None:
        vocab = scorer.vocab
        state = scorer.initial_state()
        lps = []
        for tok in toks:
            if tok not in vocab:
                errs.append(f"pose {tok} is not in the model's vocabulary")
                break
            tid = vocab.id(tok)
            lps.append(float(scorer.logprobs([state])[0, tid]))
            state = scorer.advance(state, tid)
        else:
            if abs(lps[0] - plan.start_log10_prob) > tol:
                errs.append(f"log10 P({toks[0]} | <s>) is {lps[0]:.6f}, the plan says {plan.start_log10_prob:.6f}")
            for i, st in enumerate(plan.steps):
                if not math.isfinite(lps[i + 1]) or abs(lps[i + 1] - st.log10_prob) > tol:
                    errs.append(f"step {i + 1}: log10 prob {st.log10_prob:.6f}, the model says {lps[i + 1]:.6f}")
    return errs


def _slip_violations(toks: list[str], limbs: list[frozenset[str]], x: list[float], max_slip_m: float,
                     offsets: Mapping, tol: float) -> list[str]:
    """Each run of consecutive poses using a limb whose contact's world x (position + the limb's
    forward offset from the CoM in the pose) spreads over more than ``max_slip_m``."""
    missing = sorted({t for t in toks if t not in offsets})
    if missing:
        return [f"max_slip_m cannot be checked: the representatives have no entry for {missing}"]
    errs = []
    for i, limb in enumerate(LIMB_ORDER):
        run: list[float] = []
        for j, lim in enumerate(limbs + [frozenset()]):
            if limb in lim:
                run.append(x[j] + float(offsets[toks[j]][i]))
            elif run:
                slip = max(run) - min(run)
                if slip > max_slip_m + tol:
                    errs.append(f"{limb} holds one contact from pose {j - len(run) + 1} to {j} whose poses put it "
                                f"{slip:.4f} m apart along the walk (slip), the limit is max_slip_m={max_slip_m} m")
                run = []
    return errs


def assert_valid(plan: Plan, task: Task, **kwargs) -> None:
    """Raise InvalidRecordError listing every violation :func:`validate` finds."""
    errs = validate(plan, task, **kwargs)
    if errs:
        raise InvalidRecordError(f"plan for task {task.name or '(unnamed)'} is invalid:\n  " + "\n  ".join(errs))
