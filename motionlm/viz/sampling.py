"""The sampling figure: support-pose shares and sentence lengths of sampled vs real sentences."""

from __future__ import annotations

from pathlib import Path
from typing import Mapping


def sampling_figure(reference: Mapping, models: Mapping[str, Mapping], path: str | Path, *,
                    reference_label: str = "held-out corpus") -> Path:
    """Two panels: the share of each support pose (bars, reference first) and the distribution of
    sentence lengths (step histograms), for the reference sentences and each model's samples.
    ``reference`` and each value of ``models``: ``motionlm.study.sampling.distributions``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    series = {reference_label: reference, **dict(models)}
    fams = sorted(reference["families"], key=lambda f: -reference["families"][f])
    fams += sorted({f for d in models.values() for f in d["families"]} - set(fams))
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 3.8), gridspec_kw={"width_ratios": [1.6, 1]})
    width = 0.8 / len(series)
    x = np.arange(len(fams))
    colors = ["0.35"] + [plt.cm.tab10(i) for i in range(len(models))]
    for k, (label, d) in enumerate(series.items()):
        ax1.bar(x + (k - (len(series) - 1) / 2) * width, [d["families"].get(f, 0.0) for f in fams], width,
                label=label, color=colors[k])
    ax1.set_xticks(x, fams, rotation=60, ha="right", fontsize=8)
    ax1.set_ylabel("share of poses")
    ax1.set_title("support poses")
    ax1.legend(fontsize=8)
    longest = max(max(d["lengths"], default=1) for d in series.values())
    bins = np.arange(0, longest + 2, max(1, (longest + 1) // 30))
    for k, (label, d) in enumerate(series.items()):
        ax2.hist(d["lengths"], bins=bins, density=True, histtype="step", lw=2 if k == 0 else 1.3, label=label,
                 color=colors[k])
    ax2.set_xlabel("poses per sentence")
    ax2.set_ylabel("density")
    ax2.set_title("sentence lengths")
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


__all__ = ["sampling_figure"]
