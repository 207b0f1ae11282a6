"""The flexarm rclpy nodes (thin wrappers over flexarm_core)."""

from typing import Any, Callable

EXECUTABLES = {
    'plant_sim': 'flexarm_ros.nodes.plant_sim:main',
    'hardware_bridge': 'flexarm_ros.nodes.hardware_bridge:main',
    'strain_torque_estimator': 'flexarm_ros.nodes.strain_torque_estimator:main',
    'payload_estimator': 'flexarm_ros.nodes.payload_estimator:main',
    'trajectory_server': 'flexarm_ros.nodes.trajectory_server:main',
    'controller': 'flexarm_ros.nodes.controller:main',
    'open_loop_controller': 'flexarm_ros.nodes.controller:open_loop_main',
    'pid_controller': 'flexarm_ros.nodes.controller:pid_main',
    'robust_controller': 'flexarm_ros.nodes.controller:robust_main',
    'adaptive_controller': 'flexarm_ros.nodes.controller:adaptive_main',
    'wave_controller': 'flexarm_ros.nodes.controller:wave_main',
    'shaped_controller': 'flexarm_ros.nodes.controller:shaped_main',
    'lqr_controller': 'flexarm_ros.nodes.controller:lqr_main',
    'recorder': 'flexarm_ros.nodes.recorder:main',
    'container': 'flexarm_ros.nodes.container:main',
    'beam_visualizer': 'flexarm_ros.nodes.beam_visualizer:main',
}
"""Executable name -> entry point (``module:function``): what ``ros2 run flexarm_ros`` starts."""

_CLASSES = {'plant_sim': 'PlantSim', 'hardware_bridge': 'HardwareBridge',
            'strain_torque_estimator': 'StrainTorqueEstimator',
            'payload_estimator': 'PayloadEstimatorNode', 'trajectory_server': 'TrajectoryServer',
            'recorder': 'Recorder', 'beam_visualizer': 'BeamVisualizer',
            'container': 'Container'}


def node_factory(name: str) -> Callable[..., Any]:
    """The node of executable ``name`` as a callable taking rclpy.node.Node's keywords."""
    import importlib
    if name not in EXECUTABLES:
        raise KeyError(f'no executable {name!r} (known: {", ".join(EXECUTABLES)})')
    module = importlib.import_module(EXECUTABLES[name].split(':')[0])
    if name == 'controller':
        return lambda kind='robust', **kw: module.ControllerNode(kind, **kw)
    if name.endswith('_controller'):
        kind = name[:-len('_controller')]
        return lambda **kw: module.ControllerNode(kind, **kw)
    return getattr(module, _CLASSES[name])
