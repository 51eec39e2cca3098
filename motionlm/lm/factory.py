"""Build any model from its configuration: one entry point for apps (sweep, train, plan, reproduce).

A model configuration is a mapping with ``kind`` ('ngram' | 'lstm' | 'transformer') and the
kind's own settings (conf/model/<kind>.yaml). ``fit_scorer`` trains on sentences; ``load_scorer``
reads a saved model (an ARPA file or a neural checkpoint). Both return a Scorer, so callers never
branch on the model type.
"""

from __future__ import annotations

from pathlib import Path
from typing import Callable, Mapping, Sequence

from motionlm.errors import ConfigError
from motionlm.lm.config import model_config
from motionlm.lm.scoring import Scorer


def _fit_ngram(cfg: Mapping, train: Sequence[Sequence[str]], *, seed: int, run_dir: Path | None,
               val: Sequence[Sequence[str]] | None = None) -> Scorer:
    from motionlm.lm.ngram import estimate

    c = model_config(cfg)
    if c.arpa:
        return _load_ngram(cfg)
    return estimate([list(s) for s in train], order=c.order, smoothing=c.smoothing, interpolate=c.interpolate,
                    cutoffs=c.cutoffs, unk=c.unk, cdiscount=c.cdiscount, addsmooth=c.addsmooth)


def _load_ngram(cfg: Mapping) -> Scorer:
    from motionlm.lm.ngram import NgramLM

    path = cfg.get("arpa") or cfg.get("path")
    if not path:
        raise ConfigError("model.arpa: give the ARPA file to load (model=ngram model.arpa=PATH)")
    return NgramLM.read_arpa(path, order=cfg.get("order"))


def _fit_neural(cfg: Mapping, train, *, seed: int, run_dir: Path | None, val=None) -> Scorer:
    from motionlm.lm.neural import fit_from_config

    return fit_from_config(cfg, train, seed=seed, run_dir=run_dir, val_sentences=val)


def _load_neural(cfg: Mapping) -> Scorer:
    from motionlm.lm.neural import load_scorer

    path = cfg.get("checkpoint") or cfg.get("path")
    if not path:
        raise ConfigError(f"model.checkpoint: give the checkpoint to load (model={cfg.get('kind')} model.checkpoint=PATH)")
    return load_scorer(path)




def mixture_components(cfg: Mapping) -> list[tuple[str, dict]]:
    """(name, model configuration) of every component of a ``kind: mixture`` configuration, in
    order. A component given as ``{from_run: DIR}`` takes the model configuration that run
    recorded (``DIR/metrics.json``'s ``config.model``, else ``DIR/.hydra/config.yaml``'s ``model``),
    with any other keys of the component as overrides."""
    model_config(cfg)  # types, unknown keys, ranges
    comps = cfg.get("components")
    if not isinstance(comps, Mapping) or not comps:
        raise ConfigError("model.components: give the mixture's components as a mapping name -> model config "
                          "(conf/model/mixture.yaml: components.ngram, components.lstm)")
    out = []
    for name, c in comps.items():
        if not isinstance(c, Mapping):
            raise ConfigError(f"model.components.{name}: expected a model configuration (a mapping), got {c!r}")
        c = dict(c)
        if c.get("from_run"):
            c = {**_run_model_config(c.pop("from_run"), f"model.components.{name}.from_run"), **c}
        c.pop("from_run", None)
        if c.get("kind") == "mixture":
            raise ConfigError(f"model.components.{name}: a mixture cannot be a component of a mixture")
        out.append((str(name), c))
    return out


def _run_model_config(run_dir, what: str) -> dict:
    import json

    import yaml

    d = Path(run_dir)
    m = d / "metrics.json"
    if m.is_file():
        try:
            config = json.loads(m.read_text(encoding="utf-8")).get("config") or {}
        except (OSError, ValueError, AttributeError) as exc:
            raise ConfigError(f"{what}={run_dir}: unreadable {m} ({exc})") from exc
        if isinstance(config.get("model"), Mapping):
            return dict(config["model"])
        flat = {k[len("model."):]: v for k, v in config.items() if k.startswith("model.")}  # jobs record it flattened
        if flat:
            model: dict = {}
            for key, value in flat.items():
                node = model
                *parents, leaf = key.split(".")
                for part in parents:
                    node = node.setdefault(part, {})
                node[leaf] = value
            return model
    h = d / ".hydra" / "config.yaml"
    if h.is_file():
        model = (yaml.safe_load(h.read_text(encoding="utf-8")) or {}).get("model")
        if isinstance(model, Mapping):
            return dict(model)
    raise ConfigError(f"{what}={run_dir}: no model configuration found there (expected {m} or {h})")


