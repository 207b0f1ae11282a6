"""The deflected beam's shape, for display: the points of the link at a motor and tip angle.

The single-mass model (2.35)-(2.42) treats the link as a massless cantilever clamped at the
hub and loaded at the tip, so its deflected shape is the static shape of that cantilever,
``w(x) = w_L (3 xi^2 - xi^3) / 2`` with ``xi = x / x_L``.  The tip angle theta_t is the angle
of the line from the hub to the tip (the thesis' definition, 2.37), so the tip lies at
``L (cos theta_t, sin theta_t)`` in the base frame: in the hub's frame (rotated by theta_m)
at ``(L cos e, L sin e)`` with the deflection angle ``e = theta_t - theta_m``; the shape
runs from the hub to that point.  The beam is taken inextensible along its chord (the
foreshortening of a curved beam, of order e^2 / 10 of L, is not drawn).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray


def cantilever_shape(xi: ArrayLike) -> NDArray[np.float64]:
    """Static deflection of a tip-loaded cantilever, normalised to 1 at the tip.

    Parameters
    ----------
    xi : array_like
        Position along the beam over its length, 0 (clamped) .. 1 (tip).

    Returns
    -------
    ndarray
        ``(3 xi^2 - xi^3) / 2``, same shape as ``xi``: 0 with zero slope at the hub, 1 at
        the tip.
    """
    x = np.asarray(xi, dtype=float)
    return (3.0 * x ** 2 - x ** 3) / 2.0


def beam_points(theta_m: ArrayLike, theta_t: ArrayLike, length: float,
                n: int = 21) -> NDArray[np.float64]:
    """Points of the deflected beam in the base frame (m).

    Parameters
    ----------
    theta_m, theta_t : array_like, shape (...)
        Motor (hub) angle and tip angle (rad), broadcast together.
    length : float
        Link length L (m), > 0.
    n : int
        Points along the beam, >= 2 (the hub first, the tip last).

    Returns
    -------
    ndarray, shape (..., n, 2)
        x, y of each point (m); the last point is ``L (cos theta_t, sin theta_t)``.
    """
    if not length > 0:
        raise ValueError(f'length must be > 0 m, got {length}')
    if int(n) < 2:
        raise ValueError(f'n must be >= 2 points, got {n}')
    m, t = np.broadcast_arrays(np.asarray(theta_m, dtype=float),
                               np.asarray(theta_t, dtype=float))
    e = (t - m)[..., None]
    xi = np.linspace(0.0, 1.0, int(n))
    along = length * np.cos(e) * xi                       # hub frame
    across = length * np.sin(e) * cantilever_shape(xi)
    c, s = np.cos(m)[..., None], np.sin(m)[..., None]
    return np.stack((c * along - s * across, s * along + c * across), axis=-1)
