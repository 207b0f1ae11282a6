"""Sensor models: motor encoder and the half-bridge strain gauge at the beam root.

Strain gauge (section 2.6.2): two active gauges on opposite faces of the rod form a half
bridge, so the bridge output is ``V_exc GF eps / 2`` with surface strain
``eps = M (d/2) / (E Iz)`` for root bending moment ``M = G_coup``.  The amplifier multiplies
by ``G_amp``; a tare offset may be present.  The gauge noise is specified as an equivalent
coupling torque (N m), as the thesis quotes it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from flexarm_core.platforms import Platform
from flexarm_core.validate import as_float, non_negative, positive

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Encoder:
    """Incremental encoder with ``resolution`` rad per count (link side); 0 = ideal."""

    resolution: float = 0.0

    def __post_init__(self) -> None:
        non_negative(self.resolution, 'encoder.resolution')

    def measure(self, theta: ArrayLike) -> Array:
        """Quantised angle (rad)."""
        th = np.asarray(theta, dtype=float)
        if self.resolution == 0.0:
            return th
        return np.round(th / self.resolution) * self.resolution


@dataclass(frozen=True)
class StrainGauge:
    """Half-bridge gauge and amplifier: ``raw = gain * G_coup + offset`` (V).

    Attributes
    ----------
    gain : float
        Volts per N m of coupling torque, ``G_amp V_exc GF d / (4 E Iz)``.
    offset : float
        Bridge offset (V) before tare.
    noise_std : float
        Noise as equivalent torque (N m).
    """

    gain: float
    offset: float = 0.0
    noise_std: float = 0.0

    def __post_init__(self) -> None:
        positive(self.gain, 'strain_gauge.gain')
        as_float(self.offset, 'strain_gauge.offset')
        non_negative(self.noise_std, 'strain_gauge.noise_std')

    @classmethod
    def for_platform(cls, platform: Platform, noise_std: float | None = None,
                     offset: float = 0.0) -> 'StrainGauge':
        """Gauge constants from the platform's link and sensors."""
        s, link = platform.sensors, platform.link
        gain = (s.amplifier_gain * s.bridge_excitation * s.gauge_factor * link.diameter
                / (4.0 * link.ei))
        std = s.strain_noise_std if noise_std is None else noise_std
        return cls(gain=gain, offset=offset, noise_std=std)

    def raw(self, g_coup: ArrayLike, noise: ArrayLike | None = None) -> Array:
        """Amplifier output (V) for torque ``g_coup`` (N m) plus ``noise`` (N m)."""
        g = np.asarray(g_coup, dtype=float)
        if noise is not None:
            g = g + np.asarray(noise, dtype=float)
        return self.gain * g + self.offset


@dataclass(frozen=True)
class StrainCalibration:
    """Raw gauge volts to coupling torque: ``G = (raw - offset) / gain`` (N m)."""

    gain: float
    offset: float = 0.0

    def __post_init__(self) -> None:
        positive(self.gain, 'calibration.gain')
        as_float(self.offset, 'calibration.offset')

    def torque(self, raw: ArrayLike) -> Array:
        """Coupling torque (N m) from the raw reading (V)."""
        return (np.asarray(raw, dtype=float) - self.offset) / self.gain

    def tared(self, raw_at_rest: ArrayLike) -> 'StrainCalibration':
        """Calibration whose offset is the mean raw reading at rest (zero torque)."""
        return StrainCalibration(self.gain, float(np.mean(raw_at_rest)))