def _mixture_weights_spec(cfg: Mapping, names: list[str]):
    """'em', or one weight per component: ``weights`` as a mapping {component name: weight} (order
    free), or a list in the components' order."""
    from motionlm.lm.mixture import check_weights

    n = len(names)
    w = cfg.get("weights", "em")
    if w == "em":
        return "em"
    if isinstance(w, Mapping):
        extra = sorted(set(map(str, w)) - set(names))
        missing = [m for m in names if m not in w]
        if extra or missing:
            raise ConfigError(f"model.weights: components are {names}; {'unknown ' + str(extra) if extra else ''}"
                              f"{' ' if extra and missing else ''}{'missing ' + str(missing) if missing else ''}")
        w = [w[m] for m in names]
    if isinstance(w, str) or not hasattr(w, "__len__"):
        raise ConfigError(f"model.weights={w!r}: expected 'em', a mapping {{component: weight}} or a list of {n} weights summing to 1")
    try:
        vals = [float(x) for x in w]
    except (TypeError, ValueError):
        raise ConfigError(f"model.weights={w!r}: every weight must be a number") from None
    return check_weights(vals, n, what="model.weights")


def _fit_mixture(cfg: Mapping, train, *, seed: int, run_dir: Path | None, val=None) -> Scorer:
    """Fit every component on ``train``; with ``weights: em`` the weights come from EM on every
    ``heldout_every``-th training sentence, scored by the components refitted without those
    sentences (so no weight sees text its models were trained on, nor the test fold)."""
    from motionlm.lm.mixture import MixtureScorer, fit_mixture_weights

    comps = mixture_components(cfg)
    names = [name for name, _ in comps]
    weights = _mixture_weights_spec(cfg, names)
    train = [list(s) for s in train]
    summary: dict = {}

    def fit_all(sents, sub: str):
        return [fit_scorer(c, sents, seed=seed, run_dir=(run_dir / sub / name) if run_dir else None, val=val)
                for name, c in comps]

    if weights == "em":
        typed = model_config(cfg)
        every = typed.heldout_every
        inner = [s for j, s in enumerate(train) if j % every != every - 1]
        held = [s for j, s in enumerate(train) if j % every == every - 1]
        if not held or not inner:
            raise ConfigError(f"model.heldout_every={every}: {len(train)} training sentences leave no held-out text for EM")
        fit = fit_mixture_weights(fit_all(inner, "em"), held, tol=typed.em_tol, max_iter=typed.em_max_iter)
        weights = list(fit.weights)
        summary.update(em_iterations=fit.iterations, em_converged=fit.converged, em_heldout_ppl=fit.ppl[-1],
                       em_heldout_tokens=fit.n_tokens)
    mix = MixtureScorer(fit_all(train, "fit"), weights)
    mix.component_names = tuple(names)  # type: ignore[attr-defined]
    # recorded per fold in the job's metrics.json (run_cv_job reads fit_summary)
    mix.fit_summary = {"mixture_weights": dict(zip(names, map(float, weights))), **summary}  # type: ignore[attr-defined]
    return mix


def _load_mixture(cfg: Mapping) -> Scorer:
    """A mixture of saved models: every component names its file (``arpa`` / ``checkpoint``) and
    the weights are given as a list (EM needs training text: use fit_scorer for that)."""
    from motionlm.lm.mixture import MixtureScorer

    comps = mixture_components(cfg)
    weights = _mixture_weights_spec(cfg, [name for name, _ in comps])
    if weights == "em":
        raise ConfigError("model.weights=em: loading saved components needs the weights as a list "
                          "(EM fits them from training text; train the mixture with the sweep or train app)")
    return MixtureScorer([load_scorer(c) for _, c in comps], weights)


def _check_mixture(cfg: Mapping) -> None:
    comps = mixture_components(cfg)
    _mixture_weights_spec(cfg, [name for name, _ in comps])
    for _, c in comps:
        check_model_config(c)


_FIT: dict[str, Callable] = {"ngram": _fit_ngram, "lstm": _fit_neural, "transformer": _fit_neural, "mixture": _fit_mixture}
_LOAD: dict[str, Callable] = {"ngram": _load_ngram, "lstm": _load_neural, "transformer": _load_neural, "mixture": _load_mixture}


_CHECK: dict[str, Callable] = {"mixture": _check_mixture}


def _kind(cfg: Mapping) -> str:
    kind = cfg.get("kind")
    if kind not in _FIT:
        raise ConfigError(f"model.kind must be one of {sorted(_FIT)}, got {kind!r}")
    return str(kind)


def fit_scorer(cfg: Mapping, train: Sequence[Sequence[str]], *, seed: int = 0, run_dir: str | Path | None = None,
               val: Sequence[Sequence[str]] | None = None) -> Scorer:
    """Train the model ``cfg`` describes on ``train`` sentences (token strings)."""
    return _FIT[_kind(cfg)](cfg, train, seed=seed, run_dir=Path(run_dir) if run_dir else None, val=val)


def check_model_config(cfg: Mapping) -> None:
    """Raise ConfigError now for a configuration ``fit_scorer`` would refuse (an unknown kind, a
    misspelt, mistyped or out-of-range key: :func:`motionlm.lm.config.model_config`), so a job
    fails before its first fold."""
    model_config(cfg)
    check = _CHECK.get(_kind(cfg))
    if check is not None:
        check(cfg)


