"""Compare runs: scan run directories (n-gram sweeps and neural runs alike) by their metrics.json.

``scan_runs`` reads every ``metrics.json`` below the given folders into one pandas DataFrame (one
row per job; failed jobs keep ``status == 'failed'`` and SRILM's reason in ``error``).
``table2`` lays the n-gram rows out as the paper's Table II (orders x smoothing), with the pooled
perplexity over all folds (the paper's "combined perplexities from all five rounds"), the spread
over folds (standard deviation of the per-fold ppl), the best value in bold and failed
configurations written ``failed`` rather than as a number. ``model_table`` is the
neural-vs-n-gram comparison.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable, Mapping, Sequence

import pandas as pd

from motionlm._io import atomic_write_text, json_float
from motionlm.errors import ConfigError
from motionlm.study.jobs import METRICS_FILE, flatten
from motionlm.paper import PAPER_TABLE2  # the paper's numbers (motionlm/paper.py)

MODEL_KINDS = ("ngram", "lstm", "transformer", "mixture")

SMOOTHING_NAMES = {"gt": "Good-Turing", "kn": "Kneser-Ney", "wb": "Witten-Bell", "ukn": "orig. Kneser-Ney",
                   "cdiscount": "absolute discounting", "addsmooth": "additive smoothing"}
_SMOOTHING_ORDER = ("gt", "kn", "wb", "ukn", "cdiscount", "addsmooth")
#: smoothings with a constant of their own (model.<name>): the D of -cdiscount, the delta of -addsmooth
_CONSTANT = {"cdiscount": "D", "addsmooth": "δ"}

#: model settings that do not change the trained model (ignored when telling runs apart)
_NON_SEMANTIC = ("progress", "num_threads", "resume", "checkpoint", "from_run")

RUN_COLUMNS = [
    "run_dir", "kind", "label", "model_key", "status", "error", "order", "smoothing", "interpolate", "cutoffs",
    "constant", "pooled_ppl", "pooled_ppl1", "mean_ppl", "std_ppl", "mean_ppl1", "folds_ok", "n_folds", "oovs",
    "corpus_motions", "corpus_sha256", "mtime",
]


def _get(cfg: Mapping, *names: str, default=None):
    for n in names:
        if n in cfg:
            return cfg[n]
    return default


def column_label(smoothing: str, interpolate: bool = False, cutoffs: object = "default", constant: object = None) -> str:
    """Table II column: 'wb', 'wb+int', 'wb/nocut', 'wb+int/nocut'; a smoothing with a constant
    names it: 'cdiscount(0.5)', 'addsmooth(1)+int'."""
    label = str(smoothing)
    if str(smoothing) in _CONSTANT and constant is not None and constant == constant:
        label += f"({float(constant):g})"
    label += "+int" if interpolate else ""
    if str(cutoffs) not in ("default", "None", "null") and cutoffs is not None:
        label += "/nocut" if str(cutoffs) == "none" else f"/cut{cutoffs}"
    return label


def run_label(row: Mapping) -> str:
    if row.get("kind") == "mixture" and row.get("components"):
        return f"mixture ({' + '.join(row['components'])})"
    if row.get("kind") == "ngram":
        return f"{int(row['order'])}-gram {column_label(row['smoothing'], bool(row['interpolate']), row['cutoffs'], row.get('constant'))}"
    return str(row.get("kind"))


def _component_labels(cfg: Mapping) -> list[str]:
    """'4-gram wb', 'lstm' ... of a mixture's flattened model.components.<name>.* configuration."""
    names = list(dict.fromkeys(k.split(".")[2] for k in cfg if k.startswith("model.components.") and k.count(".") >= 3))
    out = []
    for n in names:
        sub = {k.split(".", 3)[3]: v for k, v in cfg.items() if k.startswith(f"model.components.{n}.")}
        if sub.get("kind") == "ngram" and sub.get("order") is not None:
            out.append(f"{int(sub['order'])}-gram " + column_label(sub.get("smoothing"), bool(sub.get("interpolate")),
                                                                 sub.get("cutoffs", "default"),
                                                                 sub.get(str(sub.get("smoothing")))))
        else:
            out.append(str(sub.get("kind", n)))
    # metrics.json sorts its keys, so the configured order is lost: name the n-grams first
    return sorted(out, key=lambda label: "-gram " not in label)


