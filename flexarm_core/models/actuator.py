"""Actuator: geared DC motor with a current amplifier, eq. (2.1)-(2.7).

Motor side (hat) and link side are related by theta = theta_hat / nr and
Gamma = nr Gamma_hat (2.2).  Written link side, (2.1) is

    Km nr V = Jm nr^2 theta_m'' + nu nr^2 theta_m' + G_coup + nr G_Coul sign(theta_m').
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from flexarm_core.platforms import Actuator


def coulomb_compensation(act: Actuator, omega_m: ArrayLike,
                         coulomb_estimate: float | None = None) -> NDArray[np.float64]:
    """Coulomb friction compensation V_Coul = G_Coul / Km sign(theta_m'), eq. (2.3).

    Parameters
    ----------
    act : Actuator
        Motor constants; ``act.coulomb`` (N m, motor side) is the default estimate.
    omega_m : array_like, shape (...)
        Motor velocity (rad/s).
    coulomb_estimate : float, optional
        Estimated Coulomb torque, motor side (N m).

    Returns
    -------
    ndarray, shape (...)
        Voltage to add to the command (V).
    """
    g = act.coulomb if coulomb_estimate is None else coulomb_estimate
    return g / act.km * np.sign(np.asarray(omega_m, dtype=float))


def coupling_compensation(act: Actuator, g_coup: ArrayLike, km: float | None = None
                          ) -> NDArray[np.float64]:
    """Coupling-torque compensation V_coup = G_coup / (Km nr), eq. (2.4).

    Parameters
    ----------
    g_coup : array_like, shape (...)
        Measured or estimated coupling torque, link side (N m).
    km : float, optional
        Motor constant used by the controller (default: the platform's).
    """
    k = act.km if km is None else km
    return np.asarray(g_coup, dtype=float) / (k * act.nr)


def motor_transfer_function(act: Actuator, km: float | None = None
                            ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Decoupled motor G_m(s) = theta_m / V = (Km/nr) / (s (Jm s + nu)), eq. (2.7).

    Returns
    -------
    num, den : ndarray
        Polynomial coefficients in descending powers of s.
    """
    k = act.km if km is None else km
    return np.array([k / act.nr]), np.array([act.jm, act.nu, 0.0])
