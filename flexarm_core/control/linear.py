"""Linear outer loops: one continuous definition, used digitally and in analog simulation.

An outer loop maps ``[r, G_coup, theta_m]`` to the motor reference theta_rm through a
continuous state space (the transfer functions the thesis writes), where ``r`` is a
*reference signal* computed from the tip reference's analytic derivatives (the reference
itself, an inverted reference (3.6)/(3.8), or an offline-filtered one, Fig. 4.16).

* Digitally (ROS graph, rig) the block is discretised by the triangle-hold (first-order
  hold) equivalent, computed exactly with a matrix exponential: the controller sees its
  inputs as piecewise linear between samples, so a derivative filter s/(1 + tau s) becomes
  the backward difference for tau -> 0 and the lead filter of (4.32) keeps a sane gain
  when delta < T.  (The step-invariant ZOH equivalent would turn s/(1 + tau s) with
  tau << T into (x_k - x_{k-1})/tau, a gain T/tau too large.)
* In ``analog`` simulation the block is closed around the plant in continuous time together
  with the motor servo, reproducing the thesis' continuous simulations.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.linalg import expm
from scipy.signal import tf2ss

from flexarm_core.control.base import Array, Controller, Measurement

IN_R, IN_G, IN_M = 0, 1, 2


@dataclass(frozen=True)
class LinearOuterLoop:
    """Continuous ``x' = A x + B [r, g, theta_m]``, ``theta_rm = C x + D [r, g, theta_m]``.

    Shapes: A (n, n), B (n, 3), C (1, n), D (1, 3); n may be 0.
    """

    a: Array
    b: Array
    c: Array
    d: Array

    @property
    def n(self) -> int:
        """Number of controller states."""
        return self.a.shape[0]

    def discretize(self, dt: float) -> tuple[Array, Array, Array, Array]:
        """Triangle-hold equivalent ``(Ad, Bd, Cd, Dd)`` at ``dt`` (s), causal form.

        With x_{k+1} = Phi x_k + G1 u_k + G2 (u_{k+1} - u_k) (input linear over the sample)
        and xi = x - G2 u: xi_{k+1} = Phi xi_k + (Phi G2 + G1 - G2) u_k,
        y_k = C xi_k + (C G2 + D) u_k (Franklin, Powell & Workman).
        """
        n = self.n
        if n == 0:
            return self.a, self.b, self.c, self.d
        m = self.b.shape[1]
        big = np.zeros((n + 2 * m, n + 2 * m))
        big[:n, :n] = self.a
        big[:n, n:n + m] = self.b
        big[n:n + m, n + m:] = np.eye(m) / dt
        e = expm(big * dt)
        phi, g1, g2 = e[:n, :n], e[:n, n:n + m], e[:n, n + m:]
        return phi, phi @ g2 + g1 - g2, self.c, self.c @ g2 + self.d

    def poles(self) -> Array:
        """Controller poles (rad/s)."""
        return np.linalg.eigvals(self.a) if self.n else np.zeros(0)

    def frequency_response(self, s: complex | Array, inp: int) -> Array:
        """Transfer ``C (sI - A)^-1 B + D`` from input ``inp`` (0 r, 1 G_coup, 2 theta_m).

        ``s`` complex (rad/s), any shape; returns theta_rm per unit input, same shape.
        """
        s_arr = np.atleast_1d(np.asarray(s, dtype=complex))
        out = np.full(s_arr.shape, self.d[0, inp], dtype=complex)
        if self.n:
            eye = np.eye(self.n)
            for i, si in enumerate(s_arr.flat):
                out.flat[i] += self.c[0] @ np.linalg.solve(si * eye - self.a, self.b[:, inp])
        return out


def passthrough() -> LinearOuterLoop:
    """theta_rm = r."""
    return LinearOuterLoop(np.zeros((0, 0)), np.zeros((0, 3)), np.zeros((1, 0)),
                           np.array([[1.0, 0.0, 0.0]]))


def tf_block(num: Array, den: Array) -> tuple[Array, Array, Array, Array]:
    """Controllable state space of num(s)/den(s) (descending powers), SISO."""
    num = np.atleast_1d(np.asarray(num, dtype=float))
    den = np.atleast_1d(np.asarray(den, dtype=float))
    if len(den) == 1:
        return np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.array([[num[-1]
                                                                              / den[0]]])
    a, b, c, d = tf2ss(num, den)
    return a, b, c, d


def combine(blocks: list[tuple[tuple[Array, Array, Array, Array], Array]]) -> LinearOuterLoop:
    """Parallel sum of SISO blocks, each fed by a linear combination of the 3 inputs.

    ``blocks``: list of ((A, B, C, D), weights (3,)): theta_rm = sum_i G_i(s) (w_i . u).
    """
    n_tot = sum(blk[0].shape[0] for blk, _ in blocks)
    a = np.zeros((n_tot, n_tot))
    b = np.zeros((n_tot, 3))
    c = np.zeros((1, n_tot))
    d = np.zeros((1, 3))
    i = 0
    for (ab, bb, cb, db), w in blocks:
        k = ab.shape[0]
        w = np.asarray(w, dtype=float)
        a[i:i + k, i:i + k] = ab
        b[i:i + k] = bb @ w[None, :]
        c[0, i:i + k] = cb[0]
        d[0] += db[0, 0] * w
        i += k
    return LinearOuterLoop(a, b, c, d)


def poly_from_roots_factor(coef: float, power: int) -> Array:
    """(1 + coef s)^power, descending powers."""
    p = np.array([1.0])
    for _ in range(power):
        p = np.convolve(p, [coef, 1.0])
    return p


def polymul(*ps: Array) -> Array:
    """Product of polynomials in descending powers."""
    out = np.array([1.0])
    for p in ps:
        out = np.convolve(out, p)
    return out


def taylor_of_combination(d: Array, weights: Array) -> Array:
    """Taylor coefficients r^(k), k = 0..4, of r = sum_j w_j theta^(j) for a degree-4 path."""
    d = np.asarray(d, dtype=float)
    w = np.asarray(weights, dtype=float)
    padded = np.concatenate([d, np.zeros(d.shape[:-1] + (len(w) + 4,))], axis=-1)
    return np.stack([padded[..., k:k + len(w)] @ w for k in range(5)], axis=-1)


class LinearController(Controller):
    """Controller whose outer loop is a :class:`LinearOuterLoop`.

    Subclasses define :attr:`outer` (continuous) and :meth:`reference_weights` (r as a
    combination of theta, theta', ..., theta'''' of the tip reference).
    """

    outer: LinearOuterLoop

    def __init__(self, inner: Any, outer: LinearOuterLoop, dt: float) -> None:
        super().__init__(inner)
        self.dt = dt
        self.set_outer(outer)

    def set_outer(self, outer: LinearOuterLoop) -> None:
        """Install a new outer loop (e.g. after a gain change), keeping the state size."""
        self.outer = outer
        self._ad, self._bd, self._cd, self._dd = outer.discretize(self.dt)
        if not hasattr(self, '_x') or self._x.shape[-1] != outer.n:
            self._x = np.zeros((self.batch, outer.n))

    def reset(self, batch: int = 1) -> None:
        """Zero the controller states."""
        super().reset(batch)
        self._x = np.zeros((batch, self.outer.n))
        self._primed = False

    def reference_weights(self) -> Array:
        """Weights w_j of r = sum_j w_j theta^(j), j = 0..4."""
        return np.array([1.0, 0.0, 0.0, 0.0, 0.0])

    def reference_signal(self, ref: Array) -> Array:
        """r from the reference derivatives (..., 5)."""
        return np.asarray(ref, dtype=float) @ self.reference_weights()

    def reference_taylor(self, ref: Array) -> Array:
        """Taylor coefficients of r (5,), for the exact hold."""
        return taylor_of_combination(ref, self.reference_weights())

    def motor_reference(self, meas: Measurement, ref: Array) -> Array:
        """Digital outer loop: theta_rm_k = C x_k + D u_k, x_{k+1} = Ad x_k + Bd u_k."""
        r = self.reference_signal(ref)
        if r.shape != meas.theta_m.shape:
            r = np.broadcast_to(r, meas.theta_m.shape)
        if self.outer.n == 0:
            d = self._dd[0]
            out = d[0] * r
            if d[1]:
                out = out + d[1] * meas.g_coup
            if d[2]:
                out = out + d[2] * meas.theta_m
            return out
        u = np.empty(r.shape + (3,))        # (B, 3): r, G, theta_m (np.stack, cheaper)
        u[..., 0] = r
        u[..., 1] = meas.g_coup
        u[..., 2] = meas.theta_m
        if not getattr(self, '_primed', False):
            self._x = self._steady_xi(u)
            self._primed = True
        y = self._x @ self._cd.T + u @ self._dd.T
        self._x = self._x @ self._ad.T + u @ self._bd.T
        return y[:, 0]

    def _steady_xi(self, u: Array) -> Array:
        """Discrete state (xi) at rest for constant inputs ``u`` (B, 3)."""
        n = self.outer.n
        if n == 0:
            return np.zeros((u.shape[0], 0))
        lhs = np.eye(n) - self._ad
        if np.linalg.matrix_rank(lhs) < n:
            return np.zeros((u.shape[0], n))
        return np.linalg.solve(lhs, (u @ self._bd.T).T).T

    def steady_state(self, u: Array) -> Array:
        """Controller state at rest for constant inputs ``u`` (B, 3) (no start-up kick)."""
        n = self.outer.n
        if n == 0:
            return np.zeros((u.shape[0], 0))
        a = self.outer.a
        if np.linalg.matrix_rank(a) < n:
            return np.zeros((u.shape[0], n))
        return -np.linalg.solve(a, (u @ self.outer.b.T).T).T