def read_metrics_row(path: Path) -> dict | None:
    """One DataFrame row from a metrics.json; None for files that are not model CV results."""
    try:
        m = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ConfigError(f"{path}: unreadable metrics.json ({exc}); remove it or rerun its job") from exc
    if not isinstance(m, dict) or m.get("kind") not in MODEL_KINDS or "folds" not in m:
        return None
    cfg = flatten(m.get("config") or {})
    pooled = m.get("pooled") or {}
    ok = m.get("status") == "ok"
    row = {
        "run_dir": str(path.parent),
        "kind": m["kind"],
        "status": m.get("status", "failed"),
        "error": m.get("error"),
        "order": _get(cfg, "model.order", "order"),
        "smoothing": _get(cfg, "model.smoothing", "smoothing"),
        "interpolate": bool(_get(cfg, "model.interpolate", "interpolate", default=False)),
        "cutoffs": str(_get(cfg, "model.cutoffs", "cutoffs", default="default")),
        "constant": None,
        "pooled_ppl": json_float(pooled.get("ppl")) if ok else math.nan,
        "pooled_ppl1": json_float(pooled.get("ppl1")) if ok else math.nan,
        "mean_ppl": json_float(m.get("mean_ppl")) if ok else math.nan,
        "std_ppl": json_float(m.get("std_ppl")) if ok else math.nan,
        "mean_ppl1": json_float(m.get("mean_ppl1")) if ok else math.nan,
        "folds_ok": int(m.get("folds_ok") or 0),
        "n_folds": int(m.get("n_folds") or 0),
        "oovs": int(pooled.get("oovs") or 0) if pooled else 0,
        "model_key": json.dumps({k: v for k, v in sorted(cfg.items()) if k.startswith("model.")
                                 and k.split(".", 1)[1] not in _NON_SEMANTIC}, default=str),
        "corpus_motions": _get(cfg, "corpus.n_motions", default=(m.get("corpus") or {}).get("motions")
                               if isinstance(m.get("corpus"), Mapping) else None),
        "corpus_sha256": _get(cfg, "corpus.sha256"),
        "mtime": path.stat().st_mtime,
    }
    if row["kind"] == "ngram":
        if row["order"] is None or row["smoothing"] is None:
            raise ConfigError(f"{path}: an n-gram metrics.json needs config model.order and model.smoothing")
        row["order"] = int(row["order"])
        sm = str(row["smoothing"])
        if sm in _CONSTANT:
            from motionlm.lm.ngram.discount import DEFAULT_ADDSMOOTH, DEFAULT_CDISCOUNT

            default = DEFAULT_CDISCOUNT if sm == "cdiscount" else DEFAULT_ADDSMOOTH
            row["constant"] = float(_get(cfg, f"model.{sm}", sm, default=default))
    if row["kind"] == "mixture":
        row["components"] = _component_labels(cfg)
    row["label"] = run_label(row)
    return row


def scan_runs(roots: Iterable[str | Path]) -> pd.DataFrame:
    """Every model CV result (metrics.json) below ``roots``, one row per job (columns RUN_COLUMNS).

    The same configuration on the same corpus found twice (two sweeps) keeps the newest file.
    """
    rows = []
    for root in roots:
        root = Path(root)
        if not root.exists():
            raise ConfigError(f"compare: run directory {root} does not exist; give folders holding sweep or training runs")
        files = [root] if root.is_file() else sorted(root.rglob(METRICS_FILE))
        for path in files:
            row = read_metrics_row(path)
            if row is not None:
                rows.append(row)
    df = pd.DataFrame(rows, columns=RUN_COLUMNS)
    if df.empty:
        return df
    df = df.sort_values("mtime", kind="stable")
    df = df.drop_duplicates(subset=["kind", "model_key", "corpus_sha256"], keep="last")
    # neural runs of one kind with different settings (a grid): tell them apart by their folder
    clash = df["kind"].ne("ngram") & df.duplicated(subset=["kind", "label"], keep=False)
    df.loc[clash, "label"] = [f"{k} ({Path(d).name})" for k, d in zip(df.loc[clash, "kind"], df.loc[clash, "run_dir"])]
    return df.sort_values(["kind", "order", "label", "run_dir"], kind="stable", na_position="last").reset_index(drop=True)


