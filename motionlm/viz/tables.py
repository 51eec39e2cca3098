"""Figures of the studies: the Table II heat map, the learning curve and a plan's contact chart
(matplotlib, Agg backend).

viz imports no study or planning module: a Table II reaches :func:`table2_heatmap` as a
:class:`Table2Like` (``motionlm.study.compare.Table2`` is one), which also names its columns.
"""

from __future__ import annotations

from pathlib import Path
from typing import Protocol, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.ticker  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402


class Table2Like(Protocol):
    """What the heat map reads of a Table II (``motionlm.study.compare.Table2``)."""

    @property
    def values(self) -> pd.DataFrame: ...  # orders x columns, the perplexities
    @property
    def status(self) -> pd.DataFrame: ...  # 'ok' | 'failed' | 'missing' per cell
    @property
    def best(self) -> tuple[int, str] | None: ...
    @property
    def column_labels(self) -> Sequence[str]: ...  # the columns' readable names, in order
    @property
    def best_significant(self) -> bool | None: ...  # the best cell's lead over the runner-up (None: not tested)


def table2_heatmap(table: Table2Like, path: str | Path, *, title: str = "cross-validated perplexity (pooled over folds)") -> Path:
    """Orders x smoothing heat map of ``table.values``; failed cells hatched and labelled 'failed'.
    The best (lowest) cell is bold and framed in red, as the tables bold it, unless
    ``table.best_significant`` is False (its lead over the runner-up is not significant): then it
    is only outlined dashed and the title says so. Returns the PNG path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    vals = table.values.to_numpy(dtype=float)
    n_rows, n_cols = vals.shape
    fig, ax = plt.subplots(figsize=(1.6 + 1.5 * n_cols, 1.2 + 0.55 * n_rows), dpi=110)
    masked = np.ma.masked_invalid(vals)
    im = ax.imshow(masked, cmap="viridis_r", aspect="auto")
    ax.set_facecolor("#dddddd")
    best = table.best
    lead = getattr(table, "best_significant", None) is not False  # as the tables: bold unless shown not significant
    if best is not None and not lead:
        title += "\n(dashed: the lowest, its lead not significant)"
    for i, order in enumerate(table.values.index):
        for j, col in enumerate(table.values.columns):
            st = table.status.loc[order, col]
            if st == "ok":
                v = vals[i, j]
                norm = (v - np.nanmin(vals)) / (np.nanmax(vals) - np.nanmin(vals) + 1e-12)
                ax.text(j, i, f"{v:.3f}", ha="center", va="center", fontsize=9,
                        color="white" if norm > 0.5 else "black",
                        fontweight="bold" if (order, col) == best and lead else "normal")
            else:
                ax.add_patch(plt.Rectangle((j - 0.5, i - 0.5), 1, 1, fill=False, hatch="//", edgecolor="#888888", lw=0))
                ax.text(j, i, st, ha="center", va="center", fontsize=8, color="#aa0000" if st == "failed" else "#555555")
            if (order, col) == best:
                ax.add_patch(plt.Rectangle((j - 0.5, i - 0.5), 1, 1, fill=False, edgecolor="red" if lead else "#333333",
                                           lw=2, ls="-" if lead else "--"))
    ax.set_xticks(range(n_cols), list(table.column_labels), rotation=20, ha="right", fontsize=8)
    ax.set_yticks(range(n_rows), [str(o) for o in table.values.index])
    ax.set_ylabel("order n")
    ax.set_title(title, fontsize=10)
    fig.colorbar(im, ax=ax, label="perplexity")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def learning_curve_figure(df: pd.DataFrame, path: str | Path, *, value: str = "pooled_ppl",
                          title: str = "Perplexity against corpus size") -> Path:
    """One line per model over ``df``'s ``n_motions`` (log x), error bars = the sd over seeds for a
    model trained with several seeds (``seed_sd``, ``seeds``), else the sd over folds; the legend
    says which.

    df: rows of ``motionlm.study.learning_curve`` (columns n_motions, model, pooled_ppl, std_ppl, status).
    Failed points are drawn as red crosses on the x axis.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=(6.4, 4.2), dpi=110)
    for model, g in df.groupby("model", sort=False):
        g = g.sort_values("n_motions")
        ok = g[g["status"] == "ok"]
        seeded = "seed_sd" in ok and int(ok.get("seeds", pd.Series([1])).max()) > 1
        yerr = ok["seed_sd" if seeded else "std_ppl"].to_numpy(dtype=float)
        yerr = np.where(np.isfinite(yerr), yerr, 0.0)
        how = f"± sd over {int(ok['seeds'].max())} seeds" if seeded else "± sd over folds"
        ax.errorbar(ok["n_motions"], ok[value], yerr=yerr, marker="o", capsize=3, label=f"{model} ({how})")
        bad = g[g["status"] != "ok"]
        if len(bad):
            ax.scatter(bad["n_motions"], [ax.get_ylim()[0]] * len(bad), marker="x", color="red")
    ax.set_xscale("log")
    sizes = sorted(df["n_motions"].unique())
    ax.set_xticks(sizes, [str(s) for s in sizes])
    ax.xaxis.set_minor_locator(matplotlib.ticker.NullLocator())
    ax.set_xlabel("motions in the corpus")
    ax.set_ylabel("CV perplexity (pooled over folds)" if value == "pooled_ppl" else value)
    ax.set_title(title, fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def plan_strip(plan, task, path: str | Path, *, title: str | None = None) -> Path:
    """A Fig. 5-style contact chart of a plan: one row per limb (LF, RF, LH, RH), a bar where the
    limb is in support, the task's hand-contact windows shaded, pose names along the walk.

    plan: a ``motionlm.planning.plan.Plan`` (``tokens``, ``positions_m()``); task: its Task
    (``windows`` with ``limb``, ``start_m``, ``end_m``; ``distance_m``).
    """
    from motionlm.motion.record import LIMBS as limbs
    from motionlm.segmentation.taxonomy import support_limbs, token_support

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    xs = list(plan.positions_m())
    distance = max(float(task.distance_m), xs[-1] if xs else 0.0)
    fig, (ax, ax_names) = plt.subplots(2, 1, figsize=(10, 3.4), dpi=110, sharex=True,
                                       gridspec_kw={"height_ratios": [2, 1.3]})
    for w in getattr(task, "windows", ()):
        row = limbs.index(w.limb)
        ax.axvspan(w.start_m, w.end_m, ymin=(3 - row) / 4 + 0.02, ymax=(4 - row) / 4 - 0.02,
                   color="#cfe8ff", zorder=0)
    for i, token in enumerate(plan.tokens):
        x0 = xs[i]
        x1 = xs[i + 1] if i + 1 < len(xs) else x0 + 0.05
        in_contact = support_limbs(token_support(token))
        for row, limb in enumerate(limbs):
            if limb in in_contact:
                ax.broken_barh([(x0, max(x1 - x0, 0.02))], (3 - row + 0.15, 0.7), color="#d62728", zorder=2)
    ax.set_yticks([3.5, 2.5, 1.5, 0.5], list(limbs))
    ax.set_ylim(0, 4)
    ax.set_title(title or f"{getattr(plan, 'task_name', '') or getattr(task, 'name', 'plan')}: "
                 f"{len(plan.tokens)} poses, {xs[-1]:.2f} m (red: support, blue: allowed hand contact)", fontsize=9)
    for i, token in enumerate(plan.tokens):
        ax_names.text(xs[i], 0.95 - 0.3 * (i % 3), token, rotation=60, fontsize=6, ha="left", va="top")
    ax_names.set_ylim(-0.6, 1)
    ax_names.set_yticks([])
    ax_names.set_xlim(-0.1, distance + 0.3)
    ax_names.set_xlabel("distance along the walk (m)")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


__all__ = ["table2_heatmap", "learning_curve_figure", "plan_strip"]
