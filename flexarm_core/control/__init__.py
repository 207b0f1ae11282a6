"""Controllers: one interface (:class:`Controller`), a name -> class registry."""

from flexarm_core.control.adaptive import AdaptiveController
from flexarm_core.control.base import (build_controller, Controller, CONTROLLERS, Measurement,
                                       register)
from flexarm_core.control.lqr import LqrController
from flexarm_core.control.motor import (gains_from_a, gains_from_budget, MotorGains, MotorPD,
                                        MotorPDController)
from flexarm_core.control.open_loop import OpenLoopController
from flexarm_core.control.pid import PidController
from flexarm_core.control.robust import RobustController
from flexarm_core.control.shaped import ShapedController
from flexarm_core.control.wave import WaveController

__all__ = ['AdaptiveController', 'CONTROLLERS', 'Controller', 'LqrController', 'Measurement',
           'MotorGains',
           'MotorPD', 'MotorPDController', 'OpenLoopController', 'PidController',
           'RobustController', 'ShapedController', 'WaveController', 'build_controller',
           'gains_from_a', 'gains_from_budget', 'register']
