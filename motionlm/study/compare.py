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

import dataclasses
import itertools
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Iterable, Mapping, Sequence

from motionlm._io import atomic_write_text, json_float
from motionlm.errors import ConfigError
from motionlm.study.jobs import METRICS_FILE, flatten
from motionlm.paper import PAPER_TABLE2  # the paper's numbers (motionlm/paper.py)

if TYPE_CHECKING:  # pragma: no cover  (pandas is imported where a table is built: not by the plan app)
    import pandas as pd

MODEL_KINDS = ("ngram", "lstm", "transformer", "mixture")
#: what makes runs one model: the same kind and settings on the same corpus and folds (seeds vary)
GROUP_KEY = ["kind", "model_key", "corpus_sha256", "cv_key"]

SMOOTHING_NAMES = {"gt": "Good-Turing", "kn": "Kneser-Ney", "wb": "Witten-Bell", "ukn": "orig. Kneser-Ney",
                   "cdiscount": "absolute discounting", "addsmooth": "additive smoothing"}
_SMOOTHING_ORDER = ("gt", "kn", "wb", "ukn", "cdiscount", "addsmooth")
#: smoothings with a constant of their own (model.<name>): the D of -cdiscount, the delta of -addsmooth
_CONSTANT = {"cdiscount": "D", "addsmooth": "δ"}

#: model settings that do not change the trained model (ignored when telling runs apart)
_NON_SEMANTIC = ("progress", "num_threads", "resume", "checkpoint", "from_run", "device", "cache_dir")