def _single_corpus(df: pd.DataFrame) -> pd.DataFrame:
    shas = df["corpus_sha256"].dropna().unique()
    if len(shas) > 1:
        sizes = df.groupby("corpus_sha256")["corpus_motions"].first().to_dict()
        listed = ", ".join(f"{s[:10]} ({sizes[s]} motions)" for s in shas)
        raise ConfigError(f"table2: runs on {len(shas)} different corpora ({listed}); compare one corpus at a time "
                          "(pass only its sweep directory, or corpus_sha256=<prefix>)")
    return df


@dataclass(frozen=True)
class Table2:
    """The paper's Table II layout: rows = orders, columns = smoothing variants.

    values: pooled ppl (NaN where failed or missing); spread: std of per-fold ppl;
    status: 'ok' | 'failed' | 'missing'; errors: (order, column) -> SRILM's reason.
    """

    values: pd.DataFrame
    spread: pd.DataFrame
    status: pd.DataFrame
    errors: Mapping[tuple[int, str], str] = field(default_factory=dict)

    @property
    def best(self) -> tuple[int, str] | None:
        v = self.values.where(self.status == "ok")
        if v.isna().all().all():
            return None
        stacked = v.stack()
        return tuple(stacked.idxmin())  # type: ignore[return-value]

    @property
    def column_labels(self) -> list[str]:
        """The columns as the tables and the heat map head them ('wb+int' -> 'Witten-Bell (interp.)')."""
        return [_pretty(c) for c in self.values.columns]

    @property
    def n_failed(self) -> int:
        return int((self.status == "failed").sum().sum())

    def cell(self, order: int, col: str, *, digits: int = 4) -> str:
        st = self.status.loc[order, col]
        if st == "failed":
            return "failed"
        if st == "missing":
            return "–"
        text = f"{self.values.loc[order, col]:.{digits}f}"
        sd = self.spread.loc[order, col]
        return text + (f" ± {sd:.2f}" if not math.isnan(sd) else "")

    def _header(self) -> list[str]:
        return ["Order"] + self.column_labels

    def to_markdown(self, *, paper: Mapping[tuple[int, str], float] | None = None) -> str:
        """Markdown table; with ``paper``, each cell also shows the paper's value as '(paper x)'."""
        best = self.best
        lines = ["| " + " | ".join(self._header()) + " |", "|" + "|".join(["---:"] * (len(self.values.columns) + 1)) + "|"]
        for order in self.values.index:
            cells = [str(order)]
            for col in self.values.columns:
                text = self.cell(order, col)
                if (order, col) == best:
                    text = f"**{text}**"
                if paper is not None and (order, col) in paper:
                    text += f" (paper {paper[(order, col)]:.4f})"
                cells.append(text)
            lines.append("| " + " | ".join(cells) + " |")
        notes = self.footnotes()
        return "\n".join(lines) + ("\n\n" + notes if notes else "") + "\n"

    def footnotes(self) -> str:
        return "\n".join(f"- failed: order {o}, {_pretty(c)}: {short_error(e)}" for (o, c), e in sorted(self.errors.items()))

    def to_latex(self) -> str:
        best = self.best
        cols = "r" * (len(self.values.columns) + 1)
        lines = [r"\begin{tabular}{" + cols + "}", r"\hline",
                 " & ".join(_latex_escape(h) for h in self._header()) + r" \\", r"\hline"]
        for order in self.values.index:
            cells = [str(order)]
            for col in self.values.columns:
                text = _latex_escape(self.cell(order, col)).replace("±", r"$\pm$")
                if (order, col) == best:
                    text = r"\textbf{" + text + "}"
                elif self.status.loc[order, col] == "failed":
                    text = r"\textit{failed}"
                cells.append(text)
            lines.append(" & ".join(cells) + r" \\")
        lines += [r"\hline", r"\end{tabular}"]
        return "\n".join(lines) + "\n"

    def to_frame(self) -> pd.DataFrame:
        """The layout as strings (CSV): numbers with 6 decimals, 'failed' for failed cells."""
        out = pd.DataFrame(index=self.values.index, columns=self.values.columns, dtype=object)
        for order in self.values.index:
            for col in self.values.columns:
                st = self.status.loc[order, col]
                out.loc[order, col] = f"{self.values.loc[order, col]:.6f}" if st == "ok" else st
        out.index.name = "order"
        return out


