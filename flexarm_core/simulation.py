"""Fixed-step closed-loop simulation, batched over runs.

At each sample k (t_k = k dt) the plant outputs are measured (encoder, strain gauge with
seeded noise), the controller computes the command, the plant-side safety layer saturates it
to +-v_max and replaces a non-finite value by 0 V, and the plant advances one sample with the
command held (zero-order hold): exact matrix exponential for linear models, RK4 substeps for
the nonlinear one.  This is also the lockstep contract of the ROS graph.

Batch: ``plants`` may be one model or a list of models of the same type and size (e.g. a
payload sweep); a single model is broadcast over ``batch`` runs (e.g. noise seeds).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any, Callable, Sequence

import numpy as np
from numpy.typing import NDArray
from scipy.linalg import expm

from flexarm_core.control.base import Controller, Measurement
from flexarm_core.control.servo import analog_servo
from flexarm_core.errors import ConfigError
from flexarm_core.models.base import LinearModel, PlantModel
from flexarm_core.models.nonlinear import NonlinearModel
from flexarm_core.safety import safe_command
from flexarm_core.sensors import Encoder, StrainCalibration, StrainGauge
from flexarm_core.trajectory.reference import Reference

Array = NDArray[np.float64]


@dataclass
class SimulationResult:
    """Time histories of a batch of runs (the ``TimeResponseData`` of flexarm).

    Attributes
    ----------
    t : ndarray, shape (N,)
        Sample times (s).
    outputs : dict of str to ndarray, shape (B, N)
        Plant outputs (``theta_m``, ``theta_t``, ``g_coup``, ``omega_m``, ``omega_t`` and
        ``rho_t`` for the nonlinear model), true values.
    command : ndarray, shape (B, N)
        Motor command applied (V), after saturation.
    requested : ndarray, shape (B, N)
        Command asked by the controller (V), before saturation.
    reference : ndarray, shape (N, 5)
        Tip reference position..snap.
    motor_reference : ndarray, shape (B, N)
        theta_rm from the outer loop (rad).
    measured_theta_m, measured_g_coup : ndarray, shape (B, N)
        What the controller saw.
    info : dict
        Platform, model, controller names, sample time, and anything the controller logs.
    """

    t: Array
    outputs: dict[str, Array]
    command: Array
    requested: Array
    reference: Array
    motor_reference: Array
    measured_theta_m: Array
    measured_g_coup: Array
    info: dict[str, Any] = field(default_factory=dict)
    logs: dict[str, Array] = field(default_factory=dict)

    @property
    def batch(self) -> int:
        """Number of runs B."""
        return self.command.shape[0]

    @property
    def theta_t(self) -> Array:
        """Tip angle (rad), shape (B, N)."""
        return self.outputs['theta_t']

    @property
    def theta_m(self) -> Array:
        """Motor angle (rad), shape (B, N)."""
        return self.outputs['theta_m']


class BatchPlant:
    """Stacks same-shape models so one matrix product advances every run.

    ``step(x, u)`` and ``output(x, u)`` with ``x: (B, n_x)``, ``u: (B, 2)``; plant_sim uses the
    same object so that a run through the ROS graph rounds exactly like :func:`simulate`.
    """

    def __init__(self, plants: Sequence[PlantModel], batch: int, dt: float) -> None:
        self.plants = list(plants)
        first = self.plants[0]
        self.output_names = first.output_names
        self.per_run = len(self.plants) > 1
        if self.per_run and len(self.plants) != batch:
            raise ConfigError(f'{len(self.plants)} plants for a batch of {batch}', key='batch')
        if all(isinstance(p, LinearModel) for p in self.plants):
            shapes = {p.a.shape for p in self.plants}
            if len(shapes) != 1:
                raise ConfigError('models of a batch must have the same number of states',
                                  key='model')
            # contiguous copies, the same layout as LinearModel.stepper uses, so a run here
            # and the same run in plant_sim round identically
            mats = [p.discretize(dt) for p in self.plants]
            self.ad_t = np.stack([m[0].T.copy() for m in mats])
            self.bd_t = np.stack([m[1].T.copy() for m in mats])
            self.c_t = np.stack([p.c.T.copy() for p in self.plants])
            self.d_t = np.stack([p.d.T.copy() for p in self.plants])
            self.kind = 'linear'
            if not self.per_run:
                self.ad_t, self.bd_t = self.ad_t[0].copy(), self.bd_t[0].copy()
                self.c_t, self.d_t = self.c_t[0].copy(), self.d_t[0].copy()
        elif all(isinstance(p, NonlinearModel) for p in self.plants):
            self.kind = 'nonlinear'
            if self.per_run:
                fields = ('alpha', 'beta', 'xi', 'gamma', 'payload', 'j_hub', 'nu_hub',
                          'torque_gain')
                vec = {k: np.array([getattr(p, k) for p in self.plants]) for k in fields}
                model = replace(first, **vec)
            else:
                model = first
            self.model = model
            self._step = model.stepper(dt)
        elif not self.per_run and hasattr(first, 'stepper'):
            self.kind = 'nonlinear'          # any model with its own stepper, one run
            self.model = first
            self._step = first.stepper(dt)
        else:
            raise ConfigError('a batch cannot mix linear and nonlinear models', key='model')
        self._poly_cache: dict[float, tuple[Array, Array]] = {}

    def step_polynomial(self, x: Array, h: float, coeffs: Array) -> Array:
        """Advance ``h`` seconds with input 0 equal to sum_k coeffs[k] tau^k / k!.

        Exact for linear plants: the input is generated by a chain of integrators appended
        to the state and the augmented system is exponentiated.
        """
        key = round(h, 15)
        mats = self._poly_cache.get(key)
        if mats is None:
            phis, gams = [], []
            for p in self.plants:
                n = p.a.shape[0]
                m = coeffs.shape[-1]
                big = np.zeros((n + m, n + m))
                big[:n, :n] = p.a
                big[:n, n] = p.b[:, 0]
                big[n:n + m - 1, n + 1:] = np.eye(m - 1)
                e = expm(big * h)
                phis.append(e[:n, :n].T)
                gams.append(e[:n, n:].T)
            mats = (np.stack(phis), np.stack(gams))
            if len(self._poly_cache) < 4096:
                self._poly_cache[key] = mats
        phi, gam = mats
        if self.per_run:
            return np.einsum('bi,bij->bj', x, phi) + np.einsum('bi,bij->bj', coeffs, gam)
        return x @ phi[0] + coeffs @ gam[0]

    def step(self, x: Array, u: Array) -> Array:
        if self.kind == 'nonlinear':
            return self._step(x, u)
        if self.per_run:
            return (np.einsum('bi,bij->bj', x, self.ad_t)
                    + np.einsum('bi,bij->bj', u, self.bd_t))
        return x @ self.ad_t + u @ self.bd_t

    def output(self, x: Array, u: Array) -> Array:
        if self.kind == 'nonlinear':
            return self.model.output(x, u)
        if self.per_run:
            return np.einsum('bi,bij->bj', x, self.c_t) + np.einsum('bi,bij->bj', u, self.d_t)
        return x @ self.c_t + u @ self.d_t


def _taylor_shift(d: Array, h: float) -> Array:
    """Derivatives at t + h of a degree-4 polynomial given its derivatives ``d`` at t."""
    out = np.zeros_like(d)
    for k in range(5):
        term = 1.0
        for j in range(5 - k):
            out[k] += d[k + j] * term
            term *= h / (j + 1)
    return out


@dataclass(frozen=True)
class SensorSetup:
    """Sensors of a run: encoder, strain gauge, the controller's calibration, noise seed."""

    encoder: Encoder
    gauge: StrainGauge
    calibration: StrainCalibration
    seed: int | None = 0

    def sample(self, y: Array, i_g: int, rng: np.random.Generator
               ) -> tuple[Array, Array, Array | None]:
        """One sample of the sensors from plant outputs ``y`` (B, n_y).

        Returns the encoder angle (rad), the raw gauge reading (V) and the gauge noise drawn
        (N m, None when noise-free): one draw of ``rng.standard_normal(B)`` per sample, so
        :func:`simulate` and plant_sim give the same noise for the same seed.
        """
        std = self.gauge.noise_std
        noise = rng.standard_normal(y.shape[0]) * std if std > 0 else None
        return self.encoder.measure(y[:, 0]), self.gauge.raw(y[:, i_g], noise), noise


