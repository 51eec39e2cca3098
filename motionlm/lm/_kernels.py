"""The language models' compiled kernels (``_ckernels.c``, a small C extension pip builds with the
package): ``encode`` maps token strings to ids (``scoring.perplexity``), ``Model`` runs an n-gram
model's queries over its tables (``ngram/model.py``: whole texts, one word given a state,
candidate sets), with the float32 arithmetic of the numpy code they replaced; ``parse_arpa``
parses a regular ARPA file's text (``ngram/arpa.py``, which falls back to its Python reader, and
its messages, for anything else) and ``arpa_section`` writes a section of one (``ngram/arpa.py``); ``text_ids``, ``ngram_keys`` and ``ngram_rows`` count a training text
(``ngram/counts.py``: its words as ids, an order's n-grams as packed sort keys, and their rows from the sorted keys). Why C and not numpy
or numba: docs/ngram.md."""

try:
    from motionlm.lm._ckernels import Model, arpa_section, ngram_keys, ngram_rows, encode, parse_arpa, return_freed_memory, text_ids
except ImportError as e:  # pragma: no cover - a checkout whose extension was never built
    raise ImportError("motionlm's compiled kernels (motionlm/lm/_ckernels.c) are not built: reinstall the package "
                      "from its folder (pip install -e '.[test]', which needs a C compiler), or build them in place: "
                      "python -c 'from setuptools import setup; setup()' build_ext --inplace") from e

__all__ = ["Model", "arpa_section", "ngram_keys", "ngram_rows", "encode", "parse_arpa", "return_freed_memory", "text_ids"]
