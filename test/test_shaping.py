"""Input shapers (ZV, ZVD, ZVDD, EI) checked against closed forms and a simulated mode."""

import json
import math

from hypothesis import given, settings, strategies as st
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from flexarm_core.control.modes import closed_loop_mode
from flexarm_core.errors import ConfigError
from flexarm_core.platforms import load_platform
from flexarm_core.shaping import design_shaper, ei_fit, residual_vibration, Shaper
from flexarm_ros.cli import main


def _simulated_residual(shaper: Shaper, f: float, z: float) -> float:
    """Residual vibration of a mode driven by the shaped unit step / by the plain step.

    x'' + 2 z w x' + w^2 (x - u) = 0 integrated (solve_ivp, split at each impulse time so
    the input is constant on every piece); the amplitude of x - 1 after the last impulse,
    sqrt(e^2 + ((e' + z w e) / w_d)^2), relative to the plain step's at the same time.
    """
    w = 2 * math.pi * f
    wd = w * math.sqrt(1 - z * z)

    def run(amps, times):
        x = np.zeros(2)
        edges = list(times) + [times[-1] + 1e-3]
        level = 0.0
        for k, a in enumerate(amps):
            level += a
            sol = solve_ivp(lambda t, y, u=level: [y[1], -2 * z * w * y[1] - w * w * (y[0] - u)],
                            (edges[k], edges[k + 1]), x, rtol=1e-11, atol=1e-13)
            x = sol.y[:, -1]
        e, de = x[0] - 1.0, x[1]
        return math.hypot(e, (de + z * w * e) / wd)
    return run(shaper.amplitudes, shaper.times) / run([1.0], [shaper.times[-1]])


@settings(max_examples=25, deadline=None)
@given(f=st.floats(0.3, 20.0), z=st.floats(0.0, 0.3),
       kind=st.sampled_from(['zv', 'zvd', 'zvdd']))
def test_zero_vibration_shapers_leave_no_residual_vibration_of_their_mode(f, z, kind):
    sh = design_shaper(kind, f, z)
    assert sh.amplitudes.sum() == pytest.approx(1.0, abs=1e-12)
    assert np.all(sh.amplitudes > 0) and sh.times[0] == 0.0
    # the damped half period between impulses (Singer and Seering 1990)
    np.testing.assert_allclose(np.diff(sh.times), 1 / (2 * f * math.sqrt(1 - z * z)))
    # simulated: the integrator's tolerance (1e-11) bounds what is left
    assert _simulated_residual(sh, f, z) < 1e-6
    assert sh.residual(f) < 1e-12


@settings(max_examples=15, deadline=None)
@given(f=st.floats(0.3, 20.0), z=st.floats(0.0, 0.3))
def test_the_ei_shaper_leaves_vtol_at_its_mode_with_zero_slope_and_two_zeros(f, z):
    sh = design_shaper('ei', f, z, vtol=0.05)
    # simulated residual at the design mode: Vtol, to the integrator's tolerance
    assert _simulated_residual(sh, f, z) == pytest.approx(0.05, rel=1e-4)
    # a flat top: 1 % off the design frequency the vibration changes by under 2 % of Vtol
    # (a ZV shaper's grows from 0 to 1.6 % of the step there)
    v = sh.residual(np.array([0.99, 1.0, 1.01]) * f)
    assert np.max(np.abs(v - v[1])) < 0.02 * 0.05
    # and no vibration at one frequency below and one above (the humps' feet)
    for band in (np.linspace(0.6, 1.0, 4001), np.linspace(1.0, 1.6, 6001)):
        r = band[np.argmin(sh.residual(band * f))]
        assert _simulated_residual(design_shaper('ei', f, z), f * r, z) < 5e-3
    # beside Singhose's published fits of the same shaper (their stated accuracy: about 1 %
    # of the amplitudes)
    amps, t2 = ei_fit(z, 0.05)
    np.testing.assert_allclose(sh.amplitudes, amps, atol=0.01)


