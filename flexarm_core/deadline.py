"""The command delay a controller's digital loop tolerates: its deadline in samples.

On the ROS graph across processes, and on the rig, a command computed from sample j may be
applied at a later sample k: the loop then runs with a delay of ``k - j`` samples.  The
plant and the hardware bridge never apply a command older than ``max_command_age``
(:class:`flexarm_core.safety.CommandAge`); this module computes the bound that setting must
respect for a given controller and plant: the largest fixed delay d (samples) for which the
sampled closed loop, command applied d samples after the sample it answers
(:func:`flexarm_core.simulation.simulate` with ``command_delay = d``), is still
asymptotically stable.

The closed loop is taken as the ROS graph runs it: the scenario's plant model and payload,
its controller with the digital inner loop (3.2)-(3.4), ideal sensors (no gauge noise, no
encoder quantisation), no saturation (the linear loop: a delay-induced oscillation is a
property of the loop, not of the 2 V range), the adaptive gains frozen at the scenario's
payload (no estimator).  Its spectral radius rho is read from the free response to an
initial beam deflection, by the power method: over a run of N samples, the largest
excursion e of the state (motor angle, deflection, motor speed times the sample time) in
the last quarter against the second quarter gives rho = (e_4 / e_2)^(1 / (N/2)).  The loop
is read as stable at d when e_4 / e_2 <= :data:`GROWTH_TOLERANCE` (1.01: an undamped beam
mode, rho = 1 whatever the delay, is not destabilised by it); the estimate's error is that
of the power method (the ratio of the dominant to the next mode raised to N/2: nil over
the 10 s default for any mode with a damping time under 2 s).  Checked against the
eigenvalues of the robust loop's exact matrix
(:func:`flexarm_core.simulation.digital_loop_matrix` with a delay line appended,
``test/test_deadline.py``).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
import math
from typing import Any

import numpy as np

from flexarm_core.validate import non_negative_int


@dataclass(frozen=True)
class DelayMargin:
    """Result of :func:`delay_margin`.

    Attributes
    ----------
    samples : int
        Largest command delay (samples) with a stable loop; -1 when the loop is unstable
        even without delay; ``d_max`` when every delay tried was stable.
    sample_time : float
        Sample time (s).
    radius : dict of int to float
        Estimated spectral radius of the loop at each delay tried.
    controller : str
        The controller's type.
    d_max : int
        Largest delay tried.
    """

    samples: int
    sample_time: float
    radius: dict[int, float] = field(default_factory=dict)
    controller: str = ''
    d_max: int = 0

    @property
    def seconds(self) -> float:
        """The tolerated delay in seconds."""
        return max(self.samples, 0) * self.sample_time

    def describe(self) -> str:
        """One line for a log or a command's output."""
        if self.samples < 0:
            return f'{self.controller}: the loop is unstable without any command delay'
        more = '' if self.samples < self.d_max else ' or more'
        rho = self.radius.get(self.samples + 1)
        nxt = f', unstable at {self.samples + 1} (rho {rho:.6f})' if rho is not None else ''
        return (f'{self.controller}: tolerates a command delay of {self.samples}{more} samples '
                f'({self.seconds * 1e3:.4g} ms; rho {self.radius[self.samples]:.6f}{nxt})')


GROWTH_TOLERANCE = 1.01
"""Largest ratio of the late to the early excursion still read as not growing.

A loop that only leaves the beam undamped (the motor PD alone, the open-loop and shaped
controllers: the single-mass model has no beam damping) has rho = 1 whatever the delay, and
the sampled maxima of an undamped mode differ by up to (omega T)^2 / 8 between windows
(5e-4 at 30 rad/s, 2 ms); a growth below 1 % over half the horizon (a time constant above
500 s at 10 s) is no instability a run could show."""


def _growth(theta_m: np.ndarray, deflection: np.ndarray, omega: np.ndarray,
            dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Late/early excursion ratio and the spectral radius estimate, per run (rows)."""
    e = np.maximum(np.maximum(np.abs(theta_m), np.abs(deflection)), np.abs(omega) * dt)
    n = e.shape[1]
    q = n // 4
    early = np.max(e[:, q:2 * q], axis=1)
    late = np.max(e[:, 3 * q:], axis=1)
    with np.errstate(divide='ignore', invalid='ignore'):
        ratio = np.where(early > 0, late / np.where(early > 0, early, 1.0), 0.0)
    ratio = np.where(np.isfinite(late) & np.isfinite(early), ratio, np.inf)
    return ratio, ratio ** (1.0 / (2 * q))


def loop_growth(scenario: Any, delays: Any, horizon: float = 10.0,
                kick: float = 1e-3) -> tuple[np.ndarray, np.ndarray]:
    """Growth ratio and spectral radius of the scenario's loop at each command delay.

    One batched run (:func:`flexarm_core.simulation.simulate`, a delay per run) of the free
    response to an initial beam deflection, the controller as described in the module's
    docstring.

    Parameters
    ----------
    scenario : flexarm_core.scenario.Scenario
    delays : sequence of int, length D
        Command delays (samples).
    horizon : float
        Length of the free response (s).
    kick : float
        Initial beam deflection (rad); the loop is linear, so only its direction matters.

    Returns
    -------
    ratio, radius : ndarray, shape (D,)
        Largest excursion of the last quarter over the second quarter, and the spectral
        radius estimate ratio^(2 / N).
    """
    from flexarm_core.trajectory.reference import Step
    from flexarm_core.simulation import simulate
    delays = np.asarray(delays, dtype=int)
    data = dict(scenario.data)
    ctrl = dict(data['controller'])
    ctrl['inner_loop'] = 'digital'
    if ctrl.get('type') == 'adaptive':
        ctrl['estimator'] = None
    data['controller'] = ctrl
    sc = replace(scenario, data=data, noise_std=0.0, encoder=False, gauge_offset=0.0,
                 initial_deflection=0.0, batch=1, batch_payloads=())
    plant = sc.build_plant()
    start = float(sc.build_reference().start)
    hold = Step(start, start, 0.0)
    controller = sc.build_controller(plant, hold)
    x0 = plant.initial_state(start, start - kick)
    with np.errstate(all='ignore'):
        res = simulate(plant, controller, hold, horizon, sc.sample_time, sc.sensors(),
                       math.inf, batch=len(delays), x0=x0, command_delay=delays)
    out = res.outputs
    th_m = out['theta_m'] - start
    defl = out['theta_m'] - out['theta_t']
    return _growth(th_m, defl, out['omega_m'], sc.sample_time)


def delay_margin(scenario: Any, d_max: int = 40, horizon: float = 10.0) -> DelayMargin:
    """The largest command delay (samples) the scenario's controller loop tolerates.

    Delays 0 ... ``d_max`` are run side by side; the margin is the last delay before the
    first one whose free response grows (by more than :data:`GROWTH_TOLERANCE` over half
    the horizon).

    Parameters
    ----------
    scenario : flexarm_core.scenario.Scenario
        Plant, payload, sample time and controller.
    d_max : int
        Largest delay tried (samples).
    horizon : float
        Length of each free response (s).

    Returns
    -------
    DelayMargin
    """
    non_negative_int(d_max, 'd_max')
    ratio, rho = loop_growth(scenario, list(range(d_max + 1)), horizon)
    bad = np.nonzero(~(ratio <= GROWTH_TOLERANCE))[0]
    found = int(bad[0]) - 1 if len(bad) else d_max
    return DelayMargin(found, float(scenario.sample_time),
                       {d: float(r) for d, r in enumerate(rho)},
                       str(scenario.data['controller'].get('type', '')), d_max)
