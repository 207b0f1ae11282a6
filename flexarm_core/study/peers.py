"""The comparison study: the thesis' controllers against input shaping and LQR (issue 15).

Every controller is designed at the carbon-fibre arm's nominal payload (60.82 g) and run on
the same manoeuvre, 1 rad in 1 s on the (9, 1600) trajectory of chapter 3, across eight
payloads from 21.34 to 199.92 g, with the thesis' gauge noise (strain variance 1e-5, N^2 m^2,
chapter 5) and several noise seeds, through the rig's +-2 V command range, as 2 ms digital
loops on the single-mass model (2.35)-(2.42).  One batched simulation per controller.

Metrics per run (SI units; :mod:`flexarm_core.metrics`, :data:`DEFINITIONS`): 2 % settling
time, overshoot, residual vibration (half peak-to-peak of the tip after the controller's own
move ends, and from 1 s after it: the reference's end, plus the shaper's duration for an
input-shaped reference, :meth:`Controller.reference_delay`), peak |V|, motor energy, and the
command noise: the RMS of the command's part above 20 Hz (a 2nd-order Butterworth high-pass
run forwards and backwards, scipy.signal), what the gauge noise puts on the motor.  A
controller whose peak command reaches the rig's limit at the nominal payload is run once
more without gauge noise, so the page can say whether the noise or the move saturates it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from flexarm_core.metrics import residual_vibration

NOMINAL = 0.06082
"""kg: the design payload of every controller."""

STRAIN_VARIANCE = 1e-5
"""N^2 m^2: the gauge noise of the runs (chapter 5, Table 5.7), white, one draw per sample."""

PAYLOADS = (0.02134, 0.04, 0.06082, 0.08, 0.09982, 0.125, 0.15023, 0.19992)
"""kg: the payloads of the study (Table 5.1's five and three between)."""

MOTOR = {'compensate_coupling': True, 'km': 'thesis'}

SI_BAND = 1.0
"""The SI shaper's band: V <= 5 % over 0.5-1.5 times the design mode (the carbon arm's mode
at 199.92 g is 0.55 times the 60.82 g one, at 21.34 g 1.69 times)."""
Q_INTEGRAL = 1e3
"""1/(rad^2 s^2): the integral weight of the servo LQR."""

CONTROLLERS: dict[str, tuple[str, dict[str, Any]]] = {
    # name: (family, controller mapping)
    'open-loop inversion': ('thesis', {'type': 'open_loop', 'a': 0.00888,
                                       'inversion': 'system', 'payload': NOMINAL}),
    'PD (Table 5.6 at 60.82 g)': ('thesis', {'type': 'pid', 'a': 0.02, 'kp': -0.7963,
                                             'kv': 0.07447, 'tau': 0.05}),
    'robust': ('thesis', {'type': 'robust', 'a': 0.02, 'beta': 0.026, 'mu': 0.6}),
    'adaptive': ('thesis', {'type': 'adaptive', 'a': 0.02, 'tau': 0.05,
                            'estimator': {'model': 'single_mass', 'wf': 10.0}}),
    'wave (force)': ('thesis', {'type': 'wave', 'mode': 'force', 'a': 0.02,
                                'model_payload': NOMINAL}),
    'shaped zv': ('peer', {'type': 'shaped', 'shaper': 'zv', 'a': 0.02,
                           'design_payload': NOMINAL}),
    'shaped zvd': ('peer', {'type': 'shaped', 'shaper': 'zvd', 'a': 0.02,
                            'design_payload': NOMINAL}),
    'shaped ei': ('peer', {'type': 'shaped', 'shaper': 'ei', 'a': 0.02,
                           'design_payload': NOMINAL}),
    'shaped si': ('peer', {'type': 'shaped', 'shaper': 'si', 'insensitivity': SI_BAND,
                           'a': 0.02, 'design_payload': NOMINAL}),
    'lqr': ('peer', {'type': 'lqr', 'design_payload': NOMINAL}),
    'lqr + integral': ('peer', {'type': 'lqr', 'design_payload': NOMINAL,
                                'q_integral': Q_INTEGRAL}),
}

DISTRIBUTED_CONTROLLERS = {
    **CONTROLLERS,
    'shaped zvd (2 modes)': ('peer', {'type': 'shaped', 'shaper': 'zvd', 'modes': 2, 'a': 0.02,
                                      'design_payload': NOMINAL}),
}
"""The controllers on the distributed beam (two modes): the study's and the two-mode shaper
(one ZVD per closed-loop mode of the distributed model, convolved)."""
DISTRIBUTED = {'type': 'distributed', 'modes': 2}
"""The distributed plant of the study's second carbon section (models.distributed_model)."""

GLASS_NOMINAL = 0.04376
"""kg: the glass-fibre arm's nominal payload (Table 2.6), its controllers' design payload."""
GLASS_PAYLOADS = (0.04376, 0.06, 0.075, 0.088, 0.101)
"""kg: the glass-fibre arm's payload range of its platform file, five points."""
METRICS = ('settling_time', 'overshoot', 'residual_vibration', 'residual_after_1s',
           'peak_voltage', 'energy', 'command_noise')
DESIGN_KEYS = ('payload', 'model_payload', 'design_payload')
"""The keys of a controller mapping that name the payload it is designed at."""


def designed_at(payload: float, names: tuple[str, ...],
                controllers: dict[str, tuple[str, dict[str, Any]]] | None = None
                ) -> dict[str, tuple[str, dict[str, Any]]]:
    """The study's controllers ``names``, designed at ``payload`` (kg) instead."""
    chosen = CONTROLLERS if controllers is None else controllers
    return {n: (fam, {k: (payload if k in DESIGN_KEYS else v) for k, v in cfg.items()})
            for n, (fam, cfg) in chosen.items() if n in names}


GLASS_CONTROLLERS = designed_at(GLASS_NOMINAL, (
    'open-loop inversion', 'wave (force)', 'shaped zv', 'shaped zvd', 'shaped ei', 'shaped si',
    'lqr', 'lqr + integral'))
"""The glass arm's controllers: those whose design follows from the platform (the PD of
Table 5.6, the adaptive PD's table and the robust gains are the carbon rig's)."""

DEFINITIONS = {
    'settling_time': 'the first time after which the tip stays within 2 % of the move of its '
                     'target to the end of the run ("never" if it leaves the band in the last '
                     'sample)',
    'overshoot': 'the largest excursion of the tip past the target, in % of the move',
    'residual_vibration': "half the peak-to-peak tip angle from the end of the controller's "
                          "own move to the end of the run: the reference's end, plus the "
                          "shaper's duration for an input-shaped reference",
    'residual_after_1s': 'the same from 1 s after the end of its own move',
    'peak_voltage': 'the largest |V| applied (the rig clips at ±2 V)',
    'energy': 'the motor energy, the integral of |Km nr V dtheta_m/dt| over the run',
    'command_noise': 'the RMS of the command above 20 Hz (a 2nd-order Butterworth high-pass, '
                     'run forwards and backwards): what the gauge noise puts on the motor',
}
"""The metrics as the page states them (:mod:`flexarm_core.metrics`, :func:`command_noise`)."""

UNITS = {'settling_time': 's', 'overshoot': '%', 'residual_vibration': 'rad',
         'residual_after_1s': 'rad', 'peak_voltage': 'V', 'energy': 'J',
         'command_noise': 'V'}


@dataclass
class StudyResult:
    """The study's numbers.

    Attributes
    ----------
    payloads : tuple of float
        kg, shape (P,).
    seeds : int
    metrics : dict
        controller name -> metric name -> ndarray (P, seeds).
    responses : dict
        controller name -> (t (N,), tip angle at the nominal payload, first seed (N,)).
    reference : ndarray, shape (N,)
    families : dict
        controller name -> 'thesis' or 'peer'.
    """

    payloads: tuple[float, ...]
    seeds: int
    nominal: float = NOMINAL
    platform: str = 'carbon_fibre'
    command_delay: int = 0
    metrics: dict[str, dict[str, np.ndarray]] = field(default_factory=dict)
    responses: dict[str, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)
    reference: np.ndarray | None = None
    families: dict[str, str] = field(default_factory=dict)
    move_delay: dict[str, float] = field(default_factory=dict)
    """controller name -> s its own move ends after the reference's end."""
    noise_free: dict[str, dict[str, float]] = field(default_factory=dict)
    """controller name -> metric -> value at the nominal payload without gauge noise, for
    each controller whose nominal peak command reaches the rig's limit."""

    def worst(self, name: str, metric: str) -> float:
        """Worst (largest) over the payloads of the mean over the seeds."""
        return float(np.max(np.mean(self.metrics[name][metric], axis=1)))

    def at(self, name: str, metric: str, payload: float | None = None) -> float:
        """Mean over the seeds at one payload (default: the design payload)."""
        i = self.payloads.index(self.nominal if payload is None else payload)
        return float(np.mean(self.metrics[name][metric][i]))


def command_noise(t: np.ndarray, command: np.ndarray, cutoff: float = 20.0) -> np.ndarray:
    """RMS of the command above ``cutoff`` (Hz), per run, shape (B,) (V)."""
    from scipy.signal import butter, sosfiltfilt
    dt = float(t[1] - t[0])
    sos = butter(2, cutoff, 'highpass', fs=1.0 / dt, output='sos')
    hp = sosfiltfilt(sos, np.atleast_2d(command), axis=-1)
    return np.sqrt(np.mean(hp ** 2, axis=-1))


def scenario_for(controller: dict[str, Any], payloads: tuple[float, ...] = PAYLOADS,
                 seeds: int = 3, seed: int = 11, platform: str = 'carbon_fibre',
                 nominal: float = NOMINAL, duration: float = 4.0,
                 command_delay: int = 0, strain_variance: float = STRAIN_VARIANCE,
                 model: dict[str, Any] | None = None) -> dict[str, Any]:
    """The study's scenario mapping for one controller (a payload x seed batch).

    ``strain_variance``: the gauge noise (N^2 m^2); the LQR's Kalman filter is matched to it
    (its ``gauge_std`` 0: the scenario's noise).  ``model``: the plant's model mapping
    (default the single-mass model).
    """
    return dict(
        name='compare', platform=platform, km='thesis', payload=nominal,
        payloads=list(payloads), batch=seeds,
        model=dict(model) if model else {'type': 'single_mass'},
        sample_time=0.002, duration=duration,
        reference={'type': 'polynomial', 'target': 1.0, 'tf': 1.0, 'alpha': 9.0,
                   'delta': 1600.0, 't0': 0.1},
        controller={**MOTOR, **controller},
        noise={'strain_variance': strain_variance, 'seed': seed}, command_delay=command_delay)


def run_controller(name: str, cfg: dict[str, Any], payloads: tuple[float, ...] = PAYLOADS,
                   seeds: int = 3, **setup: Any) -> tuple[dict[str, np.ndarray], np.ndarray,
                                                          np.ndarray, np.ndarray, float]:
    """One controller's batched run.

    Returns (metrics (P, seeds) each, t (N,), nominal tip (N,), reference (N,), the s its
    own move ends after the reference's end).  ``setup``: ``platform``, ``nominal``,
    ``duration``, ``command_delay``, ``strain_variance``, ``model`` of :func:`scenario_for`.
    """
    from flexarm_core.scenario import scenario_from_dict
    sc = scenario_from_dict(scenario_for(cfg, payloads, seeds, **setup))
    nominal = setup.get('nominal', NOMINAL)
    res, met = sc.run()
    pl = np.asarray(sc.run_payloads())
    t = res.t
    lag = sc.build_controller().reference_delay()
    t_move = sc.build_reference().end_time + lag
    extra = {'residual_vibration': residual_vibration(t, res.theta_t, t_move),
             'residual_after_1s': residual_vibration(t, res.theta_t, t_move + 1.0),
             'command_noise': command_noise(t, res.command)}
    table = {}
    for key in METRICS:
        values = np.asarray(extra[key] if key in extra else met[key], dtype=float)
        table[key] = np.array([values[pl == m] for m in payloads])
    first = int(np.flatnonzero(pl == nominal)[0]) if nominal in payloads else 0
    return table, t, res.theta_t[first], res.reference[:, 0], lag


def study_controllers() -> dict[str, tuple[str, dict[str, Any]]]:
    """:data:`CONTROLLERS` and every plugin kind with a ``study`` mapping (family 'plugin').

    A controller of the ``flexarm.controllers`` entry-point group whose class sets ``study``
    (the mapping it runs with, designed at the nominal payload) is run by the study beside
    the thesis' and the peers', under its registry name.
    """
    from flexarm_core.control.base import load_plugins
    out = dict(CONTROLLERS)
    for name, cls in sorted(load_plugins().items()):
        cfg = getattr(cls, 'study', None)
        if cfg is not None and cls.__module__.split('.')[0] != 'flexarm_core':
            out[name] = ('plugin', {**cfg, 'type': name})
    return out


def run_study(controllers: dict[str, tuple[str, dict[str, Any]]] | None = None,
              payloads: tuple[float, ...] = PAYLOADS, seeds: int = 3,
              scheduler: str | None = None, platform: str = 'carbon_fibre',
              nominal: float = NOMINAL, duration: float = 4.0,
              command_delay: int = 0, model: dict[str, Any] | None = None) -> StudyResult:
    """Run every controller over the payloads and seeds (one batched run each).

    ``scheduler``: the address of a dask scheduler; each controller's run is then one task
    on its workers (the results are the same).  ``platform``, ``nominal`` (the design
    payload), ``duration``, ``command_delay`` (samples, :func:`simulation.simulate`) and
    ``model`` (the plant's model mapping) set up the runs as :func:`scenario_for`.
    """
    chosen = controllers or study_controllers()
    setup = {'platform': platform, 'nominal': nominal, 'duration': duration,
             'command_delay': command_delay, 'model': model}
    out = StudyResult(tuple(payloads), seeds, nominal, platform, command_delay)
    if scheduler is None:
        runs = [run_controller(n, cfg, tuple(payloads), seeds, **setup)
                for n, (_f, cfg) in chosen.items()]
    else:
        from flexarm_core.study.sweep import connect
        with connect(scheduler) as client:
            futures = [client.submit(run_controller, n, cfg, tuple(payloads), seeds,
                                     pure=False, **setup)
                       for n, (_f, cfg) in chosen.items()]
            runs = client.gather(futures)
    for (name, (family, _cfg)), (table, t, tip, ref, lag) in zip(chosen.items(), runs):
        out.metrics[name] = table
        out.responses[name] = (t, tip)
        out.reference = ref
        out.families[name] = family
        out.move_delay[name] = lag
    if nominal in payloads:
        from flexarm_core.platforms import load_platform
        v_max = load_platform(platform).actuator.v_max
        for name, (_f, cfg) in chosen.items():
            if out.at(name, 'peak_voltage') >= 0.99 * v_max:
                table = run_controller(name, cfg, (nominal,), 1,
                                       **{**setup, 'strain_variance': 0.0})[0]
                out.noise_free[name] = {k: float(v[0, 0]) for k, v in table.items()}
    return out


__all__ = ['CONTROLLERS', 'DEFINITIONS', 'DESIGN_KEYS', 'designed_at', 'DISTRIBUTED',
           'DISTRIBUTED_CONTROLLERS', 'GLASS_CONTROLLERS', 'GLASS_NOMINAL', 'GLASS_PAYLOADS',
           'METRICS', 'NOMINAL', 'PAYLOADS', 'Q_INTEGRAL', 'SI_BAND', 'STRAIN_VARIANCE',
           'StudyResult', 'command_noise', 'run_controller', 'run_study', 'scenario_for',
           'study_controllers']