def test_undamped_shapers_have_the_analytic_insensitivity():
    # Undamped, with r = w / w_design: ZV leaves |cos(pi r / 2)|, ZVD cos^2(pi r / 2), EI
    # |(1 + V)/2 cos(pi r) + (1 - V)/2|.  Width of the band where that is <= 5 %:
    zv = 4 / math.pi * math.asin(0.05)
    zvd = 2 * (1 - 2 / math.pi * math.acos(math.sqrt(0.05)))
    assert design_shaper('zv', 2.0).insensitivity(0.05) == pytest.approx(zv, abs=5e-4)
    assert design_shaper('zvd', 2.0).insensitivity(0.05) == pytest.approx(zvd, abs=5e-4)
    # EI: its top touches Vtol; the band's edges where (1 + V)/2 cos(pi r) + (1 - V)/2 = V
    ei = design_shaper('ei', 2.0, 0.0, vtol=0.05)
    r_lo = math.acos((0.05 - 0.475) / 0.525) / math.pi
    assert ei.insensitivity(0.05 + 1e-9) == pytest.approx(2 * (1 - r_lo), abs=5e-4)
    np.testing.assert_allclose(ei.amplitudes, [0.2625, 0.475, 0.2625], rtol=1e-9)
    np.testing.assert_allclose(ei.times, [0.0, 0.25, 0.5], atol=1e-9)


def test_shaping_a_step_gives_the_staircase_of_the_amplitudes():
    sh = design_shaper('zvd', 5.0, 0.1)
    dt = 1e-4
    step = np.ones(5000)
    step[0] = 0.0                         # at rest before, the step at sample 1
    shaped = sh.shape(step, dt)
    idx = np.round(sh.times / dt).astype(int) + 1
    assert shaped[0] == 0.0
    for i, k in enumerate(idx):
        assert shaped[k] == pytest.approx(sh.amplitudes[:i + 1].sum(), abs=1e-12)
        assert shaped[k - 1] == pytest.approx(sh.amplitudes[:i].sum(), abs=1e-12)
    # on a vector signal, column by column (time on axis 0)
    two = sh.shape(np.stack([step, step], axis=1), dt)
    np.testing.assert_allclose(two[:, 0], shaped)


def test_residual_vibration_of_a_single_impulse_is_one():
    np.testing.assert_allclose(residual_vibration([1.0], [0.0], [0.5, 3.0], 0.2), 1.0)


def test_the_closed_loop_mode_of_the_coupling_compensated_arm_is_the_clamped_beam():
    # With the coupling torque compensated (2.4) the motor loop does not feel the beam, so the
    # vibratory mode is the beam's on a held hub: w0 = sqrt(c/(m l^2)) (2.41); the finite motor
    # stiffness moves it by < 0.1 %, and nothing damps it (the single-mass model has no xi)
    p = load_platform('carbon_fibre')
    for m in (0.02134, 0.06082, 0.19992):
        f, z = closed_loop_mode(p, m, 0.02, 0.226)
        assert f == pytest.approx(p.omega0(m) / (2 * math.pi), rel=1e-3)
        assert 0 <= z < 1e-3


@pytest.mark.parametrize('kwargs, match', [
    ({'kind': 'zz', 'frequency': 1.0}, r'type: must be one of zv, zvd, zvdd, ei'),
    ({'kind': 'zv', 'frequency': 0.0}, r'frequency: must be > 0'),
    ({'kind': 'zv', 'frequency': 1.0, 'damping': 1.0}, r'damping'),
    ({'kind': 'ei', 'frequency': 1.0, 'damping': 0.4}, r'damping: the EI design holds for '
                                                       r'damping <= 0.3'),
    ({'kind': 'ei', 'frequency': 1.0, 'vtol': 0.0}, r'vtol'),
])
def test_a_bad_shaper_request_is_refused_naming_the_field(kwargs, match):
    with pytest.raises(ConfigError, match=match):
        design_shaper(**kwargs)


def test_flexarm_shaper_prints_the_shaper_and_the_closed_loop_mode(capsys):
    assert main(['shaper', '--type', 'zvd', '--frequency', '2', '--damping', '0.05',
                 '--json']) == 0
    out = json.loads(capsys.readouterr().out)
    assert len(out['amplitudes']) == len(out['times']) == 3
    assert out['times'][-1] == pytest.approx(1 / (2 * math.sqrt(1 - 0.05 ** 2)))
    assert main(['shaper', '--type', 'ei', '--platform', 'carbon_fibre', '--payload',
                 '0.15023', '--json']) == 0
    out = json.loads(capsys.readouterr().out)
    mode = out['closed_loop_mode']
    p = load_platform('carbon_fibre')
    assert mode['frequency'] == pytest.approx(p.omega0(0.15023) / (2 * math.pi), rel=1e-3)
    assert out['frequency'] == mode['frequency']
    assert main(['shaper', '--frequency', '2', '--platform', 'carbon_fibre']) == 2
    assert 'not both' in capsys.readouterr().err


