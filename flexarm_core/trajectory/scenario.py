"""Scenario glue: ``reference: {type: polynomial, ...}``.

Keys: ``target`` (rad), ``start`` (rad, default 0), ``t0`` (s), ``tf`` (s), and either
``alpha``/``delta`` (rad/s^2, rad/s^4) or ``rule`` (see :data:`trajectory.RULES`) with
optional ``vt`` (V, default 60 % of the command range) and ``km`` (platform | thesis |
number) for the budget.
"""

from __future__ import annotations

from typing import Any

from flexarm_core.errors import ConfigError
from flexarm_core.trajectory.rules import ArmLimits, design, PolynomialTrajectory
from flexarm_core.validate import as_float, check_keys, non_negative, positive


def polynomial_reference(cfg: dict[str, Any], scenario: Any, source: str | None
                         ) -> PolynomialTrajectory:
    """Build the trajectory of a scenario."""
    check_keys(cfg, {'type', 'target', 'start', 't0', 'tf', 'alpha', 'delta', 'rule', 'vt',
                     'km'}, {'target', 'tf'}, 'reference', source)
    start = as_float(cfg.get('start', 0.0), 'reference.start', source)
    target = as_float(cfg['target'], 'reference.target', source)
    tf = positive(cfg['tf'], 'reference.tf', source)
    t0 = non_negative(cfg.get('t0', 0.0), 'reference.t0', source)
    if 'rule' in cfg:
        if 'alpha' in cfg or 'delta' in cfg:
            raise ConfigError('give rule or (alpha, delta), not both', source,
                              'reference.rule')
        plat = scenario.platform
        km_sel = cfg.get('km', 'platform')
        km = (plat.actuator.km if km_sel == 'platform' else plat.actuator.km_thesis
              if km_sel == 'thesis' else positive(km_sel, 'reference.km', source))
        lim = ArmLimits.for_platform(plat, scenario.payload, cfg.get('vt'), km)
        d = design(target - start, tf, lim, str(cfg['rule']))
        alpha, delta = d.alpha, d.delta
    else:
        if 'alpha' not in cfg or 'delta' not in cfg:
            raise ConfigError('missing required key (or give rule)', source,
                              'reference.alpha' if 'alpha' not in cfg else 'reference.delta')
        alpha = positive(cfg['alpha'], 'reference.alpha', source)
        delta = positive(cfg['delta'], 'reference.delta', source)
    return PolynomialTrajectory(alpha, delta, target - start, tf, start, t0)
