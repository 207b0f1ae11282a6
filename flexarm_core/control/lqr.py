"""Discrete LQR state feedback with a steady-state Kalman filter: the ``lqr`` controller.

The other peer of the thesis' controllers (issue 15), as in the Quanser flexible-link labs:
the single-mass model (2.35)-(2.42) of the platform at ``design_payload`` (state
x = [theta_m, z_t, theta_m', z_t'], z_t = l theta_t, input V), discretised by zero-order
hold at the sample time (python-control ``c2d``), and

* the regulator u = u_ff - K (x_hat - x_ref), K from ``control.dlqr`` for the cost
  sum q_tip (theta_t - theta_rt)^2 + q_deflection (theta_m - theta_t)^2 +
  q_velocity theta_m'^2 + r V^2 (SI units);
* with ``q_integral`` > 0, integral action (the servo LQR): the state is augmented with
  w_k, the sum of dt (theta_r - theta_t,meas), and the cost with q_integral w^2; u gets
  - k_w w.  The tip is measured, not estimated: theta_t,meas = theta_m - G_coup / c (the
  encoder and the gauge, c = 3 E Iz / l (2.38)), so a constant torque on the shaft (that
  the Kalman model does not have, and so biases its estimate) leaves no steady-state tip
  error;
* the reference state and feedforward of the model's exact inversion for the tip to follow
  theta_r (3.6)-(3.8): theta_m = theta_r + theta_r''/w0^2, G_coup = m l^2 theta_r'',
  u_ff = (J theta_m'' + nu theta_m' + m l^2 theta_r'')/(Km nr) (link side; derivatives of
  the reference up to the snap);
* the current-estimate Kalman filter on the encoder and the gauge torque, gain
  M = P C^T (C P C^T + R)^-1 from ``control.dlqe`` (process noise on V of variance
  ``process_noise`` V^2 and on the tip velocity of variance ``tip_noise`` (m/s)^2 per sample,
  measurement noise encoder_resolution^2/12 rad^2 and ``gauge_std``^2 N^2 m^2, by default
  the gauge noise the scenario simulates).

Digital only (``inner_loop: analog`` is refused): the command is the state feedback, no
motor-angle loop.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from flexarm_core.control.base import Array, Controller, Measurement, register
from flexarm_core.control.motor import MOTOR_KEYS, motor_pd_from_config, MotorPD
from flexarm_core.errors import ConfigError
from flexarm_core.validate import check_keys, non_negative, positive

GAUGE_STD_FLOOR = 1e-3
"""N m: the Kalman filter's gauge noise when neither the mapping nor the scenario gives one."""

LQR_KEYS = MOTOR_KEYS | {'type', 'q_tip', 'q_deflection', 'q_velocity', 'r', 'process_noise',
                         'tip_noise', 'gauge_std', 'design_payload', 'q_integral'}


