"""Errors raised by flexarm_core.

Every error subclasses :class:`FlexarmError`, itself a :class:`ValueError`, so callers
may catch either.  Messages name the offending field (and the file, where one was read)
and the bound that was violated.
"""

from __future__ import annotations


class FlexarmError(ValueError):
    """Base class of every flexarm error."""


class ConfigError(FlexarmError):
    """A platform, scenario or parameter set is invalid.

    Parameters
    ----------
    message : str
        What is wrong, naming the key and the bound.
    source : str, optional
        File the value came from; prefixed to the message.
    key : str, optional
        Dotted key of the offending field.
    """

    def __init__(self, message: str, source: str | None = None, key: str | None = None):
        self.source = source
        self.key = key
        parts = []
        if source:
            parts.append(str(source))
        if key:
            parts.append(key)
        prefix = ': '.join(parts)
        super().__init__(f'{prefix}: {message}' if prefix else message)


class InfeasibleError(FlexarmError):
    """A trajectory or controller design violates a named constraint.

    Parameters
    ----------
    constraint : str
        Name of the violated constraint (with the thesis equation number).
    message : str
        Explanation including the bound.
    """

    def __init__(self, constraint: str, message: str):
        self.constraint = constraint
        super().__init__(f'{constraint}: {message}')


class UnstableError(InfeasibleError):
    """A controller design would give an unstable closed loop."""
