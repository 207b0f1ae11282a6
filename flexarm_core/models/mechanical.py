"""Assemble a second-order mechanical system into a :class:`LinearModel`.

``M q'' + D q' + K q = b (Km nr V + tau_d)`` with generalized coordinates ``q`` whose first
entry is the motor angle; states are ``[q, q']``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from flexarm_core.models.base import Array, LinearModel


def mechanical_model(name: str, mass: Array, stiff: Array, damp: Array, b_tau: Array,
                     torque_gain: float, motor_row: Array, tip_row: Array,
                     gpos_row: Array, gvel_row: Array, init_q: Array,
                     coord_names: list[str], info: dict[str, Any]) -> LinearModel:
    """Build the state space of ``M q'' + D q' + K q = b_tau (torque_gain V + tau_d)``.

    Parameters
    ----------
    mass, stiff, damp : ndarray, shape (n_q, n_q)
        Mass, stiffness and damping matrices.
    b_tau : ndarray, shape (n_q,)
        Generalized force of a unit motor torque.
    torque_gain : float
        Link-side torque per volt, Km nr (N m / V).
    motor_row, tip_row : ndarray, shape (n_q,)
        theta_m = motor_row . q, theta_t = tip_row . q.
    gpos_row, gvel_row : ndarray, shape (n_q,)
        Coupling torque = gpos_row . q + gvel_row . q'.
    init_q : ndarray, shape (n_q, 2)
        Maps (theta_m, theta_t) to coordinates at rest.
    """
    n = mass.shape[0]
    minv = np.linalg.inv(mass)
    a = np.zeros((2 * n, 2 * n))
    a[:n, n:] = np.eye(n)
    a[n:, :n] = -minv @ stiff
    a[n:, n:] = -minv @ damp
    b = np.zeros((2 * n, 2))
    b[n:, 0] = minv @ b_tau * torque_gain
    b[n:, 1] = minv @ b_tau
    z = np.zeros(n)
    c = np.vstack([
        np.concatenate([motor_row, z]),
        np.concatenate([tip_row, z]),
        np.concatenate([gpos_row, gvel_row]),
        np.concatenate([z, motor_row]),
        np.concatenate([z, tip_row]),
    ])
    d = np.zeros((5, 2))
    init_map = np.zeros((2 * n, 2))
    init_map[:n] = init_q
    info = {**info, 'mass_matrix': mass, 'stiffness_matrix': stiff, 'damping_matrix': damp}
    names = tuple(coord_names) + tuple(f'{s}_dot' for s in coord_names)
    return LinearModel(name=name, a=a, b=b, c=c, d=d, init_map=init_map, state_names=names,
                       info=info)
