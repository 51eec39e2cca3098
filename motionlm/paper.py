"""The paper's published numbers and task presets, in one place: Mandery, Borràs, Jöchner,
Asfour, "Using Language Models to Generate Whole-Body Multi-Contact Motions" (IROS 2016).

Pure data (no imports from the stages): the Table I, II and III values our reports put beside
ours, the search figures of Section V, and the three planning tasks. The apps' ``task=paper_task<k>``
(stored in Hydra's ConfigStore by :mod:`motionlm.pipeline.schema`) and
:func:`motionlm.planning.task.paper_task` both read :data:`PAPER_TASKS`.
"""

from __future__ import annotations

#: Table I: support pose -> (occurrences, number of shape poses), KIT whole-body database.
PAPER_TABLE1: dict[str, tuple[int, int]] = {
    "RF": (275, 16), "LF": (384, 15), "LFRF": (662, 14),
    "LFLH": (170, 6), "LFRH": (130, 6), "RFLH": (123, 7), "RFRH": (191, 9),
    "LFRFLH": (244, 6), "LFRFRH": (247, 8),
    "LFLHRH": (111, 8), "RFLHRH": (89, 8), "LFRFLHRH": (187, 8),
}
#: Table I's totals and Section IV's transition counts.
PAPER_TOTALS = {"occurrences": 2813, "shape_poses": 111, "transitions": 442, "transitions_ge10": 74}

#: Table II: (order, smoothing) -> 5-fold CV perplexity (best: the 5-gram Witten-Bell, 3.7493).
PAPER_TABLE2: dict[tuple[int, str], float] = {
    (2, "gt"): 4.7125, (2, "kn"): 4.7108, (2, "wb"): 4.4668,
    (3, "gt"): 4.1451, (3, "kn"): 4.6747, (3, "wb"): 3.9049,
    (4, "gt"): 4.1759, (4, "kn"): 5.1635, (4, "wb"): 3.7684,
    (5, "gt"): 4.2496, (5, "kn"): 5.7179, (5, "wb"): 3.7493,
    (6, "gt"): 4.3471, (6, "kn"): 6.2004, (6, "wb"): 3.7511,
}
PAPER_BEST_MODEL = {"order": 5, "smoothing": "wb", "pooled_ppl": 3.7493}

#: Section V: search iterations and distance covered by the plan of each task.
PAPER_ITERATIONS = {1: 5171, 2: 7046, 3: 14052}
PAPER_PLAN_DISTANCE_M = {1: 6.0, 2: 8.06, 3: 6.34}

#: Table III's rows that follow the 2-per-limb penalty rule: (destination pose, distance m, Pen.).
PAPER_TABLE3_PENALTIES = (("LF_1", 0.07, -2), ("LFRF_2", 0.32, 0), ("RF_4", 0.41, -2), ("LFRFRH_2", 1.00, 0),
                          ("LFRH_4", 1.11, -2), ("LF_3", 1.49, -4), ("LFRFRH_5", 2.01, 0), ("RFRH_2", 2.10, -2),
                          ("LFRH_1", 3.42, -2), ("LF_2", 5.80, -2))

_HOLDS = {"LF": 2.0, "RF": 2.0, "LH": 1.5, "RH": 1.5}

#: The paper's three tasks (Section V), as task configurations (``task=paper_task<k>``):
#: start and end at the neutral double-foot pose, 2 penalty points per available unused limb.
PAPER_TASKS: dict[int, dict] = {
    1: {"name": "paper_task1", "distance_m": 6.0,  # walk 6 m, right-hand supports from 1 m to 3 m
        "windows": [{"limb": "RH", "start_m": 1.0, "end_m": 3.0}],
        "max_hold_m": dict(_HOLDS), "start_token": "neutral", "end_token": "neutral",
        "penalty_per_unused_contact": 2.0, "robot_height_m": None},
    2: {"name": "paper_task2", "distance_m": 8.0,  # walk 8 m, right hand 1-3 m, left hand 4-6 m
        "windows": [{"limb": "RH", "start_m": 1.0, "end_m": 3.0}, {"limb": "LH", "start_m": 4.0, "end_m": 6.0}],
        "max_hold_m": dict(_HOLDS), "start_token": "neutral", "end_token": "neutral",
        "penalty_per_unused_contact": 2.0, "robot_height_m": None},
    3: {"name": "paper_task3", "distance_m": 6.0,  # walk 6 m, both hands 2-4 m
        "windows": [{"limb": "LH", "start_m": 2.0, "end_m": 4.0}, {"limb": "RH", "start_m": 2.0, "end_m": 4.0}],
        "max_hold_m": dict(_HOLDS), "start_token": "neutral", "end_token": "neutral",
        "penalty_per_unused_contact": 2.0, "robot_height_m": None},
}

__all__ = ["PAPER_TABLE1", "PAPER_TOTALS", "PAPER_TABLE2", "PAPER_BEST_MODEL", "PAPER_ITERATIONS",
           "PAPER_PLAN_DISTANCE_M", "PAPER_TABLE3_PENALTIES", "PAPER_TASKS"]
