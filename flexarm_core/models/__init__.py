"""Plant models of chapter 2.

Every model is driven by the motor command V (volts) and an optional disturbance torque on
the motor shaft (N m, link side) and has the standard outputs of :data:`OUTPUTS`:
motor angle, tip angle, coupling torque, motor and tip angular velocities (link side, SI);
the nonlinear model adds the tip radius.  Linear models are :class:`LinearModel` (continuous
state space, exact ZOH discretisation); the nonlinear one is :class:`NonlinearModel`.  Both
expose the dynamics contract ``f(t, x, u) -> dx/dt`` with batched shapes ``x: (..., n_x)``,
``u: (..., 2)``.
"""

from flexarm_core.models.actuator import (coulomb_compensation, coupling_compensation,
                                          motor_transfer_function)
from flexarm_core.models.base import LinearModel, OUTPUTS, PlantModel
from flexarm_core.models.builders import build_model, MODEL_TYPES
from flexarm_core.models.distributed import distributed_model, mode_frequencies
from flexarm_core.models.lumped import lumped_model, single_mass_model, two_mass_model
from flexarm_core.models.nonlinear import nonlinear_model, NonlinearModel
from flexarm_core.models.two_mass_tf import two_mass_constants, two_mass_state_space, \
    two_mass_transfer_functions

__all__ = [
    'LinearModel', 'NonlinearModel', 'OUTPUTS', 'PlantModel', 'MODEL_TYPES', 'build_model',
    'coulomb_compensation', 'coupling_compensation', 'distributed_model', 'lumped_model',
    'mode_frequencies', 'motor_transfer_function', 'nonlinear_model', 'single_mass_model',
    'two_mass_constants', 'two_mass_model', 'two_mass_state_space',
    'two_mass_transfer_functions',
]
