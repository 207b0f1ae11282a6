"""Chapter 3: the 12-segment trajectory, its feasibility region and the design rules."""

import json
import math

import numpy as np
import pytest

from flexarm_core.control.motor import gains_from_a, gains_from_budget
from flexarm_core.errors import InfeasibleError
from flexarm_core.trajectory import (ArmLimits, delta_min, design, feasibility, material_limit,
                                     PolynomialTrajectory, region, voltage, voltage_at_changes)
from flexarm_ros.cli import main
from helpers import cantilever_tip


@pytest.mark.parametrize('theta_f,start', [(1.0, 0.0), (-0.7, 0.3), (2.5, -1.0)])
def test_segments_join_continuously_up_to_the_jerk(theta_f, start):
    tr = PolynomialTrajectory(9 * abs(theta_f), 1600 * abs(theta_f), theta_f, 1.0, start, 0.2)
    for tb in tr.breakpoints[1:-1]:
        left = tr.derivatives(tb - 1e-9)
        right = tr.derivatives(tb + 1e-9)
        # position..jerk continuous (changes O(1e-9 * next derivative)), snap may jump
        np.testing.assert_allclose(left[:4], right[:4], rtol=0, atol=1e-5)
    end = tr.derivatives(tr.end_time - 1e-12)
    # jerk scale sqrt(alphaM deltaM) ~ 1e2: 1e-7 is round-off of t near t_f
    np.testing.assert_allclose(end[:4], [start + theta_f, 0, 0, 0], rtol=0, atol=1e-7)
    np.testing.assert_allclose(tr.derivatives(tr.end_time + 1.0)[:4], [start + theta_f, 0, 0, 0])


def test_the_one_time_path_equals_the_array_path():
    tr = PolynomialTrajectory(7.2, 1280.0, -0.8, 1.0, 0.3, 0.1)
    ts = np.concatenate([np.linspace(-0.5, 1.6, 4001), tr.breakpoints])
    arr = tr.derivatives(ts)
    one = np.array([tr.derivatives(float(t)) for t in ts])
    # jerk ~1e2 and snap 1.6e3: 1e-12 is round-off in the polynomial evaluation order
    np.testing.assert_allclose(one, arr, rtol=0, atol=1e-12)


def test_peak_acceleration_and_snap_are_alpha_and_delta():
    tr = PolynomialTrajectory(9.0, 1600.0, 1.0, 1.0)
    d = tr.derivatives(np.linspace(0, 1, 200001))
    assert np.max(np.abs(d[:, 2])) == pytest.approx(9.0, rel=1e-6)
    assert np.max(np.abs(d[:, 4])) == pytest.approx(1600.0, rel=1e-12)
    # the jerk at t1 is sqrt(alphaM deltaM) (THESIS-NOTES)
    t1 = tr.breakpoints[1]
    assert tr.derivatives(t1)[3] == pytest.approx(np.sqrt(9 * 1600), rel=1e-9)
    # velocity even and acceleration odd about tf / 2
    tt = np.linspace(0, 0.5, 101)
    np.testing.assert_allclose(tr.derivatives(0.5 + tt)[:, 1], tr.derivatives(0.5 - tt)[:, 1],
                               atol=1e-9)
    np.testing.assert_allclose(tr.derivatives(0.5 + tt)[:, 2], -tr.derivatives(0.5 - tt)[:, 2],
                               atol=1e-7)


def test_minimum_snap_at_alpha_9_is_1296():
    d, name = delta_min(9.0, 1.0, 1.0)
    assert d == pytest.approx(1296.0, rel=1e-3)
    assert name.startswith('(3.20)')
    # three bounds meet at (8, 512) (THESIS-NOTES)
    assert delta_min(8.0, 1.0, 1.0)[0] == pytest.approx(512.0, rel=1e-9)


def test_the_bang_bang_asymptote_is_refused_by_name():
    with pytest.raises(InfeasibleError, match=r'\(3\.23\) bang-bang asymptote.*4 theta_f'):
        PolynomialTrajectory(4.0, 1000.0, 1.0, 1.0)


def test_snap_below_the_interval_is_refused_naming_the_constraint():
    with pytest.raises(InfeasibleError, match=r'\(3\.20\) Tma >= 0: deltaM = 1000 .* 1296'):
        PolynomialTrajectory(9.0, 1000.0, 1.0, 1.0)


