"""What the user sees the arm with: the shipped URDFs, the RViz config, the launch's rviz:=true."""

from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parent.parent


@pytest.mark.parametrize('name', ['carbon_fibre', 'glass_fibre', 'duraluminium',
                                  'duraluminium_ch4'])
def test_each_shipped_urdf_is_the_one_flexarm_urdf_writes_for_its_platform(name, tmp_path,
                                                                           capsys):
    from flexarm_ros.cli import main
    assert main(['urdf', '--platform', name]) == 0
    assert capsys.readouterr().out == (ROOT / 'config' / 'urdf' / f'{name}.urdf').read_text()


def test_the_rviz_config_shows_the_markers_the_visualizer_publishes_in_its_frame():
    cfg = yaml.safe_load((ROOT / 'config' / 'rviz' / 'flexarm.rviz').read_text())
    manager = cfg['Visualization Manager']
    topics = {d['Class']: d.get('Topic', {}).get('Value') for d in manager['Displays']}
    assert topics['rviz_default_plugins/MarkerArray'] == '/flexarm/beam/markers'
    params = yaml.safe_load((ROOT / 'config' / 'params' / 'beam_visualizer.yaml').read_text())
    assert manager['Global Options']['Fixed Frame'] == \
        params['/**']['ros__parameters']['frame_id'] == 'flexarm_base'


@pytest.mark.parametrize('launch', ['sim.launch.yaml', 'rig.launch.yaml'])
def test_rviz_true_adds_robot_state_publisher_with_the_urdf_and_rviz_with_its_config(launch):
    from flexarm_ros.graph.launch_file import load_launch
    path = ROOT / 'launch' / launch
    plain = load_launch(path)
    assert 'beam_visualizer' in [n.executable for n in plain.nodes]
    assert not {'robot_state_publisher', 'rviz2'} & {n.executable for n in plain.nodes}
    plan = load_launch(path, {'rviz': 'true'})
    rsp = next(n for n in plan.nodes if n.executable == 'robot_state_publisher')
    params = dict(rsp.params)
    assert params['robot_description'] == \
        (ROOT / 'config' / 'urdf' / 'carbon_fibre.urdf').read_text()
    assert ('joint_states', 'beam/joint_states') in rsp.remaps
    assert 'rviz2' in [n.executable for n in plan.nodes]
