"""flexarm_core: the physics, trajectories, estimators and controllers of a flexible arm.

Pure numpy/scipy (never imports rclpy).  Modules: :mod:`platforms` (Tables 2.1-2.6),
:mod:`models` (chapter 2), :mod:`simulation`, :mod:`sensors`, :mod:`control`,
:mod:`metrics`, :mod:`scenario`.
"""

__version__ = '0.1.0'