def simulate(plants: PlantModel | Sequence[PlantModel], controller: Controller,
             reference: Reference, duration: float, dt: float, sensors: SensorSetup,
             v_max: float, batch: int = 1, inner_loop: str = 'digital',
             coulomb_torque: float = 0.0, x0: Array | None = None,
             log: Callable[[Controller], dict[str, Array]] | None = None,
             hold: str = 'zoh', record: Sequence[str] | None = None,
             command_delay: int | Sequence[int] = 0,
             command_age: Array | None = None,
             disturbance_torque: float = 0.0) -> SimulationResult:
    """Run ``batch`` closed loops for ``duration`` seconds at sample time ``dt``.

    Parameters
    ----------
    plants : model or sequence of B models
    controller : Controller
    reference : Reference
        Tip reference.
    duration, dt : float
        Run length and sample time (s); N = round(duration / dt) + 1 samples.
    sensors : SensorSetup
        The noise generator is ``numpy.random.default_rng(seed)``; run b of a batch gets
        row b of each draw, so the same seed and batch size reproduce a run exactly.
    v_max : float
        Command saturation (V).
    inner_loop : {'digital', 'analog'}
        Where the motor PD runs (see :func:`analog_servo`).
    coulomb_torque : float
        Coulomb friction of the plant, link side (N m), applied as a disturbance held over
        each sample with the sign of the motor velocity at its start.
    x0 : ndarray, shape (n_x,) or (B, n_x), optional
        Initial state; default at rest at the reference's start angle.
    log : callable, optional
        ``log(controller) -> {name: (B,) array}`` called every sample; stored in ``logs``.
    hold : {'zoh', 'exact'}
        How the analog inner loop sees the motor reference between samples.  ``zoh`` holds
        it (what a digital controller does).  ``exact`` (linear plants, feed-forward
        controllers with ``motor_reference_taylor``) feeds the continuous theta_rm(t) of
        the thesis' simulations: within each sample, split at the reference's breakpoints,
        theta_rm is the polynomial given by its Taylor coefficients and the response is
        computed exactly.
    record : sequence of str, optional
        Keep only these outputs (the command is always kept; the measured signals, the
        requested command and the motor reference are dropped): for Monte-Carlo batches
        whose full histories would not fit in memory.  Default: keep everything.
    command_delay : int
        Samples between a digital command and the plant applying it (0: applied over the
        sample it answers, as in lockstep; 1: the cross-process realtime case, where the
        command for sample k arrives during sample k and the plant applies it from k + 1).
        ``command`` holds what the plant applied, ``requested`` what the controller asked.
        A sequence of B integers gives each run its own delay.
    command_age : ndarray of int, shape (N,) or (B, N), optional
        A delay per sample instead (a realtime record replayed: plant_sim's ``age``): at
        sample k the plant applies the command that answered sample k - age[k]; -1 means
        none in force (0 V, the age rule's fail-safe).  Excludes ``command_delay``.
    disturbance_torque : float
        A constant torque on the motor shaft, link side (N m), from t = 0 (a load the
        controllers do not model: what integral action is for).
    """
    plist = [plants] if not isinstance(plants, (list, tuple)) else list(plants)
    if len(plist) > 1:
        batch = len(plist)
    if inner_loop not in ('digital', 'analog'):
        raise ConfigError(f"must be 'digital' or 'analog', got {inner_loop!r}",
                          key='controller.inner_loop')
    if inner_loop == 'analog':
        if not hasattr(controller, 'reference_signal'):
            raise ConfigError(f'controller {controller.name!r} has no continuous form; use '
                              'inner_loop: digital', key='controller.inner_loop')
        plist = [analog_servo(p, controller.inner.config, getattr(controller, 'outer', None))
                 for p in plist]
    if hold not in ('zoh', 'exact'):
        raise ConfigError(f"must be 'zoh' or 'exact', got {hold!r}", key='hold')
    exact = hold == 'exact'
    if exact and (inner_loop != 'analog' or not hasattr(controller, 'reference_taylor')
                  or coulomb_torque or disturbance_torque or sensors.gauge.noise_std > 0):
        raise ConfigError('the exact hold needs the analog inner loop, a linear controller, '
                          'no Coulomb friction, no disturbance and no gauge noise', key='hold')
    per_run = None
    if isinstance(command_delay, (list, tuple, np.ndarray)):
        per_run = np.asarray(command_delay)
        if per_run.shape != (batch,) or per_run.dtype.kind not in 'iu' or \
                np.any(per_run < 0):
            raise ConfigError(f'must be {batch} integers >= 0 (one per run), got '
                              f'{command_delay!r}', key='command_delay')
        per_run = per_run.astype(int)
    elif not isinstance(command_delay, int) or isinstance(command_delay, bool) or \
            command_delay < 0:
        raise ConfigError(f'must be an integer >= 0, got {command_delay!r}',
                          key='command_delay')
    delayed = bool(np.any(per_run)) if per_run is not None else bool(command_delay)
    n = int(round(duration / dt)) + 1
    ages = None
    if command_age is not None:
        ages = np.asarray(command_age)
        if delayed:
            raise ConfigError('give command_delay or command_age, not both', key='command_age')
        if ages.dtype.kind not in 'iu' or ages.shape not in ((n,), (batch, n)) or \
                np.any(ages < -1):
            raise ConfigError(f'must be integers >= -1 of shape ({n},) or ({batch}, {n}), got '
                              f'{ages.dtype} of shape {ages.shape}', key='command_age')
        ages = np.broadcast_to(ages.astype(int), (batch, n))
        ring = np.zeros((int(max(ages.max(), 0)) + 1, batch))
        runs = np.arange(batch)
        delayed = True
    if delayed and inner_loop != 'digital':
        raise ConfigError('a command delay needs the digital inner loop', key='command_delay')
    pending = [np.zeros(batch) for _ in range(command_delay)] if per_run is None else []
    if per_run is not None:
        ring = np.zeros((int(per_run.max()) + 1, batch))     # the commands of the last samples
        runs = np.arange(batch)
    # sample times from integer nanoseconds, exactly as the ROS graph stamps them
    t = (np.arange(n) * int(round(dt * 1e9))) * 1e-9
    bp = BatchPlant(plist, batch, dt)
    if exact and bp.kind != 'linear':
        raise ConfigError('the exact hold needs a linear model', key='hold')
    breaks = np.asarray(getattr(reference, 'breakpoints', []), dtype=float)
    names = bp.output_names
    if x0 is None:
        start = float(reference.start)
        x = np.stack([p.initial_state(start) for p in plist])
        if x.shape[0] != batch:
            x = np.repeat(x, batch, axis=0)
    else:
        x0a = np.asarray(x0, dtype=float)
        x = np.broadcast_to(x0a, (batch, x0a.shape[-1])).copy()
    n_outer = getattr(plist[0], 'info', {}).get('outer_states', 0)
    u = np.zeros((batch, 3 if inner_loop == 'analog' else 2))
    if x0 is not None and x.shape[1] < plist[0].n_states:
        x = np.concatenate([x, np.zeros((batch, plist[0].n_states - x.shape[1]))], axis=1)
    if n_outer:
        # outer-loop states at rest for the initial inputs (as the digital loop primes them)
        y0 = bp.output(x, np.zeros_like(u))
        r0 = np.broadcast_to(controller.reference_signal(reference.derivatives(0.0)), (batch,))
        u0 = np.stack([r0, y0[:, names.index('g_coup')], y0[:, 0]], axis=-1)
        x[:, -n_outer:] = controller.steady_state(u0)
    rng = np.random.default_rng(sensors.seed)
    # evaluated sample by sample, as a node does (vectorised pow may differ in the last bit)
    refs = np.stack([reference.derivatives(float(tk)) for tk in t])
    # time-major buffers: one contiguous row per sample
    keep = list(range(len(names))) if record is None else [names.index(r) for r in record]
    full = record is None
    nf = n if full else 1
    yall = np.empty((n, batch, len(keep)))
    cmd = np.empty((n, batch))
    req = np.empty((nf, batch))
    mref = np.empty((nf, batch))
    mth = np.empty((nf, batch))
    mg = np.empty((nf, batch))
    logs: dict[str, list[Array]] = {}
    controller.reset(batch)
    u = np.zeros((batch, 3 if inner_loop == 'analog' else 2))
    i_g, i_w = names.index('g_coup'), names.index('omega_m')
    disturbance = float(disturbance_torque)
    if not np.isfinite(disturbance):
        raise ConfigError(f'must be finite, got {disturbance_torque!r}',
                          key='disturbance_torque')
    for k in range(n):
        u[:, 0] = 0.0
        u[:, 1] = disturbance
        if coulomb_torque:
            u[:, 1] = disturbance - coulomb_torque * np.sign(x_omega(bp, x, u, i_w))
        y = bp.output(x, u)
        theta_m, raw, noise = sensors.sample(y, i_g, rng)
        meas = Measurement(t=float(t[k]), theta_m=theta_m,
                           g_coup=sensors.calibration.torque(raw), theta_t=y[:, 1])
        ref_k = refs[k]
        if inner_loop == 'analog':
            u[:, 0] = controller.reference_signal(ref_k)
            if noise is not None:
                u[:, 2] = noise
            yv = bp.output(x, u)
            v_req = yv[:, -2]
            theta_rm = yv[:, -1]
            v = v_req
        else:
            v_req = controller.command(meas, ref_k)
            theta_rm = getattr(controller, 'last_theta_rm', None)
            v = safe_command(v_req, v_max)
            if ages is not None:
                ring[k % len(ring)] = v
                src = k - ages[:, k]
                v = np.where((ages[:, k] >= 0) & (src >= 0),
                             ring[np.maximum(src, 0) % len(ring), runs], 0.0)
            elif per_run is not None:
                ring[k % len(ring)] = v
                src = k - per_run
                v = np.where(src >= 0, ring[src % len(ring), runs], 0.0)
            elif command_delay:
                pending.append(v)
                v = pending.pop(0)
            u[:, 0] = v
            yv = y
        yall[k] = yv[:, keep] if not full else yv
        cmd[k] = v
        kk = k if full else 0
        req[kk] = v_req
        mref[kk] = theta_rm if theta_rm is not None else np.nan
        mth[kk] = meas.theta_m
        mg[kk] = meas.g_coup
        if log is not None:
            for key, val in log(controller).items():
                logs.setdefault(key, []).append(np.broadcast_to(val, (batch,)).copy())
        if exact:
            ta, tb = t[k], t[k] + dt
            inner = breaks[(breaks > ta + 1e-12) & (breaks < tb - 1e-12)]
            edges = np.concatenate([[ta], inner, [tb]])
            for a0, b0 in zip(edges[:-1], edges[1:]):
                # derivatives at a0 from the segment's own polynomial (evaluated at the
                # midpoint, shifted back: no ambiguity at a breakpoint)
                h = float(b0 - a0)
                dmid = reference.derivatives(0.5 * (a0 + b0))
                d0 = _taylor_shift(dmid, -0.5 * h)
                coeffs = controller.reference_taylor(d0)
                coeffs = np.broadcast_to(coeffs, (batch, coeffs.shape[-1]))
                x = bp.step_polynomial(x, h, coeffs)
        else:
            x = bp.step(x, u)
    info = {'dt': dt, 'duration': duration, 'batch': batch, 'inner_loop': inner_loop,
            'hold': hold,
            'model': plist[0].name, 'controller': controller.name, 'v_max': v_max,
            'reference_end': reference.end_time, 'target': reference.target,
            'start': reference.start}
    # (B, N) views of the time-major buffers (no copy)
    out = {names[i]: yall[:, :, j].T for j, i in enumerate(keep)}
    return SimulationResult(t=t, outputs=out, command=cmd.T, requested=req.T,
                            reference=refs, motor_reference=mref.T,
                            measured_theta_m=mth.T, measured_g_coup=mg.T,
                            info=info, logs={k: np.stack(v, axis=1) for k, v in logs.items()})


