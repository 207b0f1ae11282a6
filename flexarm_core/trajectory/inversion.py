"""Non-causal dynamic inversion, section 3.2.2, eq. (3.5)-(3.8).

Inputs are the tip reference's analytic derivatives ``d = [theta, theta', theta'', theta''',
theta'''']`` (shape ``(..., 5)``); outputs the motor reference theta_rm (rad).

* beam inversion (3.6), F_b = G_t^-1:  theta_rm = theta'' / w0^2 + theta
* system inversion (3.8), F_s = M^-1 G_t^-1 with M(s) = 1/(a s + 1)^2:
  theta_rm = a^2/w0^2 theta'''' + 2a/w0^2 theta''' + (a^2 + 1/w0^2) theta'' + 2a theta' + theta
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from flexarm_core.errors import ConfigError
from flexarm_core.validate import non_negative, positive

INVERSIONS = ('none', 'beam', 'system')


def beam_inversion(d: ArrayLike, omega0: float) -> NDArray[np.float64]:
    """theta_rm of (3.6) from the derivatives ``d`` (..., 5) and w0 (rad/s)."""
    dd = np.asarray(d, dtype=float)
    w2 = positive(omega0, 'omega0') ** 2
    return dd[..., 0] + dd[..., 2] / w2


def system_inversion(d: ArrayLike, omega0: float, a: float) -> NDArray[np.float64]:
    """theta_rm of (3.8) from the derivatives ``d`` (..., 5), w0 (rad/s) and a (s)."""
    dd = np.asarray(d, dtype=float)
    w2 = positive(omega0, 'omega0') ** 2
    a = non_negative(a, 'a')
    return (a ** 2 / w2 * dd[..., 4] + 2 * a / w2 * dd[..., 3] + (a ** 2 + 1 / w2) * dd[..., 2]
            + 2 * a * dd[..., 1] + dd[..., 0])


def invert(d: ArrayLike, mode: str, omega0: float, a: float = 0.0) -> NDArray[np.float64]:
    """Dispatch on ``mode`` in :data:`INVERSIONS`."""
    if mode == 'none':
        return np.asarray(d, dtype=float)[..., 0]
    if mode == 'beam':
        return beam_inversion(d, omega0)
    if mode == 'system':
        return system_inversion(d, omega0, a)
    raise ConfigError(f'must be one of {INVERSIONS}, got {mode!r}', key='controller.inversion')
