"""The motor PD (3.3)-(3.4) and an outer loop closed continuously: the thesis' analog loops.

:func:`analog_servo` turns a plant model driven by volts into one driven by the outer
loop's reference signal r: the continuous inner loop M(s) of (3.2)-(3.3) (with the coupling
compensation (2.4)) and a linear outer loop inside the model.  ``simulate`` uses it for
``inner_loop: analog``; the closed-loop modes (:mod:`flexarm_core.control.modes`) take
their poles from it.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Callable

import numpy as np
from numpy.typing import NDArray

from flexarm_core.control.linear import LinearOuterLoop, passthrough
from flexarm_core.control.motor import MotorPDConfig
from flexarm_core.errors import ConfigError
from flexarm_core.models.base import LinearModel, PlantModel
from flexarm_core.models.nonlinear import NonlinearModel

Array = NDArray[np.float64]


def analog_servo(plant: PlantModel, pd: MotorPDConfig,
                 outer: LinearOuterLoop | None = None) -> PlantModel:
    """Close the motor PD (with its compensation) and the outer loop continuously.

    The returned model's first input is the outer loop's reference signal r (rad) instead
    of V; its outputs gain the columns ``voltage`` (the continuous command V, volts) and
    ``theta_rm`` (rad).  For a linear plant the result is linear (states: plant, then outer
    loop), so the ZOH discretisation stays exact: this realises the thesis' continuous
    inner loop M(s) of (3.2)-(3.3) and its continuous outer loops.
    """
    outer = passthrough() if outer is None else outer
    if isinstance(plant, LinearModel):
        c = plant.c
        n, no = plant.n_states, outer.n
        # theta_rm = Co xo + Dr r + (Dg Cg + Dm Cm) x
        th_x = outer.d[0, 1] * c[2] + outer.d[0, 2] * c[0]
        th_o = outer.c[0]
        th_r = outer.d[0, 0]
        fb = pd.nr * (-pd.kpm * c[0] - pd.kvm * c[3])
        if pd.compensate_coupling:
            fb = fb + c[2] / (pd.km * pd.nr)
        gk = pd.nr * pd.kpm
        v_x = fb + gk * th_x
        v_o = gk * th_o
        v_r = gk * th_r
        bv = plant.b[:, 0]
        a = np.zeros((n + no, n + no))
        a[:n, :n] = plant.a + np.outer(bv, v_x)
        a[:n, n:] = np.outer(bv, v_o)
        a[n:, n:] = outer.a
        a[n:, :n] = np.outer(outer.b[:, 1], c[2]) + np.outer(outer.b[:, 2], c[0])
        # inputs: r, tau_d, gauge noise n_g (N m, enters wherever G_coup is measured)
        v_g = outer.d[0, 1] * gk + (1.0 / (pd.km * pd.nr) if pd.compensate_coupling else 0.0)
        b = np.zeros((n + no, 3))
        b[:n, 0] = bv * v_r
        b[:n, 1] = plant.b[:, 1]
        b[:n, 2] = bv * v_g
        b[n:, 0] = outer.b[:, 0]
        b[n:, 2] = outer.b[:, 1]
        cc = np.zeros((c.shape[0] + 2, n + no))
        cc[:c.shape[0], :n] = c
        cc[-2, :n], cc[-2, n:] = v_x, v_o
        cc[-1, :n], cc[-1, n:] = th_x, th_o
        d = np.zeros((c.shape[0] + 2, 3))
        d[:c.shape[0], :2] = plant.d
        d[-2, 0] = v_r
        d[-2, 2] = v_g
        d[-1, 0] = th_r
        d[-1, 2] = outer.d[0, 1]
        init_map = np.zeros((n + no, 2))
        init_map[:n] = plant.init_map
        return replace(plant, a=a, b=b, c=cc, d=d, init_map=init_map,
                       state_names=tuple(plant.state_names) + tuple(
                           f'outer{i}' for i in range(no)),
                       output_names=tuple(plant.output_names) + ('voltage', 'theta_rm'),
                       info={**plant.info, 'inner_loop': 'analog', 'outer_states': no})
    if isinstance(plant, NonlinearModel):
        if outer.n or outer.d[0, 1] or outer.d[0, 2] or outer.d[0, 0] != 1.0:
            raise ConfigError('the analog loop on the nonlinear model takes feed-forward '
                              'controllers only; use inner_loop: digital',
                              key='controller.inner_loop')
        return _AnalogNonlinear(plant, pd)
    raise ConfigError(f'analog inner loop not available for {type(plant).__name__}',
                      key='controller.inner_loop')


class _AnalogNonlinear:
    """Nonlinear plant with the PD servo inside its right-hand side."""

    def __init__(self, plant: NonlinearModel, pd: MotorPDConfig) -> None:
        self.plant = plant
        self.pd = pd
        self.name = plant.name
        self.n_states = plant.n_states
        self.output_names = tuple(plant.output_names) + ('voltage', 'theta_rm')
        self.info = plant.info

    def _voltage(self, x: Array, u: Array) -> Array:
        pd = self.pd
        v = pd.nr * (pd.kpm * (u[..., 0] - x[..., 0]) - pd.kvm * x[..., 2])
        if pd.compensate_coupling:
            g = self.plant.output(x, u[..., :2])[..., 2]
            if u.shape[-1] > 2:
                g = g + u[..., 2]
            v = v + g / (pd.km * pd.nr)
        return v

    def f(self, t: float, x: Array, u: Array) -> Array:
        uu = np.stack([self._voltage(x, u), u[..., 1]], axis=-1)
        return self.plant.f(t, x, uu)

    def output(self, x: Array, u: Array) -> Array:
        y = self.plant.output(x, u[..., :2])
        return np.concatenate([y, self._voltage(x, u)[..., None], u[..., :1]], axis=-1)

    def initial_state(self, theta_m: float = 0.0, theta_t: float | None = None) -> Array:
        return self.plant.initial_state(theta_m, theta_t)

    def stepper(self, dt: float) -> Callable[[Array, Array], Array]:
        from flexarm_core.models.base import rk4_stepper
        return rk4_stepper(self.f, dt, self.plant.substeps)
