"""Distributed-mass Euler-Bernoulli model, section 2.3, eq. (2.8)-(2.20).

The link obeys E Iz w'''' + rho_L y_tt = 0 (2.11) with y = theta x + w (2.10), hub inertia J
(motor, link side), point payload m_p with rotary inertia J_p.  The pseudo-pinned,
unconstrained-mode solution (Bellezza et al. 1990) separates y(x, t) = sum phi_i(x) q_i(t)
(2.8) with phi_i = A sin(lx) + B cos(lx) + C sinh(lx) + D cosh(lx) (2.14), lambda^4 =
omega^2 rho_L / (E Iz), and boundary conditions (2.16), for free vibration:

    phi(0) = 0,
    E Iz phi''(0) + J omega^2 phi'(0) = 0,
    E Iz phi''(l) - J_p omega^2 phi'(l) = 0,
    E Iz phi'''(l) + m_p omega^2 phi(l) = 0,

whose determinant is the characteristic equation solved by :func:`mode_frequencies`.  Mode
0 is the rigid rotation phi_0 = x.  With mass-normalised modes the state space (2.17)-(2.20)
is q_i'' + omega_i^2 q_i = phi_i'(0) (Gamma_m - nu theta_m'), outputs theta_m = sum
phi_i'(0) q_i, theta_t = sum phi_i(l) q_i / l (payload angle seen from the hub, as in the
lumped models) and G_coup = -E Iz sum phi_i''(0) q_i (root bending moment, what the gauges
measure).

Hub limits with zero payload: J -> inf gives clamped-free beta l = 1.8751, 4.6941, 7.8548;
J -> 0 gives pinned-free 3.9266, 7.0686, 10.2102.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq

from flexarm_core.errors import ConfigError
from flexarm_core.models.base import Array, LinearModel
from flexarm_core.models.mechanical import mechanical_model
from flexarm_core.platforms import Platform
from flexarm_core.validate import non_negative, positive


def _char_matrix(beta: float, kh: float, kp: float, mu: float) -> Array:
    """Scaled boundary-condition matrix on (A, C, D), B = -D, at beta = lambda l.

    ``kh = J/(rho l^3)``, ``kp = Jp/(rho l^3)``, ``mu = m_p/(rho l)``; ``kh = inf`` clamps.
    """
    s, c = math.sin(beta), math.cos(beta)
    ch = math.cosh(beta)
    sh = math.sinh(beta)
    b3 = beta ** 3
    if math.isinf(kh):
        row1 = [1.0, 1.0, 0.0]
    else:
        g = kh * b3
        sc = max(1.0, g)
        row1 = [g / sc, g / sc, 2.0 / sc]
    g2 = kp * b3
    row2 = [-s - g2 * c, sh - g2 * ch, (ch + c) - g2 * (sh + s)]
    g3 = mu * beta
    row3 = [-c + g3 * s, ch + g3 * sh, (sh - s) + g3 * (ch - c)]
    scale2 = max(1.0, g2) * ch
    scale3 = max(1.0, g3) * ch
    return np.array([row1, [v / scale2 for v in row2], [v / scale3 for v in row3]])


def mode_frequencies(ei: float, rho: float, length: float, hub_inertia: float,
                     tip_mass: float, tip_inertia: float, n: int,
                     beta_max: float | None = None) -> tuple[Array, Array, Array]:
    """Roots of the characteristic equation of the pseudo-pinned beam.

    Parameters
    ----------
    ei : float
        E Iz (N m^2).
    rho : float
        Linear density (kg/m).
    length : float
        l (m).
    hub_inertia : float
        J (kg m^2); ``math.inf`` for a clamped hub.
    tip_mass, tip_inertia : float
        m_p (kg) and J_p (kg m^2).
    n : int
        Number of flexible modes.

    Returns
    -------
    beta : ndarray, shape (n,)
        lambda_i l (-).
    omega : ndarray, shape (n,)
        Natural frequencies (rad/s).
    coeffs : ndarray, shape (n, 4)
        (A, B, C, D) of each mode shape (unnormalised), lambda in 1/m.
    """
    kh = hub_inertia / (rho * length ** 3)
    kp = tip_inertia / (rho * length ** 3)
    mu = tip_mass / (rho * length)

    def det(b: float) -> float:
        return float(np.linalg.det(_char_matrix(b, kh, kp, mu)))

    roots: list[float] = []
    step = 0.01
    lo = 1e-3
    f_lo = det(lo)
    limit = beta_max if beta_max is not None else (n + 2) * math.pi + 2.0
    while len(roots) < n and lo < limit * 4:
        hi = lo + step
        f_hi = det(hi)
        if f_lo == 0.0:
            roots.append(lo)
        elif f_lo * f_hi < 0.0:
            r = brentq(det, lo, hi, xtol=1e-14, rtol=1e-14, maxiter=200)
            # reject sign changes through poles of the scaling (none expected)
            if abs(det(r)) < 1e-6:
                roots.append(r)
        lo, f_lo = hi, f_hi
    if len(roots) < n:
        raise ConfigError(f'found only {len(roots)} of {n} modes', key='model.modes')
    beta = np.array(roots[:n])
    lam = beta / length
    omega = lam ** 2 * math.sqrt(ei / rho)
    coeffs = np.zeros((n, 4))
    for i, b in enumerate(beta):
        mat = _char_matrix(b, kh, kp, mu)
        _, _, vt = np.linalg.svd(mat)
        a_, c_, d_ = vt[-1]
        coeffs[i] = [a_, -d_, c_, d_]
    return beta, omega, coeffs


def _shape(coeff: Array, lam: float, x: Array, der: int) -> Array:
    a, b, c, d = coeff
    lx = lam * x
    s, co, sh, ch = np.sin(lx), np.cos(lx), np.sinh(lx), np.cosh(lx)
    if der == 0:
        v = a * s + b * co + c * sh + d * ch
    elif der == 1:
        v = a * co - b * s + c * ch + d * sh
    elif der == 2:
        v = -a * s - b * co + c * sh + d * ch
    else:
        v = -a * co + b * s + c * ch + d * sh
    return v * lam ** der


def distributed_model(platform: Platform, payload: float | None = None, modes: int = 2,
                      tip_inertia: float | None = None, damping: float = 0.0,
                      damping_mode: str = 'absolute') -> LinearModel:
    """Truncated n-mode distributed model with the motor of section 2.2.

    Parameters
    ----------
    modes : int
        Flexible modes kept (>= 1); the rigid mode is always included.
    damping : float
        Tip damping xi (1/s) on the payload, absolute or relative velocity.
    """
    if int(modes) != modes or modes < 1:
        raise ConfigError(f'must be an integer >= 1, got {modes!r}', key='model.modes')
    modes = int(modes)
    act = platform.actuator
    link = platform.link
    m = platform.payload.nominal if payload is None else positive(payload, 'payload')
    jp = (platform.payload.inertia if tip_inertia is None
          else non_negative(tip_inertia, 'tip_inertia'))
    ell = link.length
    rho = link.mass / ell
    jh = act.j_link
    beta, omega, coeffs = mode_frequencies(link.ei, rho, ell, jh, m, jp, modes)
    xg, wg = np.polynomial.legendre.leggauss(max(64, 16 * modes))
    xq = 0.5 * ell * (xg + 1.0)
    wq = 0.5 * ell * wg
    nq = modes + 1
    phi0 = np.zeros(nq)     # phi_i'(0)
    phil = np.zeros(nq)     # phi_i(l)
    dphil = np.zeros(nq)    # phi_i'(l)
    d2phi0 = np.zeros(nq)   # phi_i''(0)
    j_tot = jh + rho * ell ** 3 / 3.0 + m * ell ** 2 + jp
    norm0 = 1.0 / math.sqrt(j_tot)
    phi0[0], phil[0], dphil[0] = norm0, ell * norm0, norm0
    shapes = [xq * norm0]
    for i in range(modes):
        lam = beta[i] / ell
        co = coeffs[i]
        mass_i = (rho * np.sum(wq * _shape(co, lam, xq, 0) ** 2)
                  + jh * _shape(co, lam, np.array([0.0]), 1)[0] ** 2
                  + m * _shape(co, lam, np.array([ell]), 0)[0] ** 2
                  + jp * _shape(co, lam, np.array([ell]), 1)[0] ** 2)
        co = co / math.sqrt(mass_i)
        phi0[i + 1] = _shape(co, lam, np.array([0.0]), 1)[0]
        phil[i + 1] = _shape(co, lam, np.array([ell]), 0)[0]
        dphil[i + 1] = _shape(co, lam, np.array([ell]), 1)[0]
        d2phi0[i + 1] = _shape(co, lam, np.array([0.0]), 2)[0]
        shapes.append(_shape(co, lam, xq, 0))
    mass = np.eye(nq)
    stiff = np.diag(np.concatenate([[0.0], omega ** 2]))
    damp = act.nu_link * np.outer(phi0, phi0)
    xi = non_negative(damping, 'damping')
    if xi > 0:
        if damping_mode == 'absolute':
            damp += m * xi * np.outer(phil, phil)
        elif damping_mode == 'relative':
            dv = phil - ell * phi0
            damp += m * xi * np.outer(dv, dv)
        else:
            raise ConfigError(f"must be 'absolute' or 'relative', got {damping_mode!r}",
                              key='damping_mode')
    gpos = -link.ei * d2phi0
    gvel = np.zeros(nq)     # the modal root moment is elastic only
    # rest shapes: rigid rotation plus the static cantilever deflection under a tip force,
    # projected on the modes with the mass inner product
    wst = xq ** 2 * (3 * ell - xq) / (2 * ell ** 3)   # unit tip deflection
    init_q = np.zeros((nq, 2))
    for i in range(nq):
        sh_i = shapes[i]
        proj_rigid = (rho * np.sum(wq * sh_i * xq) + jh * phi0[i] + m * phil[i] * ell
                      + jp * dphil[i])
        proj_def = (rho * np.sum(wq * sh_i * wst) + m * phil[i] * 1.0
                    + jp * dphil[i] * 1.5 / ell)
        # y = theta_m x + (theta_t - theta_m) l w_st(x)
        init_q[i, 0] = proj_rigid - ell * proj_def
        init_q[i, 1] = ell * proj_def
    names = ['q0'] + [f'q{i + 1}' for i in range(modes)]
    info = {'payload': m, 'modes': modes, 'beta': beta.tolist(), 'omega': omega.tolist(),
            'damping': xi, 'damping_mode': damping_mode}
    return mechanical_model('distributed', mass, stiff, damp, phi0, act.torque_gain, phi0,
                            phil / ell, gpos, gvel, init_q, names, info)
