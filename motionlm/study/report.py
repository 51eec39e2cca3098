"""The Markdown report of experiments/reproduce.py: sections of text, tables and figures.

Figures are referenced by paths relative to the report, so the run directory can be moved or
zipped as a whole.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

from motionlm._io import atomic_write_text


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


__all__ = ["Report"]
