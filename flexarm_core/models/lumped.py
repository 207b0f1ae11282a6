"""Concentrated-mass models, section 2.4.

The massless beam between point masses obeys E Iz y'''' = 0 (2.21): cubic deflection per
interval (2.22) with continuity (2.23), clamped at the hub (2.24).  Instead of writing the
interval coefficients u_ij by hand for each n, the beam's stiffness matrix on the mass
coordinates (and the tip slope when the payload has rotary inertia Jp) is obtained by
inverting the cantilever's flexibility matrix, which is the same set of cubic pieces; the
Newton equations (2.27)-(2.30) then read ``M z'' = -K (z - e theta_m)`` with ``z`` the arcs
y(L_i) of (2.28).  The coupling torque (2.32) is the moment of the elastic forces about the
hub.  The motor of section 2.2 closes the model: ``J theta_m'' + nu theta_m' = Km nr V -
G_coup``.

Special cases:

* :func:`single_mass_model` - massless beam and point payload (2.35)-(2.42):
  c (theta_m - theta_t) = m l^2 theta_t'', w0^2 = 3 E Iz / (m l^3).
* :func:`two_mass_model` - beam mass half in the middle (m1 = m_b/2) and a quarter at the tip
  (m_t = m_p + m_b/4), payload inertia Jp (2.43)-(2.52).
* :func:`lumped_model` - n equal intervals, nodal lumping: m_b/n at the inner nodes,
  m_b/(2n) + m_p at the tip.  n = 2 is the two-mass model.
"""

from __future__ import annotations

import numpy as np

from flexarm_core.errors import ConfigError
from flexarm_core.models.base import Array, LinearModel
from flexarm_core.models.mechanical import mechanical_model
from flexarm_core.platforms import Platform
from flexarm_core.validate import non_negative, positive

DAMPING_MODES = ('absolute', 'relative')


def cantilever_flexibility(ei: float, positions: Array, tip_slope: bool) -> Array:
    """Flexibility matrix of a clamped-free massless beam.

    Parameters
    ----------
    ei : float
        E Iz (N m^2).
    positions : ndarray, shape (n,)
        Abscissae of the point forces, increasing, the last at the tip (m).
    tip_slope : bool
        Append the tip rotation / tip moment pair as a last coordinate.

    Returns
    -------
    ndarray, shape (n, n) or (n + 1, n + 1)
        Deflection (m) or slope (rad) per unit force (N) or moment (N m).
    """
    x = np.asarray(positions, dtype=float)
    lo = np.minimum.outer(x, x)
    hi = np.maximum.outer(x, x)
    flex = lo ** 2 * (3.0 * hi - lo) / (6.0 * ei)
    if not tip_slope:
        return flex
    tip = x[-1]
    n = len(x)
    out = np.zeros((n + 1, n + 1))
    out[:n, :n] = flex
    out[:n, n] = x ** 2 / (2.0 * ei)        # deflection at x_i from a unit tip moment
    out[n, :n] = x ** 2 / (2.0 * ei)        # tip slope from a unit force at x_i (Maxwell)
    out[n, n] = tip / ei
    return out


def _check_damping(xi: float, mode: str) -> float:
    if mode not in DAMPING_MODES:
        raise ConfigError(f'must be one of {DAMPING_MODES}, got {mode!r}', key='damping_mode')
    return non_negative(xi, 'damping')


def chain_model(name: str, platform: Platform, positions: Array, masses: Array,
                tip_inertia: float, ei: float | None = None, damping: float = 0.0,
                damping_mode: str = 'absolute', flex_stiffness: Array | None = None,
                info: dict | None = None) -> LinearModel:
    """Hub plus point masses on a massless cantilever (general model of section 2.4.1).

    Parameters
    ----------
    positions : ndarray, shape (n,)
        L_i (m), the last equal to the beam length.
    masses : ndarray, shape (n,)
        m_i (kg), each > 0.
    tip_inertia : float
        Payload rotary inertia Jp (kg m^2); 0 drops the tip-slope coordinate.
    damping : float
        Tip damping xi (1/s): force m_t xi v on the tip mass, with v the absolute tip
        velocity or its velocity relative to the rotating beam frame (``damping_mode``).
    flex_stiffness : ndarray, optional
        Override of the beam stiffness matrix on the mass coordinates.
    """
    act = platform.actuator
    xs = np.asarray(positions, dtype=float)
    ms = np.asarray(masses, dtype=float)
    if np.any(ms <= 0):
        raise ConfigError(f'every lumped mass must be > 0, got {ms.tolist()}', key='masses')
    xi = _check_damping(damping, damping_mode)
    ei_v = platform.link.ei if ei is None else ei
    has_slope = tip_inertia > 0.0
    if flex_stiffness is None:
        kf = np.linalg.inv(cantilever_flexibility(ei_v, xs, has_slope))
    else:
        kf = np.asarray(flex_stiffness, dtype=float)
    e = np.concatenate([xs, [1.0]]) if has_slope else xs.copy()
    nf = len(e)
    nq = nf + 1
    mass = np.diag(np.concatenate([[act.j_link], ms, [tip_inertia] if has_slope else []]))
    stiff = np.zeros((nq, nq))
    stiff[0, 0] = e @ kf @ e
    stiff[0, 1:] = -(kf @ e)
    stiff[1:, 0] = -(kf @ e)
    stiff[1:, 1:] = kf
    damp = np.zeros((nq, nq))
    damp[0, 0] = act.nu_link
    it = len(xs)                       # index of the tip mass in q
    lt = xs[-1]
    mt = ms[-1]
    if xi > 0:
        if damping_mode == 'absolute':
            damp[it, it] += mt * xi
        else:
            # force m_t xi (z_t' - L theta_m') on the tip; its moment reacts on the hub
            dv = np.zeros(nq)
            dv[it] = 1.0
            dv[0] = -lt
            damp += mt * xi * np.outer(dv, dv)
    b_tau = np.zeros(nq)
    b_tau[0] = 1.0
    motor_row = np.zeros(nq)
    motor_row[0] = 1.0
    tip_row = np.zeros(nq)
    tip_row[it] = 1.0 / lt
    # G_coup = torque the beam takes from the hub: J theta_m'' = Km nr V - nu theta_m' - G
    gpos = stiff[0].copy()
    gvel = damp[0].copy()
    gvel[0] -= act.nu_link
    # static shape under a tip force, scaled to the requested tip deflection
    flex = np.linalg.inv(kf)
    shape = flex[:, it - 1] / flex[it - 1, it - 1] * lt
    init_q = np.zeros((nq, 2))
    init_q[0, 0] = 1.0
    init_q[1:, 0] = e
    init_q[1:, 0] -= shape
    init_q[1:, 1] = shape
    names = ['theta_m'] + [f'z{i + 1}' for i in range(len(xs))]
    if has_slope:
        names.append('phi_t')
    model_info = {'positions': xs.tolist(), 'masses': ms.tolist(), 'tip_inertia': tip_inertia,
                  'damping': xi, 'damping_mode': damping_mode}
    model_info.update(info or {})
    model = mechanical_model(name, mass, stiff, damp, b_tau, act.torque_gain, motor_row,
                             tip_row, gpos, gvel, init_q, names, model_info)
    return model


