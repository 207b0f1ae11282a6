"""Performance metrics of a manoeuvre (SI units).

All functions take batched histories ``(B, N)`` (or ``(N,)``) and return ``(B,)`` (or
scalars).

* ``overshoot``: largest excursion of the tip past the target, as a fraction of the move
  |target - start| (0.14 = 14 %).
* ``settling_time``: first time after which |theta_t - target| stays within 2 % of the move
  (s); ``inf`` if it never settles within the run.
* ``steady_state_error``: target - mean tip angle over the last 5 % of the run (rad).
* ``residual_vibration``: half the peak-to-peak tip oscillation after the reference has
  stopped moving, 0.5 (max - min) of theta_t over [t_ref_end, t_end] (rad).
* ``max_tracking_error``: max |theta_ref(t) - theta_t(t)| over the run (rad).
* ``peak_voltage``: max |V| (V).
* ``energy``: motor energy integral |Km nr V theta_m'| dt (J), the mechanical work of the
  motor torque (one reading of (3.31)).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


def overshoot(theta: Array, target: float, start: float) -> Array:
    """Overshoot as a fraction of the move (-)."""
    move = target - start
    if move == 0:
        return np.zeros(np.shape(theta)[:-1])
    past = (np.asarray(theta) - target) * np.sign(move)
    return np.maximum(np.max(past, axis=-1), 0.0) / abs(move)


def settling_time(t: Array, theta: Array, target: float, start: float,
                  band: float = 0.02) -> Array:
    """2 % settling time (s)."""
    th = np.atleast_2d(theta)
    tol = band * max(abs(target - start), 1e-12)
    outside = np.abs(th - target) > tol
    out = np.empty(th.shape[0])
    for b in range(th.shape[0]):
        idx = np.nonzero(outside[b])[0]
        if len(idx) == 0:
            out[b] = t[0]
        elif idx[-1] == len(t) - 1:
            out[b] = np.inf
        else:
            out[b] = t[idx[-1] + 1]
    return out if np.ndim(theta) > 1 else out[0]


def steady_state_error(theta: Array, target: float, tail: float = 0.05) -> Array:
    """Target minus the mean of the last ``tail`` fraction of samples (rad)."""
    th = np.asarray(theta)
    n = max(1, int(round(th.shape[-1] * tail)))
    return target - np.mean(th[..., -n:], axis=-1)


def residual_vibration(t: Array, theta: Array, t_end_ref: float) -> Array:
    """Half peak-to-peak of theta after ``t_end_ref`` (rad)."""
    th = np.atleast_2d(theta)
    sel = t >= t_end_ref
    if np.count_nonzero(sel) < 2:
        return np.zeros(th.shape[0]) if np.ndim(theta) > 1 else 0.0
    seg = th[:, sel]
    out = 0.5 * (seg.max(axis=1) - seg.min(axis=1))
    return out if np.ndim(theta) > 1 else out[0]


def max_tracking_error(theta_ref: Array, theta: Array) -> Array:
    """max |theta_ref - theta| (rad)."""
    return np.max(np.abs(np.asarray(theta_ref) - np.asarray(theta)), axis=-1)


def peak_voltage(v: Array) -> Array:
    """max |V| (V)."""
    return np.max(np.abs(v), axis=-1)


def motor_energy(t: Array, v: Array, omega_m: Array, torque_gain: float) -> Array:
    """integral |Km nr V omega_m| dt (J), rectangle rule consistent with the ZOH command."""
    dt = np.diff(t, append=t[-1] + (t[-1] - t[-2] if len(t) > 1 else 0.0))
    return np.sum(np.abs(torque_gain * np.asarray(v) * np.asarray(omega_m)) * dt, axis=-1)


METRIC_KEYS = ('overshoot', 'settling_time', 'steady_state_error', 'residual_vibration',
               'max_tracking_error', 'peak_voltage', 'energy')


def compute_metrics(t: Array, theta_t: Array, theta_ref: Array, command: Array,
                    omega_m: Array, target: float, start: float, t_end_ref: float,
                    torque_gain: float) -> dict[str, Array]:
    """All metrics of :data:`METRIC_KEYS` for a batch, each of shape (B,) (or scalar)."""
    return {
        'overshoot': overshoot(theta_t, target, start),
        'settling_time': settling_time(t, theta_t, target, start),
        'steady_state_error': steady_state_error(theta_t, target),
        'residual_vibration': residual_vibration(t, theta_t, t_end_ref),
        'max_tracking_error': max_tracking_error(theta_ref, theta_t),
        'peak_voltage': peak_voltage(command),
        'energy': motor_energy(t, command, omega_m, torque_gain),
    }


def to_jsonable(metrics: dict[str, Any]) -> dict[str, Any]:
    """Scalars for a single run, lists for a batch; inf becomes None."""
    out: dict[str, Any] = {}
    for k, v in metrics.items():
        arr = np.asarray(v, dtype=float)
        vals = [None if not np.isfinite(x) else float(x) for x in arr.ravel()]
        out[k] = vals[0] if arr.size == 1 else vals
    return out
