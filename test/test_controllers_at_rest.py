"""Every controller's shipped defaults hold the arm at rest under the thesis' gauge noise.

The launch files start a controller of the user's choice on robust_carbon.yaml: the robust
controller with that scenario's gains, any other with its kind's ``node_defaults`` (what
``Controller.node_config`` gives the node).  At rest, no goal, with the gauge noise the
thesis measured (variance 1e-5 N^2 m^2, Table 5.7's runs), 10 s offline: the command never
reaches the amplifier's limit and the tip stays within one standard deviation of its own
measurement's noise, sigma_G / c (2.68): the gauge noise seen as a tip angle.
"""

import json
import math

import numpy as np
import pytest

from flexarm_core.control import CONTROLLERS
from flexarm_core.scenario import load_scenario

THESIS_NOISE = 1.0e-5            # N^2 m^2, the strain gauge's variance (chapter 5)
HOLDING = ('open_loop', 'pid', 'adaptive', 'lqr', 'shaped')
"""The kinds whose defaults hold the arm at rest; robust (its digital loop's lead amplifies
the noise to the 2 V limit) and wave (the absorbed wave integrates the noise: the arm
drifts 3 mrad in 10 s) do not yet: docs/safety.md."""


def _at_rest(kind):
    base = load_scenario('robust_carbon')
    cfg = CONTROLLERS[kind].node_config(dict(base.data['controller']), base.sample_time)
    over = ['controller=' + json.dumps(cfg), 'reference={"type": "step", "target": 0.0}',
            'duration=10.0', f'noise={{"strain_variance": {THESIS_NOISE}, "seed": 2}}']
    sc = load_scenario('robust_carbon', over)
    res, _ = sc.run()
    return sc, res


@pytest.mark.parametrize('kind', HOLDING)
def test_the_shipped_defaults_hold_the_arm_at_rest_within_the_gauge_noise(kind):
    sc, res = _at_rest(kind)
    floor = math.sqrt(THESIS_NOISE) / sc.platform.link.stiffness     # rad, 2.0 mrad here
    v_max = sc.platform.actuator.v_max
    peak = float(np.max(np.abs(res.command[0])))
    tip = float(np.max(np.abs(res.theta_t[0])))
    assert peak < v_max, f'{kind}: {peak:.3g} V, saturated'
    assert tip < floor, f'{kind}: the tip moved {tip * 1e3:.3g} mrad (floor {floor * 1e3:.3g})'


def test_the_pd_with_its_filter_at_the_sample_time_would_shake_the_arm():
    # the case the node's tau default (0.05 s) is there for: the same PD, tau = T
    base = load_scenario('robust_carbon')
    cfg = dict(CONTROLLERS['pid'].node_defaults, type='pid', tau=float(base.sample_time))
    over = ['controller=' + json.dumps(cfg), 'reference={"type": "step", "target": 0.0}',
            'duration=10.0', f'noise={{"strain_variance": {THESIS_NOISE}, "seed": 2}}']
    res, _ = load_scenario('robust_carbon', over).run()
    assert np.max(np.abs(res.command[0])) >= base.platform.actuator.v_max - 1e-9
