"""Chapter 3: the reference the arm follows, from the design rules to the motor reference.

* :mod:`~flexarm_core.trajectory.rules`: the constrained 4th-order polynomial trajectories
  (3.15)-(3.31), their feasibility region and selection rules, the join of a new goal to a
  motion in progress;
* :mod:`~flexarm_core.trajectory.reference`: the reference signals a run follows (steps,
  polynomial moves, superpositions) with their analytic derivatives;
* :mod:`~flexarm_core.trajectory.scenario`: the scenario's ``reference: {type: polynomial}``
  builder;
* :mod:`~flexarm_core.trajectory.inversion`: the motor reference of the beam and system
  inversions (3.6)/(3.8).

The designs run off the sample path in :mod:`flexarm_core.planner`.  The names of
:mod:`~flexarm_core.trajectory.rules` are importable from here too
(``from flexarm_core.trajectory import design``).
"""

from flexarm_core.trajectory.rules import (ArmLimits, delta_lower_bounds, delta_max, delta_min,
                                           Design, design, design_move, energy, feasibility,
                                           join_move, material_limit, peak_voltage,
                                           PolynomialTrajectory, Region, region, RegionRow, RULES,
                                           SNAP_SIGNS, timing, voltage, voltage_at_changes)

__all__ = [
    'ArmLimits', 'delta_lower_bounds', 'delta_max', 'delta_min', 'Design', 'design', 'design_move',
    'energy', 'feasibility', 'join_move', 'material_limit', 'peak_voltage', 'PolynomialTrajectory',
    'Region', 'region', 'RegionRow', 'RULES', 'SNAP_SIGNS', 'timing', 'voltage',
    'voltage_at_changes',
]
