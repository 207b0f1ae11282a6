"""Two-mass model driven by the motor angle, eq. (2.46)-(2.52), in closed form.

States ``[theta_1, theta_t, theta_g, theta_1', theta_t', theta_g']``, input theta_m, with
gamma = E I / (Jp l), rho = E I / (m_t l^3), delta = E I / (m1 l^3) (2.47).  The matrix and the
transfer functions below were re-derived (sympy, from the cubic beam pieces of section
2.4.1) and agree with the printed (2.46), (2.48)-(2.50) except for two misprints of the
text: the third row of (2.46) carries gamma, not delta, and the constant of the numerator of
(2.49) is 384 gamma delta, not 364.  (2.52) as printed does not tend to (2.37) in the limit;
the coupling torque of (2.51), G_coup = Jp theta_g'' + m1 (l/2)^2 theta_1'' + m_t l^2
theta_t'', gives the numerator used here, which does.
"""

from __future__ import annotations

import numpy as np

from flexarm_core.models.base import Array
from flexarm_core.validate import positive


def two_mass_constants(ei: float, length: float, m1: float, mt: float, jp: float
                       ) -> tuple[float, float, float]:
    """Return (gamma, rho, delta) of (2.47) in 1/s^2."""
    return (ei / (positive(jp, 'jp') * length), ei / (positive(mt, 'mt') * length ** 3),
            ei / (positive(m1, 'm1') * length ** 3))


def two_mass_state_space(gamma: float, rho: float, delta: float) -> tuple[Array, Array]:
    """(A, B) of (2.46); A is 6 x 6, B is 6 x 1 (input theta_m)."""
    k = np.array([[-192 * delta, 192 * delta, -48 * delta],
                  [48 * rho, -60 * rho, 18 * rho],
                  [-12 * gamma, 18 * gamma, -7 * gamma]])
    a = np.zeros((6, 6))
    a[:3, 3:] = np.eye(3)
    a[3:, :3] = k
    b = np.zeros((6, 1))
    b[3:, 0] = [48 * delta, -6 * rho, gamma]
    return a, b


def two_mass_transfer_functions(gamma: float, rho: float, delta: float, ei: float = 1.0,
                                length: float = 1.0) -> dict[str, tuple[Array, Array]]:
    """Numerators and the common denominator of (2.48)-(2.50) and (2.52).

    Returns
    -------
    dict
        ``{'theta_1', 'theta_t', 'theta_g', 'g_coup'} -> (num, den)``, coefficients in
        descending powers of s; ``g_coup`` is per unit theta_m in N m/rad (uses ``ei`` and
        ``length``).
    """
    g, r, d = gamma, rho, delta
    den = np.array([1.0, 0.0, 7 * g + 60 * r + 192 * d, 0.0,
                    96 * g * r + 768 * g * d + 2304 * r * d, 0.0, 2304 * g * d * r])
    n1 = 48 * d * np.array([1.0, 0.0, 6 * g + 36 * r, 0.0, 48 * g * r])
    nt = -6 * r * np.array([1.0, 0.0, 4 * g - 192 * d, 0.0, -384 * g * d])
    ng = g * np.array([1.0, 0.0, -(48 * r + 384 * d), 0.0, 2304 * r * d])
    nc = ei / length * np.array([7.0, 0.0, 48 * g + 768 * d + 384 * r, 0.0,
                                 576 * g * r + 2304 * (g * d + d * r), 0.0, 0.0])
    return {'theta_1': (n1, den), 'theta_t': (nt, den), 'theta_g': (ng, den),
            'g_coup': (nc, den)}
