"""Adaptive PD on the payload estimate, chapter 5 (Fig. 5.9, Table 5.6).

The outer loop is the tip-error PD of :mod:`flexarm_core.control.pid` (the reading of
(4.36) that reproduces Table 5.6: no overshoot and equal settling for every payload):

    theta_rm = theta_rt + Kpe (theta_rt - theta_te) - Kve theta_te',  theta_te = theta_m - G/c

It starts on the gains of the nominal payload and, once the payload estimator of
:mod:`flexarm_core.estimation` accepts an estimate, switches to the gains for that payload,
linearly interpolated in Table 5.6 (clamped at its ends), or (``gains: design``) designed
for the estimate by :func:`design_pd` (Mp = 0, ts = 1 s: the rule behind Table 5.6).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from flexarm_core.control.base import Array, Controller, Measurement, register
from flexarm_core.control.linear import combine, tf_block
from flexarm_core.control.motor import MOTOR_KEYS, motor_pd_from_config, MotorPD
from flexarm_core.errors import ConfigError, InfeasibleError
from flexarm_core.estimation import estimator_from_config, PayloadEstimator
from flexarm_core.validate import as_float, check_keys, positive

TABLE_5_6 = ((0.02134, -0.9227, 0.003248), (0.06082, -0.7963, 0.07447),
             (0.09982, -0.6697, 0.1458), (0.15023, -0.4780, 0.2538),
             (0.19992, -0.3203, 0.3427))
"""Table 5.6: payload (kg), Kpe (-), Kve (s) for the carbon-fibre arm, a = 0.02 s."""


def interpolate_gains(payload: Array | float, table: tuple[tuple[float, float, float], ...]
                      = TABLE_5_6) -> tuple[Array, Array]:
    """(Kpe, Kve) linearly interpolated in ``table`` (clamped outside its range)."""
    tab = np.asarray(table, dtype=float)
    order = np.argsort(tab[:, 0])
    tab = tab[order]
    m = np.asarray(payload, dtype=float)
    return np.interp(m, tab[:, 0], tab[:, 1]), np.interp(m, tab[:, 0], tab[:, 2])


def settling_pole(ts: float = 1.0, tol: float = 0.02) -> float:
    """Real part sigma (rad/s) whose envelope e^(-sigma t) falls to ``tol`` at ``ts``.

    sigma = ln(1/tol) / ts: the usual 2 % settling-time rule (ts ~ 4/sigma) in its exact form;
    ts = 1 s gives ln 50 = 3.912 rad/s, the double pole of every row of Table 5.6.
    """
    ts = positive(ts, 'ts')
    tol = positive(tol, 'tol')
    if tol >= 1.0:
        raise ConfigError(f'must be in (0, 1), got {tol!r}', None, 'tol')
    return float(np.log(1.0 / tol) / ts)


DESIGN_POLE = settling_pole(1.0, 0.02)
"""ln 50 = 3.912 rad/s: the double pole of Table 5.6 (Mp = 0, ts = 1 s at 2 %)."""


def design_pd(a: float, omega0: Array | float, sigma: float | None = None, ts: float = 1.0,
              tol: float = 0.02) -> tuple[Any, Any]:
    """(Kpe, Kve) for Mp = 0 and settling time ``ts``: a double closed-loop pole at -sigma.

    The loop of the reconstructed PD on the single-mass arm has the polynomial

        P(s) = (s^2/w0^2 + 1)(1 + a s)^2 + Kpe + Kve s

    (ideal inner loop (3.3), tip estimate (2.68)).  A double real pole is the fastest
    non-oscillating pair (Mp = 0); its real part comes from the settling time,
    sigma = ln(1/tol)/ts (:func:`settling_pole`).  P(-sigma) = P'(-sigma) = 0 are linear in
    the gains:

        Kve = 2 sigma q / w0^2 - (sigma^2/w0^2 + 1) q',   Kpe = Kve sigma - (sigma^2/w0^2 + 1) q

    with q = (1 - a sigma)^2, q' = 2 a (1 - a sigma).  With a = 0.02 s, ts = 1 s and the
    frequencies Table 5.6 was computed for, this gives the table's ten gains to 0.1 %; at
    the payloads the table lists, four of its rows were computed for other masses (see
    docs/chapter5.md and :func:`recover_design`).

    Parameters
    ----------
    a : float
        Inner-loop time constant (s).
    omega0 : float or ndarray
        Natural frequency sqrt(c/(m l^2)) of the arm with the payload (rad/s), any shape.
    sigma : float, optional
        Double pole (rad/s); by default from ``ts`` and ``tol``.
    ts, tol : float
        Settling time (s) and band (fraction) of the specification.

    Returns
    -------
    (Kpe, Kve) : floats, or ndarrays of the shape of ``omega0``
        Kpe dimensionless, Kve in s.
    """
    a = positive(a, 'a')
    s = settling_pole(ts, tol) if sigma is None else positive(sigma, 'sigma')
    w = np.asarray(omega0, dtype=float)
    if not np.all(np.isfinite(w) & (w > 0)):
        raise ConfigError('must be finite and > 0', None, 'omega0')
    q = (1.0 - a * s) ** 2
    dq = 2.0 * a * (1.0 - a * s)
    r = s * s / (w * w) + 1.0
    kv = 2.0 * s * q / (w * w) - r * dq
    kp = kv * s - r * q
    if np.ndim(w) == 0:
        return float(kp), float(kv)
    return kp, kv


def recover_design(kpe: float, kve: float, a: float) -> tuple[float, float]:
    """Recover the design point of given gains.

    (omega0, sigma) for which gains (Kpe, Kve) put a double pole at -sigma: the inverse
    of :func:`design_pd`.

    P(-sigma) = 0 gives 1/w0^2 in closed form for each sigma; P'(-sigma) = 0 is then one
    equation in sigma, solved on (0, 1/a) by bracketing.

    Raises
    ------
    InfeasibleError
        If no double real pole is consistent with the gains.
    """
    from scipy.optimize import brentq
    a = positive(a, 'a')

    def inv_w2(s: float) -> float:
        q = (1.0 - a * s) ** 2
        return -(q + kpe - kve * s) / (s * s * q)

    def slope(s: float) -> float:
        q = (1.0 - a * s) ** 2
        dq = 2.0 * a * (1.0 - a * s)
        u = inv_w2(s)
        return -2.0 * s * q * u + (s * s * u + 1.0) * dq + kve

    grid = np.linspace(1e-3, (1.0 - 1e-6) / a, 4001)
    vals = np.array([slope(s) if inv_w2(s) > 0 else np.nan for s in grid])
    for i in range(len(grid) - 1):
        if np.isfinite(vals[i]) and np.isfinite(vals[i + 1]) and vals[i] * vals[i + 1] < 0:
            s = brentq(slope, grid[i], grid[i + 1], xtol=1e-14)
            return float(1.0 / np.sqrt(inv_w2(s))), float(s)
    raise InfeasibleError('double real pole', f'no double real pole in (0, 1/a) for '
                          f'Kpe = {kpe:g}, Kve = {kve:g}, a = {a:g}')


ADAPTIVE_KEYS = MOTOR_KEYS | {'type', 'nominal_payload', 'tau', 'estimator', 'adapt',
                              'table', 'c_e', 'gains', 'ts'}
GAIN_RULES = ('table', 'design')


@register('adaptive')
class AdaptiveController(Controller):
    """PD outer loop whose gains follow the accepted payload estimate (per run of a batch)."""

    node_defaults = {'a': 0.02, 'tau': 0.05, 'gains': 'table', 'ts': 1.0,
                     'compensate_coupling': True, 'km': 'thesis'}
    tunable = ('tau', 'gains', 'ts')
    sample_time_keys = ('tau',)
    uses_payload_estimate = True

    def __init__(self, inner: MotorPD, c_e: float, nominal_payload: float, tau: float,
                 estimator: PayloadEstimator | None, adapt: bool = True,
                 table: tuple[tuple[float, float, float], ...] = TABLE_5_6,
                 gains: str = 'table', design: tuple[float, float, float] | None = None
                 ) -> None:
        super().__init__(inner)
        if gains not in GAIN_RULES:
            raise ConfigError(f'must be one of {", ".join(GAIN_RULES)}, got {gains!r}', None,
                              'controller.gains')
        if gains == 'design' and design is None:
            raise ConfigError("'design' needs (a, c/l^2, ts)", None, 'controller.gains')
        self.gains = gains
        self.design = design
        self.c_e = positive(c_e, 'controller.c_e')
        self.nominal_payload = positive(nominal_payload, 'controller.nominal_payload')
        self.tau = positive(tau, 'controller.tau')
        # s / (1 + tau s) on theta_te, triangle-hold equivalent (see control.linear)
        deriv = combine([(tf_block([1.0, 0.0], [self.tau, 1.0]), [1.0, 0.0, 0.0])])
        ad, bd, cd, dd = deriv.discretize(inner.config.dt)
        self._d = (float(ad[0, 0]), float(bd[0, 0]), float(cd[0, 0]), float(dd[0, 0]))
        self.estimator = estimator
        self.adapt = adapt
        self.table = table
        self.reset(1)

    def reset(self, batch: int = 1) -> None:
        """Back to the nominal gains, estimator and filter cleared."""
        super().reset(batch)
        kp, kv = self.gains_for(self.nominal_payload)
        self.kp = np.full(batch, float(kp))
        self.kv = np.full(batch, float(kv))
        self.payload = np.full(batch, np.nan)
        self._xd: Array | None = None
        if self.estimator is not None:
            self.estimator.reset(batch)
        self._last_state = None

    def gains_for(self, payload: Array | float) -> tuple[Array, Array]:
        """(Kpe, Kve) for ``payload`` (kg, > 0): Table 5.6 interpolation or design_pd."""
        if self.gains == 'table':
            return interpolate_gains(payload, self.table)
        a, c_l2, ts = self.design
        return design_pd(a, np.sqrt(c_l2 / np.asarray(payload, dtype=float)), ts=ts)

    def set_payload(self, payload: Array | float) -> None:
        """Switch to the gains for ``payload`` (kg), e.g. from the payload topic."""
        m = np.broadcast_to(np.asarray(payload, dtype=float), (self.batch,))
        good = np.isfinite(m) & (m > 0)
        kp, kv = self.gains_for(np.where(good, m, self.nominal_payload))
        self.kp = np.where(good, kp, self.kp)
        self.kv = np.where(good, kv, self.kv)
        self.payload = np.where(good, m, self.payload)

    def motor_reference(self, meas: Measurement, ref: Array) -> Array:
        """theta_rt + Kpe (theta_rt - theta_te) - Kve d/dt theta_te (filtered)."""
        if self.estimator is not None:
            st = self.estimator.update(meas.theta_m, meas.g_coup, meas.t)
            self._last_state = st
            if self.adapt:
                new = st.accepted & ~np.isfinite(self.payload)
                if np.any(new):
                    self.set_payload(np.where(new, st.payload, np.nan))
        te = meas.theta_m - meas.g_coup / self.c_e
        ad, bd, cd, dd = self._d
        if self._xd is None:
            self._xd = bd * te / (1.0 - ad)          # at rest
        deriv = cd * self._xd + dd * te
        self._xd = ad * self._xd + bd * te
        r = float(np.asarray(ref)[..., 0]) if np.ndim(ref) == 1 else np.asarray(ref)[..., 0]
        return r + self.kp * (r - te) - self.kv * deriv

    def log_values(self, _ctrl: Any = None) -> dict[str, Array]:
        """Per-sample log: gains and estimator output."""
        out = {'kp': self.kp.copy(), 'kv': self.kv.copy(), 'payload': self.payload.copy()}
        if self._last_state is not None:
            out['estimate_mean'] = self._last_state.mean
            out['estimate_std'] = self._last_state.std
        return out

    def status(self) -> dict[str, Any]:
        """Gains in use (first run of the batch)."""
        return {'kp': float(self.kp[0]), 'kv': float(self.kv[0]),
                'payload': float(self.payload[0])}

    @classmethod
    def from_config(cls, cfg: dict[str, Any], context: Any) -> 'AdaptiveController':
        """Build from a scenario controller mapping.

        Keys: motor PD keys, nominal_payload (kg), tau (s), estimator (mapping), adapt,
        gains ('table' | 'design'), ts (s, settling time of the design), table.
        """
        check_keys(cfg, ADAPTIVE_KEYS, set(), 'controller', context.source)
        pd = motor_pd_from_config(cfg, context.platform.actuator, context.dt, context.source,
                                  context.platform.link.stiffness)
        est_cfg = cfg.get('estimator', {})
        if est_cfg is not None and not isinstance(est_cfg, dict):
            raise ConfigError('expected a mapping or null', context.source,
                              'controller.estimator')
        est = None if est_cfg is None else estimator_from_config(est_cfg, context.platform,
                                                                 context.dt)
        table = tuple(tuple(float(v) for v in row) for row in cfg.get('table', TABLE_5_6))
        link = context.platform.link
        # the inner loop's time constant: a, or the one its gains imply (3.3)-(3.4)
        a = math.sqrt(context.platform.actuator.jm / (pd.kpm * pd.km))
        ts = positive(as_float(cfg.get('ts', 1.0), 'controller.ts'), 'controller.ts')
        return cls(MotorPD(pd), float(cfg.get('c_e', link.stiffness)),
                   float(cfg.get('nominal_payload', context.platform.payload.nominal)),
                   float(cfg.get('tau', context.dt)), est, bool(cfg.get('adapt', True)),
                   table, str(cfg.get('gains', 'table')),
                   (a, link.stiffness / link.length ** 2, ts))
