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
from motionlm.lm.scoring import Scorer


def _fit_ngram(cfg: Mapping, train: Sequence[Sequence[str]], *, seed: int, run_dir: Path | None,
               val: Sequence[Sequence[str]] | None = None) -> Scorer:
    from motionlm.lm.ngram import estimate
    from motionlm.lm.ngram.discount import DEFAULT_ADDSMOOTH, DEFAULT_CDISCOUNT

    if cfg.get("arpa"):
        return _load_ngram(cfg)
    return estimate(
        [list(s) for s in train], order=int(cfg.get("order", 3)), smoothing=str(cfg.get("smoothing", "gt")),
        interpolate=bool(cfg.get("interpolate", False)), cutoffs=cfg.get("cutoffs", "default"),
        unk=bool(cfg.get("unk", False)), cdiscount=_number(cfg, "cdiscount", DEFAULT_CDISCOUNT),
        addsmooth=_number(cfg, "addsmooth", DEFAULT_ADDSMOOTH),
    )


def _number(cfg: Mapping, key: str, default: float) -> float:
    v = cfg.get(key, default)
    v = default if v is None else v
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ConfigError(f"model.{key}={v!r}: expected a number")
    return float(v)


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


def _check_neural(cfg: Mapping) -> None:
    from motionlm.lm.neural import NeuralConfig

    NeuralConfig.from_mapping(cfg)


MIXTURE_KEYS = ("kind", "components", "weights", "heldout_every", "em_tol", "em_max_iter")


def mixture_components(cfg: Mapping) -> list[tuple[str, dict]]:
    """(name, model configuration) of every component of a ``kind: mixture`` configuration, in
    order. A component given as ``{from_run: DIR}`` takes the model configuration that run
    recorded (``DIR/metrics.json``'s ``config.model``, else ``DIR/.hydra/config.yaml``'s ``model``),
    with any other keys of the component as overrides."""
    unknown = sorted(set(cfg) - set(MIXTURE_KEYS))
    if unknown:
        raise ConfigError(f"model (kind: mixture): unknown key(s) {unknown}; expected {list(MIXTURE_KEYS)}")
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
        every = cfg.get("heldout_every", 5)
        if isinstance(every, bool) or not isinstance(every, int) or every < 2:
            raise ConfigError(f"model.heldout_every={every!r}: expected an integer >= 2 (every k-th training sentence is held out)")
        inner = [s for j, s in enumerate(train) if j % every != every - 1]
        held = [s for j, s in enumerate(train) if j % every == every - 1]
        if not held or not inner:
            raise ConfigError(f"model.heldout_every={every}: {len(train)} training sentences leave no held-out text for EM")
        fit = fit_mixture_weights(fit_all(inner, "em"), held, tol=float(cfg.get("em_tol", 1e-6)),
                                  max_iter=int(cfg.get("em_max_iter", 200)))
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


_CHECK: dict[str, Callable] = {"lstm": _check_neural, "transformer": _check_neural, "mixture": _check_mixture}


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
    misspelt or mistyped neural key), so a job fails before its first fold."""
    check = _CHECK.get(_kind(cfg))
    if check is not None:
        check(cfg)


def load_scorer(cfg: Mapping) -> Scorer:
    """Load a saved model: ``model.arpa`` for n-grams, ``model.checkpoint`` for neural models."""
    return _LOAD[_kind(cfg)](cfg)