def short_error(error: str | None) -> str:
    """'fold 0: X; fold 1: X' -> 'X (folds 0, 1)': one line per distinct reason."""
    if not error:
        return ""
    reasons: dict[str, list[str]] = {}
    for part in str(error).split("; fold "):
        part = part.removeprefix("fold ")
        k, sep, msg = part.partition(": ")
        if not sep or not k.isdigit():
            k, msg = "", part
        reasons.setdefault(msg, []).append(k)
    return "; ".join(f"{msg} (fold{'s' if len(ks) > 1 else ''} {', '.join(k for k in ks if k)})" if any(ks) else msg
                     for msg, ks in reasons.items())


def _pretty(col: str) -> str:
    """'wb+int/nocut' -> 'Witten-Bell (interp., nocut)'; 'cdiscount(0.5)' -> 'absolute discounting (D=0.5)'."""
    base = col.split("+")[0].split("/")[0]
    const = []
    if "(" in base:
        base, value = base[:-1].split("(", 1)
        const = [f"{_CONSTANT.get(base, 'c')}={value}"]
    extras = const + (["interp."] if "+int" in col else []) + ([col.split("/", 1)[1]] if "/" in col else [])
    return SMOOTHING_NAMES.get(base, base) + (f" ({', '.join(extras)})" if extras else "")


def _latex_escape(text: str) -> str:
    return text.replace("&", r"\&").replace("%", r"\%").replace("_", r"\_").replace("#", r"\#")


def table2(df: pd.DataFrame, *, value: str = "pooled_ppl", corpus_sha256: str | None = None) -> Table2:
    """Lay the n-gram rows of ``scan_runs`` out as Table II (``value``: pooled_ppl | mean_ppl)."""
    if value not in ("pooled_ppl", "mean_ppl"):
        raise ConfigError(f"table2: value must be 'pooled_ppl' or 'mean_ppl', got {value!r}")
    ng = df[df["kind"] == "ngram"].copy()
    if corpus_sha256:
        ng = ng[ng["corpus_sha256"].fillna("").str.startswith(corpus_sha256)]
    if ng.empty:
        raise ConfigError("table2: no n-gram runs found; run experiments/sweep.py first (or check the folders given)")
    ng = _single_corpus(ng)
    ng["column"] = [column_label(s, i, c, k) for s, i, c, k in zip(ng["smoothing"], ng["interpolate"], ng["cutoffs"], ng["constant"])]
    orders = sorted(int(o) for o in ng["order"].unique())
    cols = sorted(ng["column"].unique(), key=_column_key)
    values = pd.DataFrame(math.nan, index=orders, columns=cols)
    spread = pd.DataFrame(math.nan, index=orders, columns=cols)
    status = pd.DataFrame("missing", index=orders, columns=cols)
    errors = {}
    for _, r in ng.iterrows():
        o, c = int(r["order"]), r["column"]
        status.loc[o, c] = r["status"]
        if r["status"] == "ok":
            values.loc[o, c] = r[value]
            spread.loc[o, c] = r["std_ppl"]
        else:
            errors[(o, c)] = str(r["error"])
    for frame in (values, spread, status):
        frame.index.name = "order"
    return Table2(values=values, spread=spread, status=status, errors=errors)


def _column_key(col: str) -> tuple:
    base = col.split("+")[0].split("/")[0].split("(")[0]
    rank = _SMOOTHING_ORDER.index(base) if base in _SMOOTHING_ORDER else len(_SMOOTHING_ORDER)
    return ("/" in col, "+int" in col, rank, col)


def best_ngram(df: pd.DataFrame, *, value: str = "pooled_ppl") -> pd.Series | None:
    """The n-gram run with the lowest ``value`` among finished ones (ties: lower order first)."""
    ok = df[(df["kind"] == "ngram") & (df["status"] == "ok")]
    if ok.empty:
        return None
    return ok.sort_values([value, "order", "label"], kind="stable").iloc[0]


