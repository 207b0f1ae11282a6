"""Small validation helpers shared by the frozen config dataclasses."""

from __future__ import annotations

import math
from typing import Any

from flexarm_core.errors import ConfigError


def as_float(value: Any, key: str, source: str | None = None) -> float:
    """Return ``value`` as a finite float or raise :class:`ConfigError` naming ``key``."""
    if isinstance(value, bool):
        raise ConfigError(f'expected a number, got {value!r}', source, key)
    try:
        out = float(value)
    except (TypeError, ValueError):
        raise ConfigError(f'expected a number, got {value!r}', source, key) from None
    if not math.isfinite(out):
        raise ConfigError(f'must be finite, got {value!r}', source, key)
    return out


def positive(value: Any, key: str, source: str | None = None) -> float:
    """Return ``value`` as a float > 0 or raise naming the key and the bound."""
    out = as_float(value, key, source)
    if out <= 0.0:
        raise ConfigError(f'must be > 0, got {out!r}', source, key)
    return out


def non_negative(value: Any, key: str, source: str | None = None) -> float:
    """Return ``value`` as a float >= 0 or raise naming the key and the bound."""
    out = as_float(value, key, source)
    if out < 0.0:
        raise ConfigError(f'must be >= 0, got {out!r}', source, key)
    return out


def in_range(value: Any, key: str, lo: float, hi: float, source: str | None = None,
             open_lo: bool = False, open_hi: bool = False) -> float:
    """Return ``value`` as a float inside [lo, hi] (ends open on request)."""
    out = as_float(value, key, source)
    bad_lo = out <= lo if open_lo else out < lo
    bad_hi = out >= hi if open_hi else out > hi
    if bad_lo or bad_hi:
        lb = '(' if open_lo else '['
        hb = ')' if open_hi else ']'
        raise ConfigError(f'must be in {lb}{lo:g}, {hi:g}{hb}, got {out!r}', source, key)
    return out


def non_negative_int(value: Any, key: str, source: str | None = None, low: int = 0) -> int:
    """``value`` as an int >= ``low`` (not a bool), or a ConfigError naming ``key``."""
    import numbers
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < low:
        raise ConfigError(f'must be an integer >= {low}, got {value!r}', source, key)
    return int(value)


def check_keys(data: dict, allowed: set[str], required: set[str], section: str,
               source: str | None = None) -> None:
    """Refuse unknown keys and missing required keys of a mapping."""
    if not isinstance(data, dict):
        raise ConfigError(f'expected a mapping, got {type(data).__name__}', source, section)
    unknown = sorted(set(data) - allowed)
    if unknown:
        where = f'{section}.{unknown[0]}' if section else unknown[0]
        raise ConfigError(f'unknown key (allowed: {", ".join(sorted(allowed))})', source, where)
    missing = sorted(required - set(data))
    if missing:
        where = f'{section}.{missing[0]}' if section else missing[0]
        raise ConfigError('missing required key', source, where)