def design_lqr(platform: Any, payload: float, dt: float, q_tip: float = 1e3,
               q_deflection: float = 1e3, q_velocity: float = 1.0, r: float = 1.0,
               process_noise: float = 1e-2, gauge_std: float = 1e-3, tip_noise: float = 1e-4,
               km: float | None = None, q_integral: float = 0.0) -> dict[str, Array]:
    """Regulator and Kalman gains for the single-mass model at ``payload`` (kg).

    ``q_integral`` (1/(rad^2 s^2)) > 0 adds integral action: ``k`` is then the state part
    of the gain of the augmented system [x; w], w_{k+1} = w_k - dt theta_t (about the
    reference), and ``k_w`` its integral part (0 without).

    Returns
    -------
    dict
        ``ad`` (4, 4), ``bd`` (4,), ``c`` (2, 4) rows theta_m and G_coup, ``k`` (4,) the
        LQR gain, ``m`` (4, 2) the current-estimate Kalman gain, ``refmap`` (4, 5) the
        reference state from the reference's derivatives (x_ref = refmap @ ref), ``ff`` (5,)
        the feedforward weights on them (V), ``poles`` (4,) of the regulated loop
        (discrete), ``observer_poles`` (4,).
    """
    import control

    from flexarm_core.models.lumped import single_mass_model
    model = single_mass_model(platform, payload)
    if km is not None and km != platform.actuator.km:
        model = _with_km(model, platform.actuator, km)
    names = model.output_names
    c_all = model.c
    csys = control.ss(model.a, model.b[:, :1], c_all, np.zeros((c_all.shape[0], 1)))
    dsys = control.c2d(csys, dt, 'zoh')
    ad, bd = np.asarray(dsys.A), np.asarray(dsys.B)
    ct, cm = c_all[names.index('theta_t')], c_all[names.index('theta_m')]
    cw, cg = c_all[names.index('omega_m')], c_all[names.index('g_coup')]
    q = (q_tip * np.outer(ct, ct) + q_deflection * np.outer(cm - ct, cm - ct)
         + q_velocity * np.outer(cw, cw))
    k_w = 0.0
    if q_integral > 0:
        # the servo LQR: w_{k+1} = w_k + dt (theta_r - theta_t) appended to the state
        aa = np.block([[ad, np.zeros((4, 1))], [-dt * ct[None, :], np.ones((1, 1))]])
        ba = np.vstack([bd, np.zeros((1, 1))])
        qa = np.zeros((5, 5))
        qa[:4, :4], qa[4, 4] = q, q_integral
        ka, _s, poles = control.dlqr(aa, ba, qa, np.array([[r]]))
        k, k_w = np.asarray(ka)[:, :4], -float(np.asarray(ka)[0, 4])
    else:
        k, _s, poles = control.dlqr(ad, bd, q, np.array([[r]]))
    c = np.vstack([cm, cg])
    res = platform.sensors.encoder_resolution
    rn = np.diag([res ** 2 / 12, gauge_std ** 2])
    # process noise: on V (variance process_noise) and on the tip velocity (tip_noise, the
    # beam's unmodelled forces): without the latter the filter barely corrects the mode and
    # an off-design payload leaves it ringing
    qn = process_noise * (bd @ bd.T) + tip_noise * np.diag([0.0, 0.0, 0.0, 1.0])
    _l, p, obs = control.dlqe(ad, np.eye(4), c, qn, rn)
    m = p @ c.T @ np.linalg.inv(c @ p @ c.T + rn)
    # the exact inversion of the model for the tip to follow theta_r (3.6)-(3.8):
    # theta_m = theta_r + theta_r(2)/w0^2, G_coup = m l^2 theta_r(2), so the reference state
    # is [theta_r + theta_r(2)/w0^2, l theta_r, theta_r(1) + theta_r(3)/w0^2, l theta_r(1)]
    # (theta_r(j): j-th derivative) and V = (J theta_m(2) + nu theta_m(1) + m l^2
    # theta_r(2)) / (Km nr), link side
    act, ell = platform.actuator, platform.link.length
    w2 = model.info['omega0'] ** 2
    refmap = np.array([[1.0, 0.0, 1 / w2, 0.0, 0.0],
                       [ell, 0.0, 0.0, 0.0, 0.0],
                       [0.0, 1.0, 0.0, 1 / w2, 0.0],
                       [0.0, ell, 0.0, 0.0, 0.0]])
    kt = (act.km if km is None else km) * act.nr
    ff = np.array([0.0, act.nu_link, act.j_link + payload * ell ** 2, act.nu_link / w2,
                   act.j_link / w2]) / kt
    return {'ad': ad, 'bd': bd[:, 0], 'c': c, 'k': np.asarray(k)[0], 'm': m, 'refmap': refmap,
            'ff': ff, 'poles': np.asarray(poles), 'observer_poles': np.asarray(obs),
            'k_w': k_w, 'stiffness': float(platform.link.stiffness)}


def _with_km(model: Any, act: Any, km: float) -> Any:
    """The model with the voltage column scaled to another motor constant."""
    from dataclasses import replace
    b = model.b.copy()
    b[:, 0] *= km / act.km
    return replace(model, b=b)