def model_table(df: pd.DataFrame, *, value: str = "pooled_ppl") -> pd.DataFrame:
    """Neural vs n-gram: the best n-gram run and every neural run, sorted by ``value``.

    Columns: model, pooled_ppl, mean_ppl, std_ppl, pooled_ppl1, folds, status, error.
    """
    rows = []
    best = best_ngram(df, value=value)
    if best is not None:
        rows.append(best)
    rows += [r for _, r in df[df["kind"] != "ngram"].iterrows()]
    out = pd.DataFrame([{
        "model": r["label"], "kind": r["kind"], "pooled_ppl": r["pooled_ppl"], "mean_ppl": r["mean_ppl"],
        "std_ppl": r["std_ppl"], "pooled_ppl1": r["pooled_ppl1"], "folds": f"{r['folds_ok']}/{r['n_folds']}",
        "status": r["status"], "error": short_error(r["error"]) or None, "run_dir": r["run_dir"],
    } for r in rows], columns=["model", "kind", "pooled_ppl", "mean_ppl", "std_ppl", "pooled_ppl1", "folds",
                                "status", "error", "run_dir"])
    return out.sort_values(value, kind="stable", na_position="last").reset_index(drop=True)


def frame_to_markdown(df: pd.DataFrame, *, columns: Sequence[str] | None = None, digits: int = 4,
                      bold_min: str | None = None) -> str:
    """A small Markdown renderer (no tabulate dependency); NaN -> '–'; bold the minimum of ``bold_min``."""
    columns = list(columns or df.columns)
    best_idx = None
    if bold_min is not None and df[bold_min].notna().any():
        best_idx = df[bold_min].astype(float).idxmin()

    def fmt(v: object) -> str:
        if v is None or (isinstance(v, float) and math.isnan(v)):
            return "–"
        if isinstance(v, float):
            return f"{v:.{digits}f}"
        return str(v).replace("|", "\\|")

    lines = ["| " + " | ".join(columns) + " |", "|" + "|".join("---" for _ in columns) + "|"]
    for i, idx in enumerate(df.index):
        cells = [fmt(df[c].iloc[i].item() if hasattr(df[c].iloc[i], "item") else df[c].iloc[i]) for c in columns]
        if idx == best_idx:
            cells = [f"**{c}**" if col == bold_min else c for c, col in zip(cells, columns)]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


@dataclass(frozen=True, kw_only=True)
class CompareOutputs:
    table: Table2 | None
    models: pd.DataFrame
    files: Mapping[str, Path]
    best_run: Mapping | None = None  # the best finished run (compare_runs): run_dir, label, kind, value, saved_model


def write_comparison(df: pd.DataFrame, out_dir: str | Path, *, value: str = "pooled_ppl",
                     paper: bool = True, figure: bool = True) -> CompareOutputs:
    """Write runs.csv, table2.{md,csv,tex}, table2_heatmap.png and models.{md,csv} into ``out_dir``."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    files: dict[str, Path] = {}
    runs = df.drop(columns=["mtime"])
    files["runs_csv"] = atomic_write_text(out / "runs.csv", runs.to_csv(index=False))
    tab = None
    if (df["kind"] == "ngram").any():
        tab = table2(df, value=value)
        files["table2_md"] = atomic_write_text(out / "table2.md", tab.to_markdown(paper=PAPER_TABLE2 if paper else None))
        files["table2_csv"] = atomic_write_text(out / "table2.csv", tab.to_frame().to_csv())
        files["table2_tex"] = atomic_write_text(out / "table2.tex", tab.to_latex())
        if figure:
            from motionlm.viz.tables import table2_heatmap

            files["table2_png"] = table2_heatmap(tab, out / "table2_heatmap.png")
    models = model_table(df, value=value)
    files["models_md"] = atomic_write_text(out / "models.md", frame_to_markdown(
        models, columns=["model", "pooled_ppl", "mean_ppl", "std_ppl", "pooled_ppl1", "folds", "status", "error"],
        bold_min=value))
    files["models_csv"] = atomic_write_text(out / "models.csv", models.to_csv(index=False))
    return CompareOutputs(table=tab, models=models, files=files)


__all__ = ["scan_runs", "table2", "Table2", "model_table", "best_ngram", "write_comparison", "CompareOutputs",
           "frame_to_markdown", "PAPER_TABLE2", "column_label", "read_metrics_row"]