def test_motor_gains_from_the_command_budget_and_from_a(carbon):
    act = carbon.actuator
    km = act.km_thesis
    g = gains_from_budget(act.jm, act.nu, km, act.nr, carbon.link.stiffness, 0.8, 0.2)
    assert g.kpm == pytest.approx(3.86, abs=5e-3)
    assert g.kvm == pytest.approx(0.0639, abs=5e-5)
    assert g.a == pytest.approx(0.00888, abs=5e-6)
    g2 = gains_from_a(act.jm, act.nu, km, 0.02)
    assert g2.kpm == pytest.approx(0.760, abs=5e-4)
    assert g2.kvm == pytest.approx(0.0258, abs=5e-5)


@pytest.fixture()
def lim226(carbon):
    return ArmLimits.for_platform(carbon, 0.06082, vt=1.2, km=0.226)


def test_feasible_interval_and_corners_reproduce_the_thesis(lim226):
    row = feasibility(9.0, 1.0, 1.0, lim226)
    assert row.delta_min == pytest.approx(1296, rel=5e-3)
    assert row.delta_max == pytest.approx(1899, rel=5e-3)
    reg = region(1.0, 1.0, lim226)
    a_hi, d_hi = reg.corner_high()
    a_lo, d_lo = reg.corner_low()
    assert (a_hi, d_hi) == (pytest.approx(9.69, rel=5e-3), pytest.approx(1829, rel=5e-3))
    assert (a_lo, d_lo) == (pytest.approx(4.88, rel=5e-3), pytest.approx(2401, rel=5e-3))


def test_tip_velocity_energy_rule_picks_the_max_acceleration_corner(lim226):
    tip = design(1.0, 1.0, lim226, 'min-energy')
    corner = design(1.0, 1.0, lim226, 'max-accel')
    assert (tip.alpha, tip.delta) == (pytest.approx(corner.alpha, rel=1e-3),
                                      pytest.approx(corner.delta, rel=1e-3))
    assert tip.energy_reading == 'tip'
    # the printed (motor velocity) reading is minimised inside, near (6.65, 670)
    motor = design(1.0, 1.0, lim226, 'min-energy-motor')
    assert (motor.alpha, motor.delta) == (pytest.approx(6.65, rel=0.02),
                                          pytest.approx(670, rel=0.03))


def test_other_rules_stay_inside_the_region(lim226):
    for rule in ('min-accel', 'min-snap', 'centre'):
        d = design(1.0, 1.0, lim226, rule)
        row = feasibility(d.alpha, 1.0, 1.0, lim226)
        assert row.delta_min * (1 - 1e-6) <= d.delta <= row.delta_max * (1 + 1e-6)
        assert d.peak_voltage <= 1.2 + 1e-9
    assert design(1.0, 1.0, lim226, 'min-snap').delta == pytest.approx(512, rel=1e-4)


def test_peak_voltage_of_the_boundary_is_at_the_end_of_segment_1(lim226):
    row = feasibility(9.0, 1.0, 1.0, lim226)
    tr = PolynomialTrajectory(9.0, row.delta_max, 1.0, 1.0)
    v = voltage_at_changes(tr, lim226)
    assert int(np.argmax(np.abs(v))) == 0
    assert abs(v[0]) == pytest.approx(1.2, rel=1e-6)
    dense = voltage(tr, lim226, np.linspace(0, 1, 20001))
    assert np.max(np.abs(dense)) == pytest.approx(1.2, rel=1e-4)


def test_composite_material_limit_is_the_acceleration_that_bends_the_tip_0_2_rad(carbon):
    # (3.26) at 60.82 g: 10.65 rad/s^2 (THESIS-NOTES; the thesis prints 21.65)
    alpha = material_limit(carbon, 0.06082)
    assert alpha == pytest.approx(10.65, abs=5e-3)
    # its meaning: the payload's inertial force m l alpha on the tip of the carbon rod
    # (Table 2.5: E = 122.7e9 Pa, Iz = 3.017e-12 m^4, l = 0.7 m) bends it by the large
    # deflection limit 0.2 rad.  The elastica gives 0.1943 rad there: (3.26) rests on the
    # linear deflection model (2.61), 2.9 % stiffer-looking than the real beam at 0.2 rad
    force = 0.06082 * 0.7 * alpha
    x, y = cantilever_tip(force * 0.7 ** 2 / (122.7e9 * 3.017e-12))
    assert math.atan2(y, x) == pytest.approx(0.2, rel=0.035)


