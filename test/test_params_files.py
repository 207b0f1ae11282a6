"""The params files of the nodes.

Every node has a config/params file, and every key in it is a declared parameter of the
node that takes the file's value (nodes built in this process, parameters read back).
"""

from pathlib import Path
import socket

import pytest
import yaml

rclpy = pytest.importorskip('rclpy')
from flexarm_ros.cli.ros import NODES  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
PARAMS = ROOT / 'config' / 'params'


def _node_class(name):
    from flexarm_ros.nodes import node_factory
    return node_factory(name)


@pytest.fixture()
def ros(monkeypatch, ros_domain):
    monkeypatch.setenv('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    monkeypatch.setenv('ROS_DOMAIN_ID', str(ros_domain))
    rclpy.init()
    yield
    rclpy.try_shutdown()


@pytest.mark.parametrize('name', sorted(NODES))
def test_the_params_file_of_each_node_is_declared_and_applied(name, ros, tmp_path):
    from rclpy.parameter import Parameter
    path = PARAMS / f'{name}.yaml'
    assert path.exists(), f'no parameter file for {name}'
    data = yaml.safe_load(path.read_text())
    values = data['/**']['ros__parameters']
    overrides = dict(values)
    listener = None
    if name == 'recorder':
        overrides['bag_path'] = str(tmp_path / 'bag')          # a fresh bag directory
    if name == 'hardware_bridge':                               # a peer to connect to
        listener = socket.socket()
        listener.bind(('127.0.0.1', 0))
        listener.listen(1)
        overrides['port'] = f'tcp://127.0.0.1:{listener.getsockname()[1]}'
    node = _node_class(name)(parameter_overrides=[Parameter(k, value=v)
                                                  for k, v in overrides.items()])
    try:
        for key, value in overrides.items():
            assert node.has_parameter(key), f'{name}: {key} in {path.name} is not declared'
            got = node.get_parameter(key).value
            assert got == pytest.approx(value) if isinstance(value, float) else got == value
    finally:
        close = getattr(node, 'close', None)
        if close is not None:
            close()
        node.destroy_node()
        if listener is not None:
            listener.close()


@pytest.mark.parametrize('kind, scenario, expected', [
    ('lqr', 'lqr_carbon', {'q_tip': 1e3, 'r': 1.0, 'tip_noise': 1e-4, 'design_payload': 0.0}),
    ('shaped', 'shaped_carbon', {'shaper': 'zvd', 'frequency': 0.0, 'vtol': 0.05}),
])
def test_the_peer_controllers_declare_their_design_knobs_under_any_scenario(
        kind, scenario, expected, ros):
    # the scenario's mapping leaves them at their defaults; they are parameters all the same,
    # and a change is checked by the core (a refused one names the bound)
    from rclpy.parameter import Parameter
    from flexarm_ros.nodes.controller import ControllerNode
    node = ControllerNode(kind, parameter_overrides=[Parameter('scenario', value=scenario)])
    try:
        for key, value in expected.items():
            assert node.get_parameter(key).value == value, key
        bad = 'q_tip' if kind == 'lqr' else 'frequency'
        res = node.set_parameters([Parameter(bad, value=-1.0)])[0]
        assert not res.successful and bad in res.reason
    finally:
        node.destroy_node()
