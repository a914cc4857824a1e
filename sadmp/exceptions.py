"""The one exception hierarchy of :mod:`sadmp`.

Every error raised on bad input derives from :class:`SADMPError`, which is also a
:class:`ValueError`, so callers may catch either.
"""

from __future__ import annotations

__all__ = [
    "SADMPError",
    "InvalidDemonstrationError",
    "InvalidParameterError",
    "NotFittedError",
    "EmptyStyleError",
    "ModelFileError",
]


class SADMPError(ValueError):
    """Base class of every error raised by :mod:`sadmp`."""


class InvalidDemonstrationError(SADMPError):
    """A demonstration (time stamps or samples) is unusable: NaN, too short, unsorted..."""


class InvalidParameterError(SADMPError):
    """A model or rollout parameter is out of its valid range."""


class NotFittedError(SADMPError):
    """A method that needs learned weights was called before ``fit``."""


class EmptyStyleError(SADMPError):
    """A style (cluster) ended up with no member demonstration."""


class ModelFileError(SADMPError):
    """A saved model file is missing fields or has the wrong format or version."""