def test_metal_material_limit_is_the_acceleration_that_yields_the_root_3_25():
    from flexarm_core.platforms import load_platform
    p = load_platform('duraluminium')
    alpha = material_limit(p, 1.9)
    # Tables 2.1-2.2: sigma_e = 1.45e8 Pa, Iz = 1.858e-9 m^4, l = 0.87 m; the outer fibre of a
    # round section of that Iz at y_M = (64 Iz / pi)^(1/4) / 2.  The root moment of the
    # 1.9 kg tip mass at alpha is F x_L (x_L: the deflected tip's lever arm, elastica);
    # the bending stress there M y_M / Iz is the yield stress, within the arm's shortening
    # 1 - x_L (the linear model takes x_L = l)
    force = 1.9 * 0.87 * alpha
    x, _ = cantilever_tip(force * 0.87 ** 2 / (6.89e10 * 1.858e-9))
    y_m = (64 * 1.858e-9 / math.pi) ** 0.25 / 2
    stress = force * 0.87 * x * y_m / 1.858e-9
    assert stress == pytest.approx(1.45e8, rel=max(1 - x, 1e-9) * 1.01)
    assert 1 - x < 0.01


def test_infeasible_requests_name_the_constraint_and_its_bound(lim226):
    with pytest.raises(InfeasibleError, match=r'material limit.*10\.6'):
        feasibility(12.0, 1.0, 1.0, lim226)
    with pytest.raises(InfeasibleError, match=r'\(3\.27\) command budget.*Vt = 1\.2 V'):
        region(1.0, 0.75, lim226)


def test_cli_feasibility_json_keys(capsys):
    assert main(['trajectory', 'feasibility', '--platform', 'carbon_fibre', '--payload',
                 '0.06082', '--theta-f', '1', '--tf', '1', '--alpha', '9', '--vt', '1.2',
                 '--km', 'thesis', '--json']) == 0
    row = json.loads(capsys.readouterr().out)
    assert set(row) == {'alpha', 'delta_min', 'delta_max', 'delta_min_bound',
                        'delta_max_bound'}
    assert row['delta_max'] == pytest.approx(1898.5, rel=1e-3)
    assert main(['trajectory', 'feasibility', '--vt', '1.2', '--km', 'thesis', '--json']) == 0
    rows = json.loads(capsys.readouterr().out)
    assert len(rows) > 5 and all('delta_max_bound' in r for r in rows)


def test_cli_design_json_and_plot(tmp_path, capsys):
    png = tmp_path / 'tr.png'
    assert main(['trajectory', 'design', '--vt', '1.2', '--km', 'thesis', '--rule',
                 'max-accel', '--json', '--plot', str(png)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert {'alpha', 'delta', 'rule', 'peak_voltage', 'energy'} <= set(out)
    assert out['alpha'] == pytest.approx(9.69, rel=5e-3)
    assert png.stat().st_size > 10_000


def test_cli_refuses_infeasible_requests_without_partial_output(tmp_path, capsys):
    png = tmp_path / 'never.png'
    assert main(['trajectory', 'feasibility', '--alpha', '4', '--json', '--plot',
                 str(png)]) == 2
    cap = capsys.readouterr()
    assert cap.out == '' and '(3.23) bang-bang asymptote' in cap.err
    assert not png.exists()
    assert main(['trajectory', 'design', '--tf', '0.75', '--vt', '1.2', '--km', 'thesis',
                 '--json']) == 2
    cap = capsys.readouterr()
    assert cap.out == '' and '(3.27) command budget' in cap.err


def test_flexarm_reproduce_writes_the_chapter_3_tables_and_figures(tmp_path, capsys):
    assert main(['reproduce', '--chapter', '3', '--out', str(tmp_path)]) == 0
    text = (tmp_path / 'chapter3.md').read_text()
    rows = {c[0]: c for c in ([x.strip() for x in r.split('|')[1:-1]]
                              for r in text.splitlines() if r.startswith('| '))}
    assert rows['deltaM min at alphaM = 9 (rad/s⁴)'][1:4] == ['1296', 'p. 70', '1296']
    # the corners the thesis prints (4.88, 2401.2) and the lowest snap (8, 512) of Fig. 3.10
    for name in ('min-acceleration corner alphaM (rad/s²)',
                 'min-acceleration corner deltaM (rad/s⁴)',
                 'lowest snap (three bounds meet) alphaM (rad/s²)',
                 'lowest snap deltaM (rad/s⁴)'):
        thesis, ours, status = rows[name][1], rows[name][3], rows[name][6]
        assert float(ours) == pytest.approx(float(thesis), rel=5e-3), name
        assert status == 'reproduced'
    assert (tmp_path / 'ch3_feasibility_region.png').stat().st_size > 10_000
