"""SRILM-exact n-gram language models: counting, discounting (Good-Turing/Katz, Witten-Bell,
modified and original Kneser-Ney, backoff or interpolated), the backoff model, ARPA I/O and an
SRILM-style command line (``motionlm-ngram-count``, ``motionlm-ngram``).

    from motionlm.lm.ngram import NgramLM, estimate
    lm = estimate(sentences, order=3, smoothing="wb")      # SRILM: ngram-count -wbdiscount
    lm.write_arpa("lm.arpa"); lm2 = NgramLM.read_arpa("lm.arpa", order=3)

The two names are imported on first use (PEP 562), so that ``motionlm-ngram -help`` and the other
usage paths of the command line answer without loading numpy.
"""

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing (10-15 ms of -help)
if TYPE_CHECKING:  # pragma: no cover
    from motionlm.lm.ngram.estimation import estimate
    from motionlm.lm.ngram.model import NgramLM

__all__ = ["NgramLM", "estimate"]


def __getattr__(name: str):
    if name == "estimate":
        from motionlm.lm.ngram.estimation import estimate

        return estimate
    if name == "NgramLM":
        from motionlm.lm.ngram.model import NgramLM

        return NgramLM
    raise AttributeError(f"module 'motionlm.lm.ngram' has no attribute {name!r}")
