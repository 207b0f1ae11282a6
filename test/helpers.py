"""Helpers for tests: frequency estimation and small simulation set-ups."""

import numpy as np


def zero_crossing_frequency(t, y):
    """Mean frequency (rad/s) from linearly interpolated upward zero crossings."""
    y = np.asarray(y) - np.mean(y)
    idx = np.nonzero((y[:-1] < 0) & (y[1:] >= 0))[0]
    tc = t[idx] - y[idx] * (t[idx + 1] - t[idx]) / (y[idx + 1] - y[idx])
    periods = np.diff(tc)
    return 2 * np.pi / np.mean(periods)


def cantilever_tip(load):
    """Tip of a clamped elastica of unit length under a tip force of fixed direction.

    ``load`` = F l^2 / (E Iz), the force perpendicular to the unloaded beam.  Solves the
    large-deflection beam phi'(s) = load (x_L - x(s)), x' = cos phi, y' = sin phi (Euler's
    elastica, Bernoulli-Euler moment-curvature) by shooting on the tip abscissa x_L.
    Returns (x, y) of the tip in units of the length.  Independent of flexarm: used to
    anchor the tip stiffness 3 E Iz / l^3 of (2.40)-(2.41) and the tip radius of (2.66).
    """
    from scipy.integrate import solve_ivp
    from scipy.optimize import brentq

    def end(x_l):
        sol = solve_ivp(lambda s, z: [np.cos(z[2]), np.sin(z[2]), load * (x_l - z[0])],
                        [0.0, 1.0], [0.0, 0.0, 0.0], rtol=1e-12, atol=1e-14)
        return sol.y[:, -1]
    x_l = brentq(lambda x: end(x)[0] - x, 0.05, 1.0, xtol=1e-15)
    x, y, _ = end(x_l)
    return float(x), float(y)
