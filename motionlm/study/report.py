"""The Markdown report of experiments/reproduce.py: sections of text, tables and figures.

Figures are referenced by paths relative to the report, so the run directory can be moved or
zipped as a whole.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from motionlm._io import atomic_write_text
from motionlm.segmentation.taxonomy import PAPER_TABLE1, PAPER_TOTALS


@dataclass
class Report:
    """An append-only Markdown document written to ``path`` by :meth:`write`."""

    path: Path
    title: str
    blocks: list[str] = field(default_factory=list)

    def heading(self, text: str, level: int = 2) -> "Report":
        self.blocks.append(f"{'#' * level} {text}\n")
        return self

    def text(self, markdown: str) -> "Report":
        self.blocks.append(markdown.rstrip() + "\n")
        return self

    def figure(self, image: str | Path, caption: str) -> "Report":
        rel = os.path.relpath(Path(image), Path(self.path).parent)
        self.blocks.append(f"![{caption}]({rel})\n\n*{caption}*\n")
        return self

    def missing(self, what: str, reason: str) -> "Report":
        self.blocks.append(f"> **Not produced: {what}.** {reason}\n")
        return self

    def render(self) -> str:
        return f"# {self.title}\n\n" + "\n".join(self.blocks)

    def write(self) -> Path:
        return atomic_write_text(self.path, self.render())


def table1_markdown(stats: pd.DataFrame) -> str:
    """Table I (``PoseCorpus.stats()``) with the paper's occurrences and shape-pose counts beside ours."""
    lines = ["| Group | Support pose | Occurrences | (paper) | Shape poses | (paper) |",
             "|---|---|---:|---:|---:|---:|"]
    for _, r in stats.iterrows():
        if r["group"] == "Total":
            continue
        paper = PAPER_TABLE1.get(r["support_pose"])
        p_occ, p_sh = (str(paper[0]), str(paper[1])) if paper else ("–", "–")
        lines.append(f"| {r['group']} | {r['support_pose']} | {int(r['occurrences'])} | {p_occ} | "
                     f"{int(r['shape_poses'])} | {p_sh} |")
    total = stats[stats["group"] == "Total"].iloc[0]
    lines.append(f"| **Total** | | **{int(total['occurrences'])}** | {PAPER_TOTALS['occurrences']} | "
                 f"**{int(total['shape_poses'])}** | {PAPER_TOTALS['shape_poses']} |")
    attrs = stats.attrs
    lines.append("")
    lines.append(f"Motions: {attrs.get('motions', '?')}. Distinct transitions: {attrs.get('transitions', '?')} "
                 f"(paper {PAPER_TOTALS['transitions']}); used at least 10 times: "
                 f"{attrs.get('transitions_ge10', '?')} (paper {PAPER_TOTALS['transitions_ge10']}).")
    return "\n".join(lines) + "\n"


__all__ = ["Report", "table1_markdown"]
