"""What an identification takes and gives: the record, the estimates, the result."""

from __future__ import annotations

from dataclasses import dataclass, field
import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from flexarm_core.errors import ConfigError
from flexarm_core.platforms import Platform

Array = NDArray[np.float64]


@dataclass(frozen=True)
class ExperimentData:
    """One recorded experiment, sampled every ``dt``.

    Attributes
    ----------
    t : ndarray, shape (N,)
        Sample times (s), uniform.
    theta_m : ndarray, shape (N,)
        Encoder angle, link side (rad).
    gauge : ndarray, shape (N,)
        Strain-gauge amplifier output (V), raw (not tared).
    command : ndarray, shape (N,)
        Motor command applied from sample k to sample k + 1 (V).
    """

    t: Array
    theta_m: Array
    gauge: Array
    command: Array

    def __post_init__(self) -> None:
        n = None
        for key in ('t', 'theta_m', 'gauge', 'command'):
            v = np.asarray(getattr(self, key), dtype=float)
            if v.ndim != 1:
                raise ConfigError(f'must be one-dimensional, got shape {v.shape}', key=key)
            if not np.all(np.isfinite(v)):
                raise ConfigError(f'{int(np.sum(~np.isfinite(v)))} non-finite samples',
                                  key=key)
            n = len(v) if n is None else n
            if len(v) != n:
                raise ConfigError(f'has {len(v)} samples, t has {n}', key=key)
            object.__setattr__(self, key, v)
        if n is None or n < 200:
            raise ConfigError(f'need at least 200 samples, got {n}', key='t')
        steps = np.diff(self.t)
        dt = float(np.median(steps))
        if dt <= 0 or np.max(np.abs(steps - dt)) > 1e-3 * dt:
            raise ConfigError(f'samples must be uniform in time: steps from {steps.min():.6g} '
                              f'to {steps.max():.6g} s', key='t')

    @property
    def dt(self) -> float:
        """Sample time (s)."""
        return float(np.median(np.diff(self.t)))


@dataclass(frozen=True)
class Estimate:
    """A value with its standard error; ``given`` when it was an input, not a fit.

    ``std`` is the standard uncertainty to use: with the method's error measured
    (:func:`method_error`) it is ``hypot(std_a, std_b)``, the regression's HAC standard error
    (type A) and the replays' type-B term; without, the HAC one (``std_a``, ``std_b`` None).
    """

    value: float
    std: float
    given: bool = False
    std_a: float | None = None
    std_b: float | None = None

    def as_dict(self) -> dict[str, Any]:
        """``{value, std}`` (``std_a``, ``std_b`` when measured; ``given: true`` for an anchor)."""
        out: dict[str, Any] = {'value': self.value, 'std': self.std}
        if self.std_b is not None:
            out['std_a'] = self.std_a
            out['std_b'] = self.std_b
        if self.given:
            out['given'] = True
        return out


@dataclass
class IdentificationResult:
    """What :func:`identify` found.

    Attributes
    ----------
    values : dict of str to Estimate
        ``natural_frequency`` (rad/s), ``damping_ratio``, ``damping`` (xi, 1/s),
        ``stiffness`` (c, N m/rad), ``payload`` (kg; the tip mass, see ``beam``),
        ``effective_payload`` (kg, the single-mass (2.41) one), ``jm`` (kg m^2) and ``nu`` (N m s),
        ``coulomb`` (N m) on the motor side, ``km`` (N m/V), ``gauge_gain`` (V per N m),
        ``gauge_per_rad`` (k_g, V/rad), ``gauge_offset`` (V).
    fit : dict
        Per regression: ``fit_percent`` 100 (1 - |y - y_hat| / |y - mean y|), ``samples``,
        ``cutoff`` (Hz).
    warnings : list of str
        Values the excitation did not make identifiable, and other doubts.
    anchor : str
        ``km`` or ``payload``.
    notes : list of str
        How a value was read (the payload's beam correction).
    beam : str
        The beam assumption (:data:`BEAMS`).
    method_error : dict or None
        What :func:`method_error` measured: ``replays`` identified, ``seed``,
        ``gauge_noise_std`` (V, the white noise the replays add) and ``mean_error`` per value
        (the replays' mean minus the identified value).  None when not measured.
    """

    values: dict[str, Estimate]
    fit: dict[str, dict[str, float]]
    warnings: list[str]
    anchor: str
    base: Platform
    notes: list[str] = field(default_factory=list)
    beam: str = 'distributed'
    method_error: dict[str, Any] | None = None

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready mapping."""
        out: dict[str, Any] = {k: v.as_dict() for k, v in self.values.items()}
        fit = {name: {k: (v if not isinstance(v, float) or math.isfinite(v) else None)
                      for k, v in d.items()} for name, d in self.fit.items()}
        out.update({'fit': fit, 'warnings': list(self.warnings), 'anchor': self.anchor,
                    'base_platform': self.base.name, 'beam': self.beam,
                    'notes': list(self.notes), 'method_error': self.method_error})
        return out
