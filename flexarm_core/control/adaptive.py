"""Adaptive PD on the payload estimate, chapter 5 (Fig. 5.9, Table 5.6).

The outer loop is the tip-error PD of :mod:`flexarm_core.control.pid` (the reading of
(4.36) that reproduces Table 5.6: no overshoot and equal settling for every payload):

    theta_rm = theta_rt + Kpe (theta_rt - theta_te) - Kve theta_te',  theta_te = theta_m - G/c

It starts on the gains of the nominal payload and, once the payload estimator of
:mod:`flexarm_core.estimation` accepts an estimate, switches to the gains for that payload,
linearly interpolated in Table 5.6 (clamped at its ends).  :func:`design_pd` computes gains
for any payload.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from flexarm_core.control.base import Array, Controller, Measurement, register
from flexarm_core.control.linear import combine, tf_block
from flexarm_core.control.motor import MOTOR_KEYS, motor_pd_from_config, MotorPD
from flexarm_core.control.pid import _base_poly
from flexarm_core.errors import ConfigError
from flexarm_core.estimation import estimator_from_config, PayloadEstimator
from flexarm_core.validate import check_keys, positive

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


DESIGN_POLE = 3.9
"""Double dominant pole (rad/s) of :func:`design_pd`, fitted to Table 5.6 (see docs)."""


def design_pd(a: float, omega0: float, sigma: float = DESIGN_POLE) -> tuple[float, float]:
    """(Kpe, Kve) putting a double closed-loop pole at s = -sigma (no overshoot).

    The loop polynomial is (s^2 + w0^2)(1 + a s)^2 + w0^2 (Kpe + Kve s); P(-sigma) = 0 and
    P'(-sigma) = 0 are linear in the gains.  sigma = 3.9 rad/s reproduces Table 5.6 within
    4 % (the thesis names the specification, Mp = 0 and ts = 1 s, not its procedure).
    """
    b = _base_poly(positive(a, 'a'), positive(omega0, 'omega0'))
    s = -positive(sigma, 'sigma')
    kv = -float(np.polyval(np.polyder(b), s))
    kp = -float(np.polyval(b, s)) - kv * s
    return kp, kv


ADAPTIVE_KEYS = MOTOR_KEYS | {'type', 'nominal_payload', 'tau', 'estimator', 'adapt',
                              'table', 'c_e'}


@register('adaptive')
class AdaptiveController(Controller):
    """PD outer loop whose gains follow the accepted payload estimate (per run of a batch)."""

    def __init__(self, inner: MotorPD, c_e: float, nominal_payload: float, tau: float,
                 estimator: PayloadEstimator | None, adapt: bool = True,
                 table: tuple[tuple[float, float, float], ...] = TABLE_5_6) -> None:
        super().__init__(inner)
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
        kp, kv = interpolate_gains(self.nominal_payload, self.table)
        self.kp = np.full(batch, float(kp))
        self.kv = np.full(batch, float(kv))
        self.payload = np.full(batch, np.nan)
        self._xd: Array | None = None
        if self.estimator is not None:
            self.estimator.reset(batch)
        self._last_state = None

    def set_payload(self, payload: Array | float) -> None:
        """Switch to the gains for ``payload`` (kg), e.g. from the payload topic."""
        m = np.broadcast_to(np.asarray(payload, dtype=float), (self.batch,))
        good = np.isfinite(m) & (m > 0)
        kp, kv = interpolate_gains(np.where(good, m, self.nominal_payload), self.table)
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
        """Keys: motor PD keys, nominal_payload (kg), tau (s), estimator (mapping), adapt."""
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
        return cls(MotorPD(pd), float(cfg.get('c_e', context.platform.link.stiffness)),
                   float(cfg.get('nominal_payload', context.platform.payload.nominal)),
                   float(cfg.get('tau', context.dt)), est, bool(cfg.get('adapt', True)),
                   table)
