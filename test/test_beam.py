"""The deflected beam drawn for the user: its geometry and the animation of it."""

import numpy as np
import pytest

from flexarm_core.beam import beam_points, cantilever_shape


@pytest.mark.parametrize('theta_m, deflection', [(0.0, 0.0), (0.3, 0.02), (1.0, -0.1),
                                                 (-2.0, 0.35), (3.0, -0.5)])
def test_the_beam_ends_at_the_tip_the_tip_angle_defines(theta_m, deflection):
    # the tip angle is the angle of the hub-to-tip line (2.37): the tip at L (cos, sin)
    length = 1.2
    theta_t = theta_m + deflection
    xy = beam_points(theta_m, theta_t, length)
    np.testing.assert_allclose(xy[-1], length * np.array([np.cos(theta_t), np.sin(theta_t)]),
                               rtol=0, atol=1e-6)
    np.testing.assert_allclose(xy[0], [0.0, 0.0], atol=1e-15)


def test_the_beam_leaves_the_hub_along_the_motor_angle():
    # clamped at the hub: the first segment points along theta_m (zero slope there)
    xy = beam_points(0.7, 0.9, 1.0, n=2001)
    d = xy[1] - xy[0]
    assert abs(np.arctan2(d[1], d[0]) - 0.7) < 1e-3


def test_the_shape_is_the_tip_loaded_cantilever():
    # w(x) = F x^2 (3 L - x) / (6 EI), normalised by the tip's F L^3 / (3 EI)
    x = np.linspace(0.0, 1.0, 11)
    np.testing.assert_allclose(cantilever_shape(x), x ** 2 * (3 - x) / 6 / (1 / 3), atol=1e-15)


def test_beam_points_broadcast_over_time_and_refuse_a_bad_length():
    xy = beam_points(np.zeros(5), np.linspace(0, 0.1, 5), 1.0, n=7)
    assert xy.shape == (5, 7, 2)
    with pytest.raises(ValueError, match='length must be > 0'):
        beam_points(0.0, 0.0, 0.0)
    with pytest.raises(ValueError, match='n must be >= 2'):
        beam_points(0.0, 0.0, 1.0, n=1)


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