# --- the shaped controller: the motor PD on the shaped reference ----------------------------

def _tail_amplitude(ctrl, payload):
    from flexarm_core.scenario import scenario_from_dict
    sc = scenario_from_dict(dict(
        platform='carbon_fibre', km='thesis', payload=payload, model={'type': 'single_mass'},
        sample_time=0.002, duration=4.0, v_max=20.0, sensors={'encoder': False},
        reference=dict(type='polynomial', target=1.0, tf=1.0, alpha=9.0, delta=1600.0),
        controller=dict(ctrl, a=0.02, compensate_coupling=True)))
    res, _ = sc.run()
    tail = res.theta_t[0][res.t > 2.5]             # after the longest shaper (0.9 s) ends
    return (tail.max() - tail.min()) / 2


@pytest.mark.parametrize('kind', ['zv', 'zvd', 'zvdd', 'ei'])
def test_the_shaped_controller_leaves_the_shapers_residual_of_the_unshaped_vibration(kind):
    # The single-mass arm under the compensated motor PD rings undamped at w0 (2.41) after
    # the move; shaping the reference multiplies that ringing by the shaper's V at the actual
    # mode (module theory), whatever the payload.  The delays are rounded to the 2 ms
    # samples: a timing error of up to 1 ms, w0 x 1 ms < 1 % of the ringing at these modes
    p = load_platform('carbon_fibre')
    for m in (0.05, 0.06082, 0.08):
        plain = _tail_amplitude({'type': 'motor_pd'}, m)
        shaped = _tail_amplitude({'type': 'shaped', 'shaper': kind, 'design_payload': 0.06082},
                                 m)
        sh = design_shaper(kind, *closed_loop_mode(p, 0.06082, 0.02, 0.226))
        expected = float(sh.residual(closed_loop_mode(p, m, 0.02, 0.226)[0]))
        assert shaped / plain == pytest.approx(expected, abs=0.01), m
        if m == 0.06082 and kind != 'ei':
            # at the exact closed-loop mode: below 1e-3 rad after a 1 rad move (the rounded
            # delays leave w0 x 1 ms x the ringing at most, 2e-3 of 0.21 rad)
            assert shaped < 1e-3
    if kind != 'ei':
        assert expected > 0.0          # (off the design payload something remains)


def test_a_bad_shaped_controller_mapping_is_refused_naming_the_key():
    from flexarm_core.scenario import scenario_from_dict

    def build(**extra):
        scenario_from_dict(dict(
            platform='carbon_fibre', payload=0.06082, model={'type': 'single_mass'},
            sample_time=0.002, duration=1.0, reference=dict(type='step', target=1.0),
            controller=dict(type='shaped', a=0.02, **extra))).build_controller()
    with pytest.raises(ConfigError, match=r'controller\.shaper: must be one of zv, zvd'):
        build(shaper='zz')
    with pytest.raises(ConfigError, match=r'controller\.frequency: must be >= 0'):
        build(frequency=-1.0)
    with pytest.raises(ConfigError, match=r'controller\.damping'):
        build(shaper='ei', frequency=2.0, damping=0.5)
    with pytest.raises(ConfigError, match=r'controller\.base: unknown key'):
        build(base='pid')


def test_an_si_shaper_holds_its_tolerance_over_its_band_and_is_the_shortest_that_does():
    # Specified insensitivity: V <= Vtol over f (1 -+ I/2), checked on 4001 frequencies with
    # the residual formula (its own test: closed forms above).  The undamped EI shaper is one
    # sequence with V <= 5 % over its own band (symmetric about the design when undamped),
    # one period long: the shortest SI for that band is no longer (its grid step, 1/100
    # period, and the 16-gon inside the circle aside: + 2 steps).  For a band of nearly
    # nothing, a tolerance of 5 % needs less than the ZV's half period (ZV: V = 0 at one
    # frequency)
    from flexarm_core.shaping import design_si
    for z in (0.0, 0.05):
        ei = design_shaper('ei', 1.0, z, 0.05)
        band = ei.insensitivity(0.05)
        si = design_si(1.0, z, 0.05, band)
        r = np.linspace(1 - band / 2, 1 + band / 2, 4001)
        assert si.residual(r).max() <= 0.05 * (1 + 1e-9)
        if z == 0.0:
            assert si.duration <= ei.duration + 2 * ei.duration / 100
        narrow = design_si(1.0, z, 0.05, 0.01)
        assert narrow.duration <= design_shaper('zv', 1.0, z).duration
        assert np.all(si.amplitudes > 0) and si.amplitudes.sum() == pytest.approx(1, abs=1e-12)
    wide = design_si(1.0, 0.0, 0.05, 1.0)
    assert wide.residual(np.linspace(0.5, 1.5, 4001)).max() <= 0.05 * (1 + 1e-9)
    assert wide.duration > si.duration                 # a wider band costs time
    with pytest.raises(ConfigError, match=r'insensitivity: must be in \(0, 1.5\]'):
        design_si(1.0, 0.0, 0.05, 0.0)