@register('lqr')
class LqrController(Controller):
    """LQR on the Kalman estimate of the single-mass state, with rigid-body feedforward."""

    node_defaults = {'q_tip': 1e3, 'q_deflection': 1e3, 'q_velocity': 1.0, 'r': 1.0,
                     'process_noise': 1e-2, 'tip_noise': 1e-4, 'gauge_std': 0.0,
                     'design_payload': 0.0, 'q_integral': 0.0, 'km': 'thesis'}
    tunable = ('q_tip', 'q_deflection', 'q_velocity', 'r', 'process_noise', 'tip_noise',
               'gauge_std', 'design_payload', 'q_integral')

    def __init__(self, inner: MotorPD, gains: dict[str, Array], settings: dict[str, float]
                 ) -> None:
        super().__init__(inner)
        self.gains = gains
        self.settings = settings
        self._x: Array | None = None
        self._u: Array | None = None
        self._w: Array | None = None
        self.dt = float(settings.get('dt', 0.0))

    def reset(self, batch: int = 1) -> None:
        """Forget the estimate."""
        super().reset(batch)
        self._x = None
        self._u = None
        self._w = None

    def motor_reference(self, meas: Measurement, ref: Array) -> Array:
        """The reference position (what theta_m should follow), shape (B,)."""
        r = np.asarray(ref, dtype=float)[..., 0]
        return np.broadcast_to(r, meas.theta_m.shape).astype(float)

    def command(self, meas: Measurement, ref: Array) -> Array:
        """V = u_ff - K (x_hat - x_ref), after the Kalman update with this sample, (B,)."""
        g = self.gains
        r = np.asarray(ref, dtype=float)
        if r.ndim == 1:
            r = np.broadcast_to(r, meas.theta_m.shape + (r.shape[-1],))
        y = np.stack([meas.theta_m, meas.g_coup], axis=-1)              # (B, 2)
        if self._x is None:
            # start at rest where the encoder says, the beam undeflected
            rest = np.zeros((meas.theta_m.shape[0], 5))
            rest[:, 0] = meas.theta_m
            self._x = rest @ g['refmap'].T
            self._u = np.zeros(meas.theta_m.shape)
        else:
            self._x = self._x @ g['ad'].T + self._u[:, None] * g['bd'][None, :]
        self._x = self._x + (y - self._x @ g['c'].T) @ g['m'].T
        x_ref = r @ g['refmap'].T
        u = r @ g['ff'] - (self._x - x_ref) @ g['k']
        if g['k_w']:
            # integral of the measured tip error (encoder and gauge), up to this sample
            tip = meas.theta_m - meas.g_coup / g['stiffness']
            if self._w is None:
                self._w = np.zeros(meas.theta_m.shape)
            u = u + g['k_w'] * self._w
            self._w = self._w + self.dt * (r[:, 0] - tip)
        self._u = u
        self.last_theta_rm = r[:, 0].copy()
        return u

    def status(self) -> dict[str, Any]:
        """Gains and the loop's poles."""
        g = self.gains
        return {**self.settings, 'k': g['k'].tolist(),
                'spectral_radius': float(np.max(np.abs(g['poles'])))}

    @classmethod
    def from_config(cls, cfg: dict[str, Any], context: Any) -> 'LqrController':
        """Build from a scenario controller mapping.

        Keys: motor keys (km, a), q_tip, q_deflection, q_velocity, r, process_noise (V^2),
        tip_noise ((m/s)^2), q_integral (1/(rad^2 s^2); 0: no integral action), gauge_std
        (N m; 0: the scenario's gauge noise,
        ``context.gauge_noise``, else :data:`GAUGE_STD_FLOOR`), design_payload (kg; 0: the
        scenario's payload).
        """
        check_keys(cfg, LQR_KEYS, set(), 'controller', context.source)
        if cfg.get('inner_loop', 'digital') != 'digital':
            raise ConfigError('the lqr controller runs digital only (its command is the state '
                              'feedback)', context.source, 'controller.inner_loop')
        # (the motor PD is kept for the interface and the stop; the command is the LQR's)
        pd_cfg = cfg if any(k in cfg for k in ('a', 'kpm', 'vp')) else {**cfg, 'a': 0.02}
        pd = motor_pd_from_config(pd_cfg, context.platform.actuator, context.dt,
                                  context.source, context.platform.link.stiffness)
        try:
            s = {'q_tip': positive(cfg.get('q_tip', 1e3), 'controller.q_tip'),
                 'q_deflection': non_negative(cfg.get('q_deflection', 1e3),
                                              'controller.q_deflection'),
                 'q_velocity': non_negative(cfg.get('q_velocity', 1.0), 'controller.q_velocity'),
                 'r': positive(cfg.get('r', 1.0), 'controller.r'),
                 'process_noise': positive(cfg.get('process_noise', 1e-2),
                                           'controller.process_noise'),
                 'gauge_std': non_negative(cfg.get('gauge_std', 0.0), 'controller.gauge_std'),
                 'tip_noise': non_negative(cfg.get('tip_noise', 1e-4), 'controller.tip_noise'),
                 'q_integral': non_negative(cfg.get('q_integral', 0.0),
                                            'controller.q_integral')}
            m = non_negative(cfg.get('design_payload', 0.0), 'controller.design_payload')
        except ConfigError as exc:
            raise ConfigError(str(exc), context.source) from None
        s['design_payload'] = m or context.payload
        # 0: the gauge noise the scenario simulates (the filter matched to its sensor), or
        # GAUGE_STD_FLOOR for a noise-free run (the gauge channel of R must not be 0)
        s['gauge_std'] = s['gauge_std'] or (getattr(context, 'gauge_noise', 0.0)
                                            or GAUGE_STD_FLOOR)
        gains = design_lqr(context.platform, s['design_payload'], context.dt, s['q_tip'],
                           s['q_deflection'], s['q_velocity'], s['r'], s['process_noise'],
                           s['gauge_std'], s['tip_noise'], pd.km, s['q_integral'])
        s['dt'] = context.dt
        return cls(MotorPD(pd), gains, s)