RUN_COLUMNS = [
    "run_dir", "kind", "label", "model_key", "status", "error", "order", "smoothing", "interpolate", "cutoffs",
    "constant", "pooled_ppl", "pooled_ppl1", "mean_ppl", "std_ppl", "mean_ppl1", "folds_ok", "n_folds", "oovs",
    "corpus_motions", "corpus_sha256", "seed", "cv_key", "mtime",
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
        "seed": _get(cfg, "cv.seed", default=0),
        "cv_key": json.dumps({k: v for k, v in sorted(cfg.items()) if k.startswith("cv.") and k != "cv.seed"},
                             default=str),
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

    The same configuration on the same corpus and folds with the same seed found twice (two
    sweeps) keeps the newest file; runs that differ only in ``cv.seed`` are kept (they are one
    model over several seeds: :func:`model_groups`).
    """
    import pandas as pd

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
    df = df.drop_duplicates(subset=["kind", "model_key", "corpus_sha256", "cv_key", "seed"], keep="last")
    # neural runs of one kind with different settings (a grid): tell them apart by their folder
    # (the seeds of one configuration share its label)
    distinct = df.drop_duplicates(subset=GROUP_KEY)
    clash_keys = distinct[distinct["kind"].ne("ngram") & distinct.duplicated(subset=["kind", "label"], keep=False)]
    for _, r in clash_keys.iterrows():
        sel = (df[GROUP_KEY] == r[GROUP_KEY]).all(axis=1)
        df.loc[sel, "label"] = f"{r['kind']} ({Path(str(r['run_dir'])).name})"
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
    #: whether the best cell is significantly better than the second best (None: not tested);
    #: the tables bold it only when not False
    best_significant: bool | None = None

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
                if (order, col) == best and self.best_significant is not False:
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
                if (order, col) == best and self.best_significant is not False:
                    text = r"\textbf{" + text + "}"
                elif self.status.loc[order, col] == "failed":
                    text = r"\textit{failed}"
                cells.append(text)
            lines.append(" & ".join(cells) + r" \\")
        lines += [r"\hline", r"\end{tabular}"]
        return "\n".join(lines) + "\n"

    def to_frame(self) -> pd.DataFrame:
        """The layout as strings (CSV): numbers with 6 decimals, 'failed' for failed cells."""
        import pandas as pd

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
    import pandas as pd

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


def model_groups(df: pd.DataFrame) -> pd.DataFrame:
    """One row per model (:data:`GROUP_KEY`): the runs of one configuration over several seeds
    (``cv.seed``) together. ``pooled_ppl``, ``mean_ppl``, ``pooled_ppl1`` are the means over the
    seeds that finished, ``seed_sd`` the standard deviation of the pooled perplexity over them
    (NaN for one seed), ``seeds`` how many finished, ``run_dirs`` every run (seed order)."""
    import pandas as pd

    rows = []
    for _, g in df.groupby(GROUP_KEY, sort=False, dropna=False):
        g = g.sort_values("seed", kind="stable")
        ok = g[g["status"] == "ok"]
        first = (ok if not ok.empty else g).iloc[0].copy()
        first["seeds"] = int(len(ok))
        first["seed_list"] = [int(x) if x == x else 0 for x in ok["seed"]]
        first["run_dirs"] = list(ok["run_dir"]) if not ok.empty else list(g["run_dir"])
        if not ok.empty:
            for col in ("pooled_ppl", "mean_ppl", "pooled_ppl1", "std_ppl"):
                first[col] = float(ok[col].astype(float).mean())
            first["seed_sd"] = float(ok["pooled_ppl"].astype(float).std(ddof=1)) if len(ok) > 1 else math.nan
            first["status"] = "ok" if len(ok) == len(g) else "failed"
            if len(ok) < len(g):
                first["error"] = "; ".join(f"seed {s}: {e}" for s, e in zip(g["seed"], g["error"]) if e)
        else:
            first["seed_sd"] = math.nan
        rows.append(first)
    return pd.DataFrame(rows).reset_index(drop=True) if rows else df.assign(seeds=[], seed_sd=[], run_dirs=[])


MODEL_TABLE_COLUMNS = ["model", "kind", "pooled_ppl", "seed_sd", "seeds", "mean_ppl", "std_ppl", "pooled_ppl1",
                       "folds", "status", "error", "run_dir", "run_dirs"]


def model_table(df: pd.DataFrame, *, value: str = "pooled_ppl") -> pd.DataFrame:
    """Neural vs n-gram: the best n-gram configuration and every neural model, sorted by ``value``.

    One row per model (:func:`model_groups`): a model run with several seeds shows the mean over
    them (``pooled_ppl``, ``mean_ppl``, ``pooled_ppl1``), ``seed_sd`` (the standard deviation of
    the pooled ppl over the seeds) and ``seeds``. ``std_ppl`` is the spread over folds.
    """
    import pandas as pd

    groups = model_groups(df)
    rows = []
    best = best_ngram(groups, value=value) if not groups.empty else None
    if best is not None:
        rows.append(best)
    if not groups.empty:
        rows += [r for _, r in groups[groups["kind"] != "ngram"].iterrows()]
    out = pd.DataFrame([{
        "model": r["label"], "kind": r["kind"], "pooled_ppl": r["pooled_ppl"], "seed_sd": r["seed_sd"],
        "seeds": int(r["seeds"]), "mean_ppl": r["mean_ppl"],
        "std_ppl": r["std_ppl"], "pooled_ppl1": r["pooled_ppl1"], "folds": f"{r['folds_ok']}/{r['n_folds']}",
        "status": r["status"], "error": short_error(r["error"]) or None, "run_dir": r["run_dir"],
        "run_dirs": r["run_dirs"],
    } for r in rows], columns=MODEL_TABLE_COLUMNS)
    return out.sort_values(value, kind="stable", na_position="last").reset_index(drop=True)


def ppl_text(ppl: float, sd: float, seeds: int) -> str:
    """'4.6311 ± 0.0123 (3 seeds)' for a model over seeds, '5.8039' for one run."""
    if ppl != ppl:
        return "–"
    if seeds > 1 and sd == sd:
        return f"{ppl:.4f} ± {sd:.4f} ({seeds} seeds)"
    return f"{ppl:.4f}"


def significance_table(df: pd.DataFrame, models: pd.DataFrame | None = None, *, seed: int = 0,
                       n_boot: int | None = None, n_perm: int | None = None) -> tuple[pd.DataFrame, list[str]]:
    """Paired significance (:mod:`motionlm.study.significance`) of the models of ``model_table``
    (every pair of its rows) and of every other n-gram configuration against the best one.

    Returns (the table, columns SIGNIFICANCE_COLUMNS; notes): a model without per-sentence scores
    (a run from before they were recorded, or failed) is left out with a note.
    """
    import pandas as pd

    from motionlm.study import significance as sig

    groups = model_groups(df)
    models = model_table(df) if models is None else models
    notes: list[str] = []
    if groups.empty or models.empty:
        return pd.DataFrame(columns=sig.SIGNIFICANCE_COLUMNS), notes
    tables: dict[str, sig.SentenceTable] = {}

    def table_of(label: str, run_dirs: Sequence[str]):
        if label in tables:
            return tables[label]
        seeds = [sig.read_job_scores(d) for d in run_dirs]
        if not seeds or any(s is None for s in seeds):
            notes.append(f"{label}: no per-sentence scores in its metrics.json (rerun it to include it)")
            tables[label] = None
        else:
            tables[label] = sig.sentence_table(label, seeds)
        return tables[label]

    ok_models = models[models["status"] == "ok"]
    order = [(str(r["model"]), list(r["run_dirs"])) for _, r in ok_models.iterrows()]
    pairs = list(itertools.combinations(range(len(order)), 2))
    best = best_ngram(groups)
    if best is not None:
        others = groups[(groups["kind"] == "ngram") & (groups["status"] == "ok") & (groups["label"] != best["label"])]
        others = others.sort_values(["pooled_ppl", "label"], kind="stable")
        bi = next(i for i, (lab, _) in enumerate(order) if lab == best["label"])
        for _, r in others.iterrows():
            order.append((str(r["label"]), list(r["run_dirs"])))
            pairs.append((bi, len(order) - 1))
    kept_tables, index = [], {}
    for i, (label, dirs) in enumerate(order):
        t = table_of(label, dirs)
        if t is not None:
            index[i] = len(kept_tables)
            kept_tables.append(t)
    kept_pairs = [(index[i], index[j]) for i, j in pairs if i in index and j in index]
    kw = {"seed": seed}
    if n_boot is not None:
        kw["n_boot"] = n_boot
    if n_perm is not None:
        kw["n_perm"] = n_perm
    rows = sig.significance_rows(kept_tables, kept_pairs, **kw)
    return pd.DataFrame(rows, columns=sig.SIGNIFICANCE_COLUMNS), notes


def best_is_significant(models: pd.DataFrame, sig_table: pd.DataFrame, *, value: str = "pooled_ppl") -> tuple[bool | None, str]:
    """Whether the best model of ``models`` is significantly better than the runner-up, and why in words."""
    from motionlm.study import significance as sig

    ok = models[models["status"] == "ok"].sort_values(value, kind="stable")
    if len(ok) < 2:
        return None, ""
    a, b = str(ok.iloc[0]["model"]), str(ok.iloc[1]["model"])
    hit = sig_table[((sig_table["model_a"] == a) & (sig_table["model_b"] == b))
                    | ((sig_table["model_a"] == b) & (sig_table["model_b"] == a))]
    if hit.empty:
        return None, f"No significance test for {a} vs {b} (no per-sentence scores)."
    row = hit.iloc[0]
    return sig.is_significant(row), sig.describe(row)


def frame_to_markdown(df: pd.DataFrame, *, columns: Sequence[str] | None = None, digits: int = 4,
                      bold_min: str | None = None, bold_col: str | None = None) -> str:
    """A small Markdown renderer (no tabulate dependency); NaN -> '–'; bold the minimum of
    ``bold_min`` (in column ``bold_col``, default ``bold_min``)."""
    columns = list(columns or df.columns)
    best_idx = None
    if bold_min is not None and df[bold_min].notna().any():
        best_idx = df[bold_min].astype(float).idxmin()
    bold_col = bold_col or bold_min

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
            cells = [f"**{c}**" if col == bold_col else c for c, col in zip(cells, columns)]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


@dataclass(frozen=True, kw_only=True)
class CompareOutputs:
    table: Table2 | None
    models: pd.DataFrame
    files: Mapping[str, Path]
    best_run: Mapping | None = None  # the best finished run (compare_runs): run_dir, label, kind, value, saved_model
    significance: pd.DataFrame | None = None  # significance.csv's rows (SIGNIFICANCE_COLUMNS)
    verdicts: Mapping[str, str] = field(default_factory=dict)  # 'models' / 'table2': the best's lead in words


def models_markdown(models: pd.DataFrame, *, value: str = "pooled_ppl", bold: bool = True) -> str:
    """The neural-vs-n-gram table: pooled ppl as 'mean ± sd (k seeds)' for models over seeds; the
    best bold only when ``bold`` (its lead is significant)."""
    shown = models.copy()
    shown["pooled ppl"] = [ppl_text(float(p), float(sd), int(k)) for p, sd, k in
                           zip(shown["pooled_ppl"], shown["seed_sd"], shown["seeds"])]
    return frame_to_markdown(shown, columns=["model", "pooled ppl", "mean_ppl", "std_ppl", "pooled_ppl1", "folds",
                                             "status", "error"],
                             bold_min=value if bold else None, bold_col="pooled ppl")


def significance_markdown(sig_table: pd.DataFrame, notes: Sequence[str] = ()) -> str:
    """significance.csv in words, one line per pair, then the notes."""
    from motionlm.study import significance as sig

    if sig_table.empty:
        return "No pair of models with per-sentence scores to compare.\n" + "".join(f"- {n}\n" for n in notes)
    shown = sig_table.copy()
    shown["significant"] = ["yes" if sig.is_significant(r) else "no" for _, r in sig_table.iterrows()]
    text = frame_to_markdown(shown, columns=list(sig.SIGNIFICANCE_COLUMNS) + ["significant"])
    text += "\n" + "\n".join(f"- {sig.describe(r)}" for _, r in sig_table.iterrows()) + "\n"
    text += ("\nΔ = log10 P per scored token of model_a minus model_b (positive: model_a better), paired by "
             "sentence; 95 % paired bootstrap interval (seeds resampled too); p from a paired sign-flip permutation "
             "test (with several seeds, the larger of it and the two-level bootstrap p). Significant: p < 0.05 and "
             "the interval excludes 0.\n")
    return text + "".join(f"- {n}\n" for n in notes)


def write_comparison(df: pd.DataFrame, out_dir: str | Path, *, value: str = "pooled_ppl",
                     paper: bool = True, figure: bool = True, significance: bool = True, seed: int = 0) -> CompareOutputs:
    """Write runs.csv, table2.{md,csv,tex}, table2_heatmap.png, models.{md,csv} and (with
    ``significance``) significance.{csv,md} into ``out_dir``. The best n-gram cell and the best
    model are bold only where they are significantly better than the runner-up."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    files: dict[str, Path] = {}
    runs = df.drop(columns=["mtime"])
    files["runs_csv"] = atomic_write_text(out / "runs.csv", runs.to_csv(index=False))
    models = model_table(df, value=value)
    sig_table, notes, verdicts = None, [], {}
    best_sig: bool | None = None
    if significance:
        from motionlm.study import significance as sig

        sig_table, notes = significance_table(df, models, seed=seed)
        files["significance_csv"] = atomic_write_text(out / "significance.csv", sig_table.to_csv(index=False))
        files["significance_md"] = atomic_write_text(out / "significance.md", significance_markdown(sig_table, notes))
        best_sig, verdicts["models"] = best_is_significant(models, sig_table, value=value)
    tab = None
    if (df["kind"] == "ngram").any():
        tab = table2(df, value=value)
        if sig_table is not None:
            ng = model_groups(df[df["kind"] == "ngram"])
            ng_models = ng[ng["status"] == "ok"].rename(columns={"label": "model"})
            t_sig, verdicts["table2"] = best_is_significant(ng_models, sig_table, value=value)
            tab = dataclasses.replace(tab, best_significant=t_sig)
        files["table2_md"] = atomic_write_text(out / "table2.md", tab.to_markdown(paper=PAPER_TABLE2 if paper else None)
                                               + (f"\n{verdicts['table2']}\n" if verdicts.get("table2") else ""))
        files["table2_csv"] = atomic_write_text(out / "table2.csv", tab.to_frame().to_csv())
        files["table2_tex"] = atomic_write_text(out / "table2.tex", tab.to_latex())
        if figure:
            from motionlm.viz.tables import table2_heatmap

            files["table2_png"] = table2_heatmap(tab, out / "table2_heatmap.png")
    files["models_md"] = atomic_write_text(out / "models.md", models_markdown(models, value=value, bold=best_sig is not False)
                                           + (f"\n{verdicts['models']}\n" if verdicts.get("models") else ""))
    files["models_csv"] = atomic_write_text(out / "models.csv", models.drop(columns=["run_dirs"]).to_csv(index=False))
    return CompareOutputs(table=tab, models=models, files=files, significance=sig_table, verdicts=verdicts)


__all__ = ["scan_runs", "table2", "Table2", "model_table", "model_groups", "significance_table", "best_ngram",
           "models_markdown", "significance_markdown", "best_is_significant", "ppl_text", "GROUP_KEY", "write_comparison", "CompareOutputs",
           "frame_to_markdown", "PAPER_TABLE2", "column_label", "read_metrics_row"]
