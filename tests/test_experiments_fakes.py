"""Small stand-ins for the model engines, used by the experiments tests (holds no tests).

``fake_fit`` has the signature of ``motionlm.lm.factory.fit_scorer``: an add-k bigram model over
the training vocabulary (``BigramScorer`` of tests/test_planning_fixtures.py), whose perplexity
falls with ``order`` (k = 1/order) so tables have a clear best cell; modified Kneser-Ney at
order >= 4 fails as SRILM does on sparse counts.
"""

from __future__ import annotations

from motionlm.errors import EstimationError

from test_planning_fixtures import BigramScorer

KN_FAILURE = "one of modified KneserNey discounts is negative (count-of-count n2 of order 4 is zero)"


def fake_fit(cfg, train, *, seed=0, run_dir=None, val=None):
    if cfg.get("smoothing") == "kn" and int(cfg.get("order", 3)) >= 4:
        raise EstimationError(KN_FAILURE)
    return BigramScorer(train, 1.0 / int(cfg.get("order", 3)))