def load_scorer(cfg: Mapping) -> Scorer:
    """Load a saved model: ``model.arpa`` for n-grams, ``model.checkpoint`` for neural models."""
    return _LOAD[_kind(cfg)](cfg)


# ---- saved models: a model fitted once, written with its description, read back by the planner --

#: the description of a saved model, beside its files (``model.json``)
MODEL_JSON = "model.json"
SAVED_MODEL_SCHEMA = 1


def _save_one(scorer: Scorer, cfg: Mapping, out_dir: Path, root: Path) -> dict:
    kind = model_config(cfg).kind
    if kind == "ngram":
        path = out_dir / "model.arpa"
        scorer.write_arpa(path)  # type: ignore[attr-defined]
        return {"kind": "ngram", "arpa": str(path.relative_to(root)), "order": int(scorer.order)}
    checkpoint = cfg.get("checkpoint")
    path = Path(checkpoint) if checkpoint else out_dir / "model.pt"
    if not path.is_file():
        raise ConfigError(f"save_model: the {kind} model has no checkpoint at {path}; fit it with run_dir={out_dir}")
    rel = str(path.relative_to(root)) if path.is_relative_to(root) else str(path.resolve())
    return {"kind": kind, "checkpoint": rel}


def fit_saved_model(cfg: Mapping, train: Sequence[Sequence[str]], out_dir: str | Path, *, seed: int = 0,
                    fit: Callable | None = None, record: Mapping | None = None) -> tuple[Scorer, dict]:
    """Fit the model ``cfg`` describes on ``train`` and save it in ``out_dir``: ``model.arpa``
    (an n-gram), ``model.pt`` (a neural model, with its training log) or, for a mixture, each
    component under ``fit/<name>/`` and the fitted weights. ``model.json`` describes the files
    (paths relative to ``out_dir``), holds the configuration and ``record`` (the corpus it was
    fitted on, ...). :func:`load_saved_model` reads it back. Returns (scorer, description)."""
    from motionlm._io import atomic_write_json, provenance

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    check_model_config(cfg)
    scorer = (fit or fit_scorer)(cfg, train, seed=seed, run_dir=out)
    if model_config(cfg).kind == "mixture":
        comps = mixture_components(cfg)
        names = list(getattr(scorer, "component_names", [name for name, _ in comps]))
        parts = {name: _save_one(comp, c, out / "fit" / name, out)
                 for (name, c), comp in zip(comps, scorer.components)}  # type: ignore[attr-defined]
        desc = {"kind": "mixture", "weights": dict(zip(names, map(float, scorer.weights))),  # type: ignore[attr-defined]
                "components": parts}
    else:
        desc = _save_one(scorer, cfg, out, out)
    atomic_write_json(out / MODEL_JSON, {"schema": SAVED_MODEL_SCHEMA, "model": desc, "config": dict(cfg),
                                         "n_sentences": len(train), **dict(record or {}),
                                         "provenance": provenance(seed)})
    return scorer, desc


def saved_model_dir(run_dir: str | Path) -> Path:
    """The folder of the model a run saved: ``run_dir`` itself when it holds model.json, else
    ``run_dir/model`` (train, sweep-job and reproduce runs)."""
    d = Path(run_dir)
    for cand in (d, d / "model"):
        if (cand / MODEL_JSON).is_file():
            return cand
    if not d.exists():
        raise ConfigError(f"model.from_run={run_dir}: no such directory")
    raise ConfigError(f"model.from_run={run_dir}: no saved model there (expected {d / 'model' / MODEL_JSON}); "
                      "runs of experiments/train.py, sweep.py and reproduce.py save one (full_model=true)")


def load_saved_model(run_dir: str | Path) -> tuple[Scorer, dict]:
    """(scorer, model.json's content) of the model a run saved (:func:`fit_saved_model`)."""
    import json

    d = saved_model_dir(run_dir)
    path = d / MODEL_JSON
    try:
        record = json.loads(path.read_text(encoding="utf-8"))
        desc = record["model"]
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise ConfigError(f"{path}: unreadable saved-model description ({exc})") from None

    def one(c: Mapping) -> Scorer:
        if c.get("kind") == "ngram":
            return _load_ngram({"arpa": str(d / c["arpa"]), "order": c.get("order")})
        if c.get("kind") in ("lstm", "transformer"):
            return _load_neural({"kind": c["kind"], "checkpoint": str(d / c["checkpoint"])})
        raise ConfigError(f"{path}: unknown saved model kind {c.get('kind')!r}")

    if desc.get("kind") == "mixture":
        from motionlm.lm.mixture import MixtureScorer

        names = list(desc["components"])
        mix = MixtureScorer([one(desc["components"][n]) for n in names], [float(desc["weights"][n]) for n in names])
        mix.component_names = tuple(names)  # type: ignore[attr-defined]
        return mix, record
    return one(desc), record