def clamped_frequencies(model: LinearModel) -> Array:
    """Natural frequencies (rad/s) with the motor held still (theta_m as input)."""
    n = model.n_states // 2
    kf = -model.a[n + 1:, 1:n]
    return np.sort(np.sqrt(np.abs(np.linalg.eigvals(kf))))


def free_frequencies(model: LinearModel) -> Array:
    """Undamped natural frequencies (rad/s) of the whole free system, rigid mode excluded."""
    n = model.n_states // 2
    k = -model.a[n:, :n]
    w = np.sort(np.sqrt(np.abs(np.linalg.eigvals(k))))
    return w[1:]


def single_mass_model(platform: Platform, payload: float | None = None,
                      stiffness: float | None = None, damping: float = 0.0,
                      damping_mode: str = 'absolute') -> LinearModel:
    """Massless beam with a point payload, eq. (2.35)-(2.42) and (2.63).

    Parameters
    ----------
    payload : float, optional
        Tip mass m (kg); default the platform's nominal.
    stiffness : float, optional
        c (N m / rad); default 3 E Iz / l (2.38).
    damping : float
        xi (1/s) of (2.63), ``theta_t'' + xi v + w0^2 (theta_t - theta_m) = 0``.

    Notes
    -----
    States ``[theta_m, z_t, theta_m', z_t']`` with ``z_t = l theta_t``.
    w0^2 = c / (m l^2) (2.41); G_coup = c (theta_m - theta_t) (2.37).
    """
    m = platform.payload.nominal if payload is None else positive(payload, 'payload')
    ell = platform.link.length
    c = platform.link.stiffness if stiffness is None else positive(stiffness, 'stiffness')
    kf = np.array([[c / ell ** 2]])
    model = chain_model('single_mass', platform, np.array([ell]), np.array([m]), 0.0,
                        damping=damping, damping_mode=damping_mode, flex_stiffness=kf,
                        info={'payload': m, 'stiffness': c,
                              'omega0': float(np.sqrt(c / (m * ell ** 2)))})
    return model


def two_mass_model(platform: Platform, payload: float | None = None,
                   tip_inertia: float | None = None, damping: float = 0.0,
                   damping_mode: str = 'absolute') -> LinearModel:
    """Beam mass in its middle and payload inertia, section 2.4.3, eq. (2.43)-(2.52).

    m1 = m_b / 2 at l/2, m_t = m_p + m_b / 4 at l, payload rotary inertia Jp.
    """
    return lumped_model(platform, payload, 2, tip_inertia, damping, damping_mode,
                        name='two_mass')


def lumped_model(platform: Platform, payload: float | None = None, n: int = 2,
                 tip_inertia: float | None = None, damping: float = 0.0,
                 damping_mode: str = 'absolute', name: str = 'lumped') -> LinearModel:
    """General n-mass model of section 2.4.1 (2.21)-(2.32), n equal intervals.

    Parameters
    ----------
    n : int
        Number of point masses (>= 1); node i at i l / n carries m_b / n, the tip node
        m_b / (2n) + m_p.
    tip_inertia : float, optional
        Jp (kg m^2); default the platform's ``payload.inertia``.
    """
    if int(n) != n or n < 1:
        raise ConfigError(f'must be an integer >= 1, got {n!r}', key='model.masses')
    n = int(n)
    m = platform.payload.nominal if payload is None else positive(payload, 'payload')
    jp = (platform.payload.inertia if tip_inertia is None
          else non_negative(tip_inertia, 'tip_inertia'))
    ell = platform.link.length
    mb = platform.link.mass
    xs = ell * np.arange(1, n + 1) / n
    ms = np.full(n, mb / n)
    ms[-1] = mb / (2 * n) + m
    return chain_model(name, platform, xs, ms, jp, damping=damping, damping_mode=damping_mode,
                       info={'payload': m, 'n_masses': n})