@pytest.mark.parametrize('frequency, damping, band',
                         [(1.0, 0.0, 0.4), (0.9, 0.05, 0.6), (1.2, 0.02, 1.0)])
def test_an_si_shaper_is_the_one_optimum_whatever_the_lp_algorithm(frequency, damping, band):
    # the shortest length has many feasible sequences (a zero objective returned three
    # different ones from HiGHS' simplex, dual simplex and interior point); the least mean
    # delay among them is one vertex: every algorithm finds the same impulses, so the design
    # (and the compare page) does not depend on the scipy/HiGHS release
    from flexarm_core.shaping import design_si
    got = [design_si(frequency, damping, 0.05, band, method=m)
           for m in ('highs', 'highs-ds', 'highs-ipm')]
    for other in got[1:]:
        np.testing.assert_array_equal(other.times, got[0].times)
        np.testing.assert_allclose(other.amplitudes, got[0].amplitudes, rtol=0, atol=1e-9)


def test_a_convolved_shaper_leaves_the_product_of_its_factors_vibrations():
    # the phasor of a convolution is the product of the factors' phasors: V = V1 V2 for
    # undamped modes, at every frequency; both design modes have V = 0
    from flexarm_core.shaping import convolve
    a, b = design_shaper('zvd', 1.14), design_shaper('zv', 29.6)
    both = convolve(a, b)
    f = np.linspace(0.1, 60.0, 3001)
    np.testing.assert_allclose(both.residual(f), a.residual(f) * b.residual(f), atol=1e-12)
    assert both.residual(1.14) < 1e-12 and both.residual(29.6) < 1e-12
    assert both.duration == pytest.approx(a.duration + b.duration, rel=1e-12)
    assert both.kind == 'zvd*zv' and both.modes == ((29.6, 0.0),)


def test_the_closed_loop_modes_of_a_two_mass_arm_are_its_clamped_modes():
    # the motor PD with its coupling compensation cancels the beam's torque on the hub, so
    # the beam sees a hub that follows its reference: its modes are the clamped-base modes
    # (lumped.clamped_frequencies: the eigenvalues of the beam's K and M alone)
    from flexarm_core.models.lumped import clamped_frequencies, two_mass_model
    from flexarm_core.control.modes import closed_loop_modes
    carbon = load_platform('carbon_fibre')
    model = two_mass_model(carbon, 0.06082)
    modes = closed_loop_modes(model, carbon, 0.02)
    np.testing.assert_allclose([f for f, _z in modes],
                               clamped_frequencies(model) / (2 * np.pi), rtol=1e-9)
    assert all(abs(z) < 1e-6 for _f, z in modes)       # no damping reaches the beam


