"""The deflected beam drawn for the user: its geometry, its URDF, the animation of it."""

import math

import numpy as np
import pytest

from flexarm_core.beam import (beam_points, joint_names, joint_positions, segment_angles,
                               urdf)

CASES = [(0.0, 0.0), (0.3, 0.02), (1.0, -0.1), (-2.0, 0.35), (3.0, -0.5)]


@pytest.mark.parametrize('theta_m, deflection', CASES)
def test_the_beam_ends_on_the_ray_of_the_tip_angle_a_chord_under_its_length(
        theta_m, deflection):
    # the tip angle is the angle of the hub-to-tip line (2.37); an inextensible beam bent
    # by e has a chord between L cos(e) (a kink at the hub) and L
    length = 0.7
    theta_t = theta_m + deflection
    xy = beam_points(theta_m, theta_t, length)
    tip = xy[-1]
    r = math.hypot(*tip)
    np.testing.assert_allclose(tip, r * np.array([math.cos(theta_t), math.sin(theta_t)]),
                               rtol=0, atol=1e-9)
    assert length * math.cos(deflection) - 1e-12 <= r <= length + 1e-12
    np.testing.assert_allclose(xy[0], [0.0, 0.0], atol=1e-15)
    seg = np.hypot(*np.diff(xy, axis=0).T)                  # inextensible: equal segments
    np.testing.assert_allclose(seg, length / 10, rtol=1e-12)


def test_the_segments_follow_the_slope_of_a_tip_loaded_cantilever():
    # w(x) = F x^2 (3 L - x) / (6 EI): slope ∝ 2 xi - xi^2, 0 at the clamped hub, largest
    # at the tip; the segment angles relative to the hub in that proportion
    psi = segment_angles(0.4, 0.45, 10) - 0.4
    xi = (np.arange(10) + 0.5) / 10
    np.testing.assert_allclose(psi / psi[-1], (2 * xi - xi ** 2) / (2 * xi[-1] - xi[-1] ** 2),
                               rtol=1e-12)
    assert psi[0] < psi[-1] / 10


def test_beam_points_broadcast_over_time_and_refuse_what_they_cannot_draw():
    xy = beam_points(np.zeros(5), np.linspace(0, 0.1, 5), 1.0, segments=7)
    assert xy.shape == (5, 8, 2)
    with pytest.raises(ValueError, match='length must be > 0'):
        beam_points(0.0, 0.0, 0.0)
    with pytest.raises(ValueError, match='segments must be >= 1'):
        beam_points(0.0, 0.0, 1.0, segments=0)
    with pytest.raises(ValueError, match='within \\+-1 rad'):
        beam_points(0.0, 1.5, 1.0)


@pytest.mark.parametrize('theta_m, deflection', CASES)
def test_the_urdf_parses_and_its_forward_kinematics_put_the_tip_where_the_beam_ends(
        theta_m, deflection, tmp_path):
    yourdfpy = pytest.importorskip('yourdfpy')
    length = 0.7
    path = tmp_path / 'arm.urdf'
    path.write_text(urdf(length))
    robot = yourdfpy.URDF.load(str(path), build_scene_graph=True, load_meshes=False)
    names = joint_names()
    assert [j for j in robot.actuated_joint_names] == names
    theta_t = theta_m + deflection
    q = joint_positions(theta_m, theta_t)
    robot.update_cfg(dict(zip(names, q)))
    tip = robot.get_transform('tip', 'flexarm_base')[:3, 3]
    np.testing.assert_allclose(tip[:2], beam_points(theta_m, theta_t, length)[-1], rtol=0,
                               atol=1e-6)
    assert abs(tip[2]) < 1e-12
    # the hub turns with the motor joint alone
    hub = robot.get_transform('beam_link_1', 'flexarm_base')
    np.testing.assert_allclose(hub[:2, 0], [math.cos(q[0] + q[1]), math.sin(q[0] + q[1])],
                               atol=1e-12)


def test_the_animation_has_a_frame_per_twentieth_of_a_second_and_both_panels(tmp_path):
    from PIL import Image

    from flexarm_core.plotting import animate_beams
    t = np.linspace(0.0, 1.0, 501)
    run = {'t': t, 'theta_m': t, 'theta_t': t + 0.05 * np.sin(20 * t), 'reference': t,
           'payload': 0.06}
    path = animate_beams([dict(run, title='a'), dict(run, title='b')], 1.0,
                         tmp_path / 'b.gif')
    with Image.open(path) as im:
        assert im.n_frames == 21
        assert im.size[0] > 1.8 * im.size[1]
