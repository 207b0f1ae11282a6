"""Model contract shared by every plant of chapter 2.

Shapes: a batch of ``B`` runs carries states ``x: (B, n_x)`` and inputs ``u: (B, 2)`` with
``u[:, 0]`` the motor command V (volts) and ``u[:, 1]`` a disturbance torque on the motor
shaft (N m, link side, e.g. Coulomb friction).  ``output(x, u)`` returns ``(B, n_y)`` with the
columns named by ``output_names`` (first five always :data:`OUTPUTS`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray
from scipy.linalg import expm

OUTPUTS = ('theta_m', 'theta_t', 'g_coup', 'omega_m', 'omega_t')
"""Standard outputs: motor angle (rad), tip angle (rad), coupling torque (N m),
motor velocity (rad/s), tip velocity (rad/s); all link side."""

Array = NDArray[np.float64]
Stepper = Callable[[Array, Array], Array]


@runtime_checkable
class PlantModel(Protocol):
    """What the simulator needs from a plant."""

    name: str
    n_states: int
    output_names: tuple[str, ...]

    def f(self, t: float, x: Array, u: Array) -> Array:
        """Continuous dynamics dx/dt, ``x: (..., n_x)``, ``u: (..., 2)``."""

    def output(self, x: Array, u: Array) -> Array:
        """Outputs ``(..., n_y)``."""

    def initial_state(self, theta_m: float = 0.0, theta_t: float | None = None) -> Array:
        """State at rest with the given motor and tip angles (static deflection shape)."""

    def stepper(self, dt: float) -> Stepper:
        """Return ``step(x, u) -> x_next`` advancing ``dt`` with ``u`` held (ZOH)."""


@dataclass(frozen=True)
class LinearModel:
    """Continuous linear state space ``x' = A x + B u``, ``y = C x + D u``.

    Attributes
    ----------
    name : str
        Model type, e.g. ``'single_mass'``.
    a, b, c, d : ndarray
        ``(n_x, n_x)``, ``(n_x, 2)``, ``(n_y, n_x)``, ``(n_y, 2)``.
    init_map : ndarray, shape (n_x, 2)
        Maps (theta_m, theta_t) to a state at rest (static deflection shape).
    state_names : tuple of str
    output_names : tuple of str
    info : dict
        Model constants (payload, stiffness, frequencies...).
    """

    name: str
    a: Array
    b: Array
    c: Array
    d: Array
    init_map: Array
    state_names: tuple[str, ...]
    output_names: tuple[str, ...] = OUTPUTS
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def n_states(self) -> int:
        """Number of states n_x."""
        return self.a.shape[0]

    def f(self, t: float, x: Array, u: Array) -> Array:
        """Return ``A x + B u`` for batched ``x: (..., n_x)``, ``u: (..., 2)``."""
        return x @ self.a.T + u @ self.b.T

    def output(self, x: Array, u: Array) -> Array:
        """Return ``C x + D u``, shape ``(..., n_y)``."""
        return x @ self.c.T + u @ self.d.T

    def initial_state(self, theta_m: float = 0.0, theta_t: float | None = None) -> Array:
        """State at rest with the given angles (rad); ``theta_t`` defaults to ``theta_m``."""
        tt = theta_m if theta_t is None else theta_t
        return self.init_map @ np.array([theta_m, tt], dtype=float)

    def discretize(self, dt: float) -> tuple[Array, Array]:
        """Exact zero-order-hold discretisation ``(Ad, Bd)`` at sample time ``dt`` (s)."""
        n, m = self.b.shape
        big = np.zeros((n + m, n + m))
        big[:n, :n] = self.a
        big[:n, n:] = self.b
        e = expm(big * dt)
        return e[:n, :n], e[:n, n:]

    def stepper(self, dt: float) -> Stepper:
        """Exact ZOH step ``x_next = Ad x + Bd u`` (batched)."""
        ad, bd = self.discretize(dt)
        adt, bdt = ad.T.copy(), bd.T.copy()

        def step(x: Array, u: Array) -> Array:
            return x @ adt + u @ bdt
        return step

    def frequency_response(self, s: complex | Array, output: str = 'theta_t',
                           inp: int = 0) -> Array:
        """Transfer function ``C (sI - A)^-1 B + D`` from input ``inp`` at complex ``s``."""
        k = self.output_names.index(output)
        s_arr = np.atleast_1d(np.asarray(s, dtype=complex))
        eye = np.eye(self.n_states)
        out = np.empty(s_arr.shape, dtype=complex)
        for i, si in enumerate(s_arr.flat):
            out.flat[i] = (self.c[k] @ np.linalg.solve(si * eye - self.a, self.b[:, inp])
                           + self.d[k, inp])
        return out

    def eigenvalues(self) -> Array:
        """Continuous-time poles (rad/s)."""
        return np.linalg.eigvals(self.a)


def rk4_stepper(f: Callable[[float, Array, Array], Array], dt: float,
                substeps: int) -> Stepper:
    """Classical Runge-Kutta 4 with ``substeps`` equal substeps per sample, ``u`` held."""
    h = dt / substeps

    def step(x: Array, u: Array) -> Array:
        for _ in range(substeps):
            k1 = f(0.0, x, u)
            k2 = f(0.0, x + 0.5 * h * k1, u)
            k3 = f(0.0, x + 0.5 * h * k2, u)
            k4 = f(0.0, x + h * k3, u)
            x = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        return x
    return step