def x_omega(bp: BatchPlant, x: Array, u: Array, i_w: int) -> Array:
    """Motor velocity of every run (rad/s)."""
    return bp.output(x, u)[:, i_w]


def digital_loop_matrix(plant: LinearModel, controller: Any) -> Array:
    """Transition matrix of the sampled closed loop: ZOH plant, digital PD, outer loop.

    State: plant state, previous motor angle (the PD's backward difference), outer-loop
    state.  Ideal sensors, reference zero.  Its spectral radius < 1 means the digital
    implementation (what runs on the ROS graph and the rig) is stable.
    """
    pd = controller.inner.config
    ad, bd = plant.discretize(pd.dt)
    c = plant.c
    ao, bo, co, do = controller.outer.discretize(pd.dt)
    n, no = plant.n_states, controller.outer.n
    size = n + 1 + no
    g_row = np.zeros(size)
    g_row[:n] = c[2]
    m_row = np.zeros(size)
    m_row[:n] = c[0]
    th_rm = do[0, 1] * g_row + do[0, 2] * m_row
    th_rm[n + 1:] += co[0]
    prev = np.zeros(size)
    prev[n] = 1.0
    v = pd.nr * (pd.kpm * (th_rm - m_row) - pd.kvm * (m_row - prev) / pd.dt)
    if pd.compensate_coupling:
        v = v + g_row / (pd.km * pd.nr)
    mat = np.zeros((size, size))
    mat[:n, :n] = ad
    mat[:n] += np.outer(bd[:, 0], v)
    mat[n] = m_row
    mat[n + 1:, n + 1:] = ao
    mat[n + 1:] += np.outer(bo[:, 1], g_row) + np.outer(bo[:, 2], m_row)
    return mat


def digital_spectral_radius(plant: LinearModel, controller: Any) -> float:
    """Largest |eigenvalue| of :func:`digital_loop_matrix`."""
    return float(np.max(np.abs(np.linalg.eigvals(digital_loop_matrix(plant, controller)))))