@pytest.mark.parametrize('model', ['two_mass', 'distributed'])
def test_a_two_mode_shaper_leaves_the_simulated_second_mode_its_formula_says(model):
    # 0.05 rad in 50 ms excites the beam's second mode (~30 Hz).  After the move the tip
    # rings in the plant's closed-loop modes; a least-squares sinusoid at each (2 s of the
    # tail, noise off, encoder off) gives the modal amplitudes.  Their ratio, two-mode
    # shaper against one-mode, is the ratio of the residual formula evaluated on the
    # sequences as the loop applies them (delays rounded to 2 ms samples: on the two-mass
    # arm's 29.6 Hz that rounding leaves V = 0.09, on the distributed beam's 30.9 Hz 2e-6).
    # Within 5 % (the fit over a finite tail beside the motor loop's own slow decay)
    from flexarm_core.models.builders import build_model
    from flexarm_core.scenario import load_scenario
    from flexarm_core.control.modes import closed_loop_modes
    amp, formula = {}, {}
    for modes in (1, 2):
        sc = load_scenario('adaptive_carbon', [
            f'model={{type: {model}}}', 'noise={strain_std: 0.0}', 'duration=3.0',
            'km=platform', 'sensors={encoder: false}',
            'reference={type: polynomial, target: 0.05, tf: 0.05, alpha: 200.0, delta: 5e7, '
            't0: 0.1}',
            f'controller={{type: shaped, shaper: zvd, modes: {modes}, a: 0.02, '
            'km: platform, compensate_coupling: true}'])
        ctrl = sc.build_controller()
        (f1, z1), (f2, z2) = closed_loop_modes(build_model(sc.platform, sc.payload,
                                                           sc.model_spec), sc.platform)[:2]
        res, _ = sc.run()
        t_move = sc.build_reference().end_time + ctrl.reference_delay()
        tail = res.t > t_move + 0.5
        tt, y = res.t[tail], res.theta_t[0, tail]
        x = np.column_stack([np.ones_like(tt), tt] + [g(2 * np.pi * f * tt)
                                                      for f in (f1, f2)
                                                      for g in (np.sin, np.cos)])
        coef = np.linalg.lstsq(x, y, rcond=None)[0]
        assert np.abs(y - x @ coef).max() < 0.1 * np.hypot(*coef[4:6]) or modes == 2
        amp[modes] = np.hypot(*coef[4:6])
        formula[modes] = residual_vibration(ctrl.shaper.amplitudes, ctrl.delays * sc.sample_time,
                                            f2, z2)
    assert amp[2] / amp[1] == pytest.approx(formula[2] / formula[1], rel=0.05)
    assert formula[2] / formula[1] < 0.2                # the second shaper does its work


def test_two_modes_are_refused_on_a_model_with_one_and_with_a_given_frequency():
    from flexarm_core.scenario import load_scenario
    with pytest.raises(ConfigError, match=r'controller\.modes: .*single_mass model has 1 '):
        load_scenario('adaptive_carbon', ['controller={type: shaped, shaper: zv, modes: 2, '
                                          'a: 0.02}'])
    with pytest.raises(ConfigError, match=r'controller\.frequency: modes: 2 takes both'):
        load_scenario('adaptive_carbon', ['model={type: two_mass}', 'controller={type: '
                                          'shaped, shaper: zv, modes: 2, frequency: 1.0, '
                                          'a: 0.02}'])
    with pytest.raises(ConfigError, match=r'controller\.modes: must be 1 or 2, got 3'):
        load_scenario('adaptive_carbon', ['controller={type: shaped, modes: 3, a: 0.02}'])


def test_flexarm_shaper_designs_si_and_two_mode_shapers_and_refuses_a_bad_band(capsys):
    assert main(['shaper', '--type', 'zvd', '--modes', '2', '--platform', 'carbon_fibre',
                 '--model', 'two_mass', '--km', 'platform', '--json']) == 0
    out = json.loads(capsys.readouterr().out)
    (f1, _), (f2, _) = out['closed_loop_modes']['modes']
    # the beam's clamped modes (the coupling compensation with the platform's own km)
    from flexarm_core.models.lumped import clamped_frequencies, two_mass_model
    carbon = load_platform('carbon_fibre')
    np.testing.assert_allclose([f1, f2], clamped_frequencies(
        two_mass_model(carbon, carbon.payload.nominal)) / (2 * np.pi), rtol=1e-9)
    for f in (f1, f2):                                  # no vibration left at either
        assert residual_vibration(out['amplitudes'], out['times'], f, 0.0) < 1e-9
    assert main(['shaper', '--type', 'si', '--frequency', '2.0', '--insensitivity', '0.6',
                 '--json']) == 0
    si = json.loads(capsys.readouterr().out)
    assert si['band'] == 0.6
    r = np.linspace(0.7, 1.3, 601) * 2.0
    assert residual_vibration(si['amplitudes'], si['times'], r, 0.0).max() <= 0.05 + 1e-12
    assert main(['shaper', '--type', 'si', '--frequency', '1', '--insensitivity', '3']) == 2
    assert 'insensitivity: must be in (0, 1.5], got 3' in capsys.readouterr().err
