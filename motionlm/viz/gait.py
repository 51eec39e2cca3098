"""The gait figure: per-task gait figures of a corpus against the literature and acceptance bounds."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib.patches import Patch, Rectangle  # noqa: E402

from motionlm.motion.gait import ACCEPTANCE_BOUNDS, LITERATURE, MIN_HOLD_S, PLAIN_WALK_TASK  # noqa: E402


def _lit(figure: str, condition: str = "level") -> tuple[float | None, float | None]:
    for r in LITERATURE:
        if r.figure == figure and r.condition == condition:
            return r.low, r.high
    return None, None


def _strip(ax, df: pd.DataFrame, col: str, tasks: list[str], colours: dict[str, object], *, marker: str = "o",
           offset: float = 0.0, label: str | None = None) -> None:
    """One column of points per task (jittered), with the task median as a black bar."""
    rng = np.random.default_rng(0)
    for i, task in enumerate(tasks):
        v = pd.to_numeric(df.loc[df["task"] == task, col], errors="coerce").to_numpy(dtype=float)
        v = v[np.isfinite(v)]
        if not v.size:
            continue
        x = i + offset + rng.uniform(-0.12, 0.12, v.size)
        ax.scatter(x, v, s=16, color=colours[task], marker=marker, alpha=0.75, edgecolor="none",
                   label=label if i == 0 else None)
        ax.plot([i + offset - 0.22, i + offset + 0.22], [np.median(v)] * 2, color="black", lw=1.5)
    ax.set_xticks(range(len(tasks)))
    ax.set_xticklabels(tasks, rotation=30, ha="right", fontsize=7)
    ax.set_xlim(-0.6, len(tasks) - 0.4)


def _band(ax, lo, hi, *, colour: str, label: str, axis: str = "y", hatch: str | None = None) -> None:
    if lo is None and hi is None:
        return
    span = ax.axhspan if axis == "y" else ax.axvspan
    if lo is not None and hi is not None and lo == hi:
        (ax.axhline if axis == "y" else ax.axvline)(lo, color=colour, lw=1.2, ls="--", label=label)
        return
    lo_ = lo if lo is not None else (ax.get_ylim()[0] if axis == "y" else ax.get_xlim()[0])
    hi_ = hi if hi is not None else (ax.get_ylim()[1] if axis == "y" else ax.get_xlim()[1])
    span(lo_, hi_, color=colour, alpha=0.18 if hatch is None else 0.0, hatch=hatch, ec=colour if hatch else None,
         lw=0.0, label=label, zorder=0)


def _hist_with_bounds(ax, values: np.ndarray, bins, xlabel: str) -> None:
    if values.size:
        ax.hist(values, bins=bins, color="tab:blue", alpha=0.8)
    else:
        ax.text(0.5, 0.5, "no holds", transform=ax.transAxes, ha="center", va="center", color="gray")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("holds")


def plot_gait(per_motion_df: pd.DataFrame, holds_df: pd.DataFrame | None, path: str | Path, *,
              reference_df: pd.DataFrame | None = None, title: str | None = None) -> Path:
    """2 x 4 panels of a corpus's gait figures (one colour per task) and write the PNG to ``path``:

    step length vs cadence with the level-walking literature box (filled) and the plain-walk
    acceptance box (dashed); double support per task; CoM bob per task; CoM forward-speed swing
    per task (floor trials filled, beam trials hollow) with the 0.45 bound; travel per hold with
    the literature range and the acceptance median/95th-percentile bounds (median and 95th
    percentile marked); reach at grasp and at release over arm length with the 1.0 line; bone-
    length variation (worst bone, %) per task with the 2 % line; step-width SD per task with the
    5 mm bound. Shaded: literature (gait-facts.md); dashed/red: acceptance bounds (the plain-walk
    ones drawn over the ``walk`` column only). ``reference_df`` (real walks measured the same way)
    adds one black column per walk, labelled ``real: <motion_id>``. Returns the path.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    df = per_motion_df.copy()
    df["task"] = df["task"].fillna("?").astype(str)
    n_corpus = len(df)
    tasks = list(dict.fromkeys(df["task"]))
    cmap = plt.get_cmap("tab10")
    colours = {t: cmap(i % 10) for i, t in enumerate(tasks)}
    if reference_df is not None and not reference_df.empty:
        ref = reference_df.copy()
        ref["task"] = [f"real: {m}" for m in ref["motion_id"]]
        for t in ref["task"]:
            colours[t] = "black"
        tasks += list(ref["task"])
        df = pd.concat([df, ref], ignore_index=True)
    walk_x = tasks.index(PLAIN_WALK_TASK) if PLAIN_WALK_TASK in tasks else None

    def walk_bound(ax, y, label=None, ls="--"):
        """An acceptance bound of plain walking, drawn over the walk column only."""
        if walk_x is not None:
            ax.hlines(y, walk_x - 0.45, walk_x + 0.45, color="tab:red", ls=ls, lw=1.5, label=label)
    hd = holds_df if holds_df is not None else pd.DataFrame(columns=["travel_m", "reach_grasp", "reach_release"])
    B = ACCEPTANCE_BOUNDS

    fig, axes = plt.subplots(2, 4, figsize=(19, 9.5), dpi=100)
    # (a) step length vs cadence
    ax = axes[0, 0]
    (slo, shi), (clo, chi) = _lit("step_length_m"), _lit("cadence_steps_per_min")
    ax.add_patch(Rectangle((clo, slo), chi - clo, shi - slo, color="tab:green", alpha=0.18, label="literature, level"))
    (alo, ahi), (blo, bhi) = B["walk_cadence_steps_per_min"], B["walk_step_length_m"]
    ax.add_patch(Rectangle((alo, blo), ahi - alo, bhi - blo, fill=False, ls="--", ec="tab:red", lw=1.2,
                           label="acceptance, plain walk"))
    for task in tasks:
        sub = df[df["task"] == task]
        real = task.startswith("real: ")
        ax.scatter(sub["cadence_steps_per_min"], sub["step_length_m"], s=90 if real else 18, color=colours[task],
                   marker="*" if real else "o", label=task, alpha=0.9 if real else 0.8)
        if real:
            ax.annotate(task[6:], (float(sub["cadence_steps_per_min"].iloc[0]), float(sub["step_length_m"].iloc[0])),
                        textcoords="offset points", xytext=(5, 4), fontsize=7)
    ax.set_xlabel("cadence (steps/min)")
    ax.set_ylabel("step length (m)")
    ax.set_title("step length vs cadence")
    ax.legend(fontsize=6, loc="lower right")
    def walk_panel(ax, col: str, literature: str, bound: str, unit: str, ylabel: str, title: str) -> None:
        """Per-task strip of ``col`` with its literature band and the plain-walk acceptance bounds."""
        _strip(ax, df, col, tasks, colours)
        _band(ax, *_lit(col), colour="tab:green", label=literature)
        lo, hi = B[bound]
        walk_bound(ax, lo)
        walk_bound(ax, hi, label=f"acceptance, plain walk {lo}–{hi}{unit}")
        ax.set_ylim(bottom=0)
        ax.set_ylabel(ylabel)
        ax.set_title(title)
        ax.legend(fontsize=6)

    # (b) double support, (c) CoM bob
    walk_panel(axes[0, 1], "double_support_frac", "literature ≈0.2 (level)", "walk_double_support_frac", "",
               "share of the walking part", "double support")
    walk_panel(axes[0, 2], "com_bob_m", "literature 0.04–0.05 m (level)", "walk_com_bob_m", " m",
               "CoM max - min height per step (m)", "CoM bob")
    # (d) CoM speed swing
    ax = axes[0, 3]
    floor_df = df[~df["beam"].astype(bool)]
    beam_df = df[df["beam"].astype(bool)]
    _strip(ax, floor_df.assign(v=floor_df["com_speed_swing"]), "v", tasks, colours, label="floor trial")
    if not beam_df.empty:
        rng = np.random.default_rng(1)
        for i, task in enumerate(tasks):
            v = beam_df.loc[beam_df["task"] == task, "com_speed_swing"].to_numpy(dtype=float)
            if v.size:
                ax.scatter(i + rng.uniform(-0.12, 0.12, v.size), v, s=18, facecolor="none", edgecolor=colours[task],
                           label="beam trial (no bound)" if not ax.get_legend_handles_labels()[1].count("beam trial (no bound)") else None)
                ax.plot([i - 0.22, i + 0.22], [np.median(v)] * 2, color="black", lw=1.5)
    ax.axhline(B["com_speed_swing_floor"][1], color="tab:red", ls="--", lw=1, label="acceptance ≤ 0.45 (floor)")
    ax.set_ylabel("(max - min) / mean forward CoM speed per step")
    ax.set_title("CoM forward-speed swing")
    ax.set_ylim(bottom=0)
    ax.legend(fontsize=6)
    # (e) travel per hold
    ax = axes[1, 0]
    travel = pd.to_numeric(hd.get("travel_m", pd.Series(dtype=float)), errors="coerce").dropna().to_numpy()
    top = max(1.6, float(travel.max()) * 1.05) if travel.size else 1.6
    _hist_with_bounds(ax, travel, np.linspace(0, top, 33), "horizontal CoM travel during a hold (m)")
    _band(ax, *_lit("hold_travel_m_median", "supported"), colour="tab:green", label="literature 0.1–0.7 m", axis="x")
    lo, hi = B["hold_travel_median_m"]
    ax.axvline(lo, color="tab:red", ls="--", lw=1)
    ax.axvline(hi, color="tab:red", ls="--", lw=1, label=f"acceptance median {lo}–{hi} m")
    ax.axvline(B["hold_travel_p95_m"][1], color="tab:red", ls=":", lw=1.5, label="acceptance 95th pct ≤ 1.2 m")
    if travel.size:
        ax.axvline(np.median(travel), color="black", lw=1.5, label=f"median {np.median(travel):.2f} m")
        ax.axvline(np.percentile(travel, 95), color="black", ls=":", lw=1.5,
                   label=f"95th pct {np.percentile(travel, 95):.2f} m")
    ax.set_title(f"body travel per hold ({travel.size} holds ≥ {MIN_HOLD_S:g} s)")
    ax.legend(fontsize=6)
    # (f) reach at grasp / release
    ax = axes[1, 1]
    g = pd.to_numeric(hd.get("reach_grasp", pd.Series(dtype=float)), errors="coerce").dropna().to_numpy()
    r = pd.to_numeric(hd.get("reach_release", pd.Series(dtype=float)), errors="coerce").dropna().to_numpy()
    allv = np.concatenate([g, r])
    bins = np.linspace(min(0.4, allv.min()) if allv.size else 0.4, max(1.2, allv.max() * 1.02) if allv.size else 1.2, 33)
    if allv.size:
        ax.hist(g, bins=bins, alpha=0.6, color="tab:blue", label=f"grasp ({np.mean(g > 1.0):.0%} > 1)")
        ax.hist(r, bins=bins, alpha=0.6, color="tab:orange", label=f"release ({np.mean(r > 1.0):.0%} > 1)")
    else:
        ax.text(0.5, 0.5, "no holds", transform=ax.transAxes, ha="center", va="center", color="gray")
    ax.axvline(1.0, color="tab:red", lw=1.5, label="arm length")
    ax.set_xlabel("shoulder-hand distance / arm length")
    ax.set_ylabel("holds")
    ax.set_title("reach at grasp and release")
    ax.legend(fontsize=6)
    # (g) bone variation
    ax = axes[1, 2]
    _strip(ax, df.assign(pct=100 * df["bone_var_frac_max"]), "pct", tasks, colours)
    ax.axhline(100 * B["bone_var_frac"][1], color="tab:red", ls="--", lw=1, label="acceptance 2 % (or 3 mm)")
    ax.set_ylabel("worst bone (max - min) / median (%)")
    ax.set_yscale("symlog", linthresh=1.0)
    pct = 100 * pd.to_numeric(df["bone_var_frac_max"], errors="coerce").to_numpy(dtype=float)
    top = float(np.nanmax(pct)) if np.any(np.isfinite(pct)) else 1.0
    ax.set_ylim(0, max(5.0, 2.0 * top))
    ax.set_title("bone-length variation")
    ax.legend(fontsize=6)
    # (h) step width SD
    ax = axes[1, 3]
    _strip(ax, df.assign(mm=1000 * df["step_width_sd_m"]), "mm", tasks, colours)
    walk_bound(ax, 1000 * B["walk_step_width_sd_m"][0], label="acceptance ≥ 5 mm (plain walk)")
    ax.set_ylabel("step-width SD within a trial (mm)")
    ax.set_ylim(bottom=0)
    ax.set_title("step-width variability")
    ax.legend(fontsize=6)

    handles = [Patch(color="tab:green", alpha=0.3, label="literature (gait-facts.md)"),
               Patch(fill=False, ec="tab:red", ls="--", label="acceptance bound"),
               Patch(color="black", label="black bar: task median")]
    fig.legend(handles=handles, loc="upper right", fontsize=8, ncol=3)
    fig.suptitle(title or f"gait figures: {n_corpus} motions", fontsize=12, x=0.02, ha="left")
    fig.tight_layout(rect=(0, 0, 1, 0.96))
    fig.savefig(path)
    plt.close(fig)
    return path


__all__ = ["plot_gait"]
