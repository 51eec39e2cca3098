"""Multi-contact pose-sequence planning (paper Section IV) over any Scorer.

    from motionlm.planning import Task, TranslationModel, plan, validate
    tm = TranslationModel().fit(corpus)
    p = plan(paper_task(1), scorer, tm, strategy="astar")
    assert validate(p, paper_task(1), translation=tm, scorer=scorer) == []
    rest = replan(PlanState.from_plan_prefix(p, 5), Problem(paper_task(1), scorer, tm))   # from pose 6 on
"""

from motionlm.planning.plan import Plan, PlanStep, SearchStats
from motionlm.planning.replan import PlanState, replan, replan_bound, splice
from motionlm.planning.search import Heuristic, Problem, astar, beam, best_first, build_heuristic, plan
from motionlm.planning.task import ContactWindow, Task, long_walk_task, paper_task
from motionlm.planning.translation import TranslationModel
from motionlm.planning.validate import assert_valid, validate

__all__ = ["ContactWindow", "Heuristic", "Plan", "PlanState", "PlanStep", "Problem", "SearchStats", "Task",
           "TranslationModel", "assert_valid", "astar", "beam", "best_first", "build_heuristic", "long_walk_task",
           "paper_task", "plan", "replan", "replan_bound", "splice", "validate"]
