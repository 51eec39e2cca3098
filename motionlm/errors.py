"""The exception hierarchy of motionlm.

Every error a user can trigger is a subclass of :class:`MotionLMError` and of the matching
built-in, so callers' ``except ValueError`` keeps working. Messages say what failed, where
(file and line, token, shape) and what to try next.
"""

from __future__ import annotations


class MotionLMError(Exception):
    """Base class of every motionlm error."""


class MotionFormatError(MotionLMError, ValueError):
    """A motion file is malformed, truncated or inconsistent (names file, element/line, expectation)."""


class ShapeError(MotionLMError, ValueError):
    """An array has the wrong shape."""


class InvalidRecordError(MotionLMError, ValueError):
    """A record was built with inconsistent or out-of-range values."""


class NotFittedError(MotionLMError, ValueError, AttributeError):
    """A learned component was used before ``fit``."""


class UnknownTokenError(MotionLMError, KeyError):
    """A token is not in the vocabulary."""

    def __str__(self) -> str:  # KeyError quotes its message; keep it readable
        return str(self.args[0]) if self.args else ""


class CorpusFormatError(MotionLMError, ValueError):
    """A corpus file (SRILM text or JSON) is malformed."""


class ArpaFormatError(MotionLMError, ValueError):
    """An ARPA file is malformed (names the file and line)."""


class EstimationError(MotionLMError, RuntimeError):
    """An n-gram model cannot be estimated (for example a zero modified-KN count-of-count)."""


class ConfigError(MotionLMError, ValueError):
    """A configuration value is missing, contradictory or out of range."""


class TaskError(ConfigError):
    """A planning task contradicts itself (interval outside the walk, unknown token, ...)."""


class CheckpointError(MotionLMError, ValueError):
    """A checkpoint is corrupt or belongs to another vocabulary or architecture."""


class NoPlanFound(MotionLMError, RuntimeError):
    """The planner could not find a plan.

    ``reason`` is one of ``"end_unreachable"``, ``"budget"``, ``"distance_unreachable"``,
    ``"hold_limit"``, ``"slip_limit"`` (a task's ``max_slip_m`` refused some paths and none is
    left); ``best_partial`` carries the best partial path found (or ``None``).
    """

    REASONS = ("end_unreachable", "budget", "distance_unreachable", "hold_limit", "slip_limit")

    def __init__(self, message: str, *, reason: str, best_partial: object = None) -> None:
        super().__init__(message)
        self.reason = reason
        self.best_partial = best_partial
