"""The thesis report and chapter 4's printed numbers.

Rows cannot lack a printed value or a status; the printed numbers are checked against
computations the report does not share.
"""

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from flexarm_core.control.motor import gains_from_a
from flexarm_core.control.pid import PidConfig, printed_characteristic
from flexarm_core.control.robust import motor_time_constants
from flexarm_core.errors import ConfigError
from flexarm_core.models.lumped import clamped_frequencies, two_mass_model
from flexarm_core.platforms import load_platform
from flexarm_core.report.page import count_statuses, Row, STATUSES, summary, table
from flexarm_core.scenario import scenario_from_dict

RESULTS = Path(__file__).resolve().parents[1] / 'docs' / 'results'
A = 0.0278


def test_a_row_without_a_printed_value_a_status_or_a_cause_is_refused():
    with pytest.raises(ValueError, match='no printed thesis value'):
        table([Row('x', 'p. 1', '-', 1.0, 0.01)])
    with pytest.raises(ValueError, match='no printed thesis value'):
        table([Row('x', '', 1.0, 1.0, 0.01)])
    with pytest.raises(ValueError, match='no status, tolerance or bound'):
        table([Row('x', 'p. 1', 1.0, 1.0)])
    with pytest.raises(ValueError, match='differs without a cause'):
        table([Row('x', 'p. 1', 1.0, 1.2, 0.01)])
    with pytest.raises(ValueError, match='not one of'):
        table([Row('x', 'p. 1', 1.0, 1.0, status='close enough', note='n')])
    # a transcription or a fitted value within its tolerance is consistent, not reproduced;
    # a rig row is rig whatever the difference (never counted as reproduced)
    assert Row('x', 'p. 1', 1.0, 1.0, 1e-9, kind='data').verdict() == 'consistent'
    assert Row('x', 'p. 1', 1.0, 1.0, 1e-9, kind='fit').verdict() == 'consistent'
    assert Row('x', 'p. 1', 1.0, 1.2, 1e-9, kind='fit', note='why').verdict() == 'differs'
    assert Row('x', 'p. 1', 1.0, 1.0, 1e-9, kind='rig', note='rig').verdict() == 'rig'
    with pytest.raises(ValueError, match='rig without a cause'):
        table([Row('x', 'p. 1', 1.0, 1.0, 1e-9, kind='rig')])
    with pytest.raises(ValueError, match="kind 'guess' not one of"):
        table([Row('x', 'p. 1', 1.0, 1.0, 1e-9, kind='guess')])
    # judged by the stated tolerance and bound, in both directions
    assert Row('x', 'p. 1', 1.0, 1.004, 5e-3).verdict() == 'reproduced'
    assert Row('x', 'p. 1', 1.0, 1.006, 5e-3, note='why').verdict() == 'differs'
    assert Row('x', 'p. 1', '< 1e-3', -9e-4, below=1e-3).verdict() == 'reproduced'
    assert Row('x', 'p. 1', '< 1e-3', -2e-3, below=1e-3, note='why').verdict() == 'differs'


def _rows(page: Path) -> list[list[str]]:
    return [[c.strip() for c in line.split('|')[1:-1]] for line in page.read_text().splitlines()
            if line.startswith('| ') and not line.startswith('| quantity')]


@pytest.mark.parametrize('chapter', [2, 3, 4, 5, 6])
def test_every_row_of_the_committed_report_has_a_printed_value_a_source_and_a_status(chapter):
    rows = _rows(RESULTS / f'chapter{chapter}.md')
    assert len(rows) >= 10
    for quantity, thesis, source, ours, _diff, _tol, status, note in rows:
        assert thesis not in ('', '-') and source, quantity
        assert status in STATUSES, quantity
        assert status in ('reproduced', 'consistent') or note, quantity
        assert 'few %' not in thesis


def test_the_summary_counts_are_the_counts_of_the_pages():
    text = (RESULTS / 'README.md').read_text()
    assert text == summary(RESULTS)
    total = {k: 0 for k in STATUSES}
    for c in (2, 3, 4, 5, 6):
        counts = count_statuses((RESULTS / f'chapter{c}.md').read_text())
        assert f'| [{c}](chapter{c}.md) | {sum(counts.values())} | ' in text
        total = {k: total[k] + counts[k] for k in STATUSES}
    assert sum(total.values()) > 100
    assert all(total[k] > 0 for k in STATUSES)


def test_the_printed_values_of_tables_5_1_5_2_5_4_5_7_and_the_corners_are_in_the_report():
    ch5 = (RESULTS / 'chapter5.md').read_text()
    for v in ('20.66', '59.54', '98.16', '148.16', '197.55',      # Table 5.1
              '23.36', '62.4', '101.85', '151.46', '200.07',      # Table 5.2
              '23.75', '67.11', '109.48', '164.13', '217.94',     # Table 5.4
              '19.6', '56.9', '93.62', '148.6', '192.87'):        # Table 5.7
        assert f'| {v} |' in ch5, v
    ch3 = (RESULTS / 'chapter3.md').read_text()
    for v in ('4.88', '2401.2', '9.69', '1829', '8', '512'):
        assert f'| {v} |' in ch3, v


# --- chapter 4's printed numbers, each from a computation the report does not share ---------

@pytest.fixture(scope='module')
def dural():
    return load_platform('duraluminium_ch4')


def test_the_motor_pole_spread_4_38_and_the_bound_beta_0_0294_follow_from_the_printed_gains(
        dural):
    act = dural.actuator
    g = gains_from_a(act.jm, act.nu, act.km, A)
    # (4.38a), nu = 0: a complex pair -0.02627 +- j0.00916 (s); printed to 3-4 digits
    z = motor_time_constants(act.jm, 0.0, act.km, g.kpm, g.kvm)[0]
    np.testing.assert_allclose([z.real, abs(z.imag)], [0.02627, 0.00916], rtol=5e-3)
    # (4.38b), nu = 2 nu0: -0.01996 and -0.03880; (4.26): beta > (a1 + a2)/2 = 0.0294
    a1, a2 = sorted(np.real(motor_time_constants(act.jm, 2 * act.nu, act.km, g.kpm, g.kvm)))
    np.testing.assert_allclose([a1, a2], [0.01996, 0.03880], rtol=5e-3)
    assert (a1 + a2) / 2 == pytest.approx(0.0294, rel=5e-3)
    # the same roots from the motor loop's polynomial Jm/(Kpm Km) s^2 + (2 nu0 + Kvm Km) ...
    roots = np.roots([act.jm / (g.kpm * act.km), (2 * act.nu + g.kvm * act.km)
                      / (g.kpm * act.km), 1.0])
    np.testing.assert_allclose(sorted(-1 / roots.real), [a1, a2], rtol=1e-9)


def test_the_printed_pid_4_37_with_the_printed_gains_has_the_printed_dominant_poles(dural):
    # The thesis tunes the PID "to place two poles in the same place as the dominant poles
    # of our control scheme (s = -13.88 +- j38.09)".  (4.37) as printed, closed with
    # python-control on the blocks (motor loop 1/(1 + a s)^2, beam w0^2/(s^2 + w0^2),
    # G_coup/c = s^2/(s^2 + w0^2) theta_m): the pair lands within 2 % (the 1.6 % by which
    # the platform's w0 at 3 kg differs from Table 4.1's, see the report)
    import control
    s = control.tf('s')
    w0 = dural.omega0(3.0)
    law = 1.033 - 0.004 * s + 31.022 / s              # acting on -G_coup/c_e
    g_over_c = s ** 2 / (s ** 2 + w0 ** 2)
    # (the integrator's 1/s cancels against the s^2 of G_coup: minreal removes the pair)
    loop = control.feedback(1 / (1 + A * s) ** 2,
                            control.minreal(law * g_over_c, verbose=False))
    poles = control.poles(loop)
    pair = poles[np.abs(poles - complex(-13.88, 38.09)).argmin()]
    assert abs(pair - complex(-13.88, 38.09)) / abs(complex(-13.88, 38.09)) < 0.02
    assert np.max(poles.real) < 0
    # the report's polynomial has the same roots (less the cancelled pole of 1/s)
    mine = np.roots(printed_characteristic(1.033, -0.004, 31.022, A, w0))
    assert np.min(np.abs(mine - pair)) < 1e-6 * abs(pair)


@pytest.mark.parametrize('kp, kv, ki', [(0.85, -0.025, 0.0), (1.033, -0.004, 31.022)])
def test_the_printed_laws_hold_the_tip_at_kp_times_the_target(kp, kv, ki):
    # At rest G_coup = 0, so (4.36)/(4.37) give theta_rm = Kp theta_rt and the tip settles at
    # Kp theta_rt, not at the target: the DC gain the reconstruction corrects.  Slowest
    # closed-loop pole at 3 kg about -5.7 1/s (PD) and -7.7 1/s (PID): after 4 s the
    # transient is below e^-20 of its size; tolerance 1e-4 relative
    sc = scenario_from_dict(dict(
        platform='duraluminium_ch4', payload=3.0, model={'type': 'single_mass'},
        sample_time=0.002, duration=4.0, hold='exact', sensors={'encoder': False},
        reference=dict(type='step', target=1.0),
        controller=dict(type='pid', form='printed', kp=kp, kv=kv, ki=ki, tau=1e-4, a=A,
                        compensate_coupling=True, inner_loop='analog')))
    res, _ = sc.run()
    assert res.theta_t[0, -1] == pytest.approx(kp, rel=1e-4)


def test_a_pid_form_that_is_neither_tip_nor_printed_is_refused_naming_the_field():
    with pytest.raises(ConfigError, match=r'controller\.form.*tip.*printed'):
        PidConfig(1.0, 0.0, 0.0, 100.0, 1e-3, form='literal')


def test_the_two_mass_model_with_m1_0_3_kg_at_mid_span_has_table_4_2s_second_mode(dural):
    # Table 4.2: theta_t/theta_m poles +-415.308j with m1 = 0.3 kg (p. 104); flexarm's
    # split puts m_b/2 at l/2, so m_b = 0.6 kg.  Clamped second mode of two masses on a
    # massless cantilever; printed to 6 digits, the model's lumping is the error: 0.5 %
    p = replace(dural, link=replace(dural.link, mass=0.6))
    fr = clamped_frequencies(two_mass_model(p, 3.0))
    assert fr[1] == pytest.approx(415.308, rel=5e-3)
    # independent check of the same number: the 2-DOF clamped beam with masses 0.3 kg at
    # l/2 and 3.15 kg at l, flexibility of a cantilever (Euler-Bernoulli, 3 E I delta =
    # x^2 (3 L - x))
    ell, ei = dural.link.length, dural.link.ei
    xs = np.array([ell / 2, ell])
    flex = np.array([[min(x, y) ** 2 * (3 * max(x, y) - min(x, y)) / (6 * ei) for y in xs]
                     for x in xs])
    w2 = np.linalg.eigvals(np.linalg.inv(np.diag([0.3, 3.15]) @ flex))
    np.testing.assert_allclose(np.sort(np.sqrt(w2.real)), fr, rtol=1e-6)


def test_flexarm_reproduce_regenerates_the_committed_report_at_its_printed_precision(tmp_path):
    # the Markdown pages and the summary word for word, their numbers to the last digit
    # printed (test/golden.py: a value on a rounding edge may flip it on another numpy /
    # BLAS build); the figures as images of the same size (their bytes depend on the
    # matplotlib release, not on flexarm)
    from golden import compare_pages
    from matplotlib.image import imread

    from flexarm_ros.cli import main
    assert main(['reproduce', '--out', str(tmp_path)]) == 0
    committed = sorted(p.name for p in RESULTS.iterdir() if not p.name.startswith('compare'))
    assert sorted(p.name for p in tmp_path.iterdir()) == committed
    for name in committed:
        new, old = tmp_path / name, RESULTS / name
        if name.endswith('.md'):
            compare_pages(new.read_text(), old.read_text(), name)
        else:
            assert imread(new).shape == imread(old).shape, name


def test_the_platform_files_hold_the_printed_constants_of_tables_2_1_to_2_6():
    # every row of the chapter 2 page (Tables 2.1-2.6, typed from the thesis in the report)
    # is the platform file's value to 1e-9; the one exception is Km behind the gains of
    # chapters 3 and 5, which the printed gains refute (the row's evidence)
    rows = _rows(RESULTS / 'chapter2.md')
    assert len(rows) >= 30
    tables = {r[2].split(',')[0] for r in rows}
    assert tables == {f'Table 2.{k}' for k in range(1, 7)} | {'p. 39'}
    odd = [r[0] for r in rows if r[6] != 'consistent']
    assert odd == ['Km behind the gains of chapters 3 and 5 (N m/V)']


def test_the_printed_two_mass_model_tends_to_the_single_mass_one_without_the_bar():
    # (4.39a) with gamma = 32 c / (7 l^2): as m1 -> 0 the denominator is 8 m gamma s^2 +
    # 7/4 gamma^2, so s^2 = -7 gamma / (32 m) = -c / (m l^2) = -w0^2 (2.38), and theta_t/theta_m
    # -> w0^2 / (s^2 + w0^2), whose impulse response is w0 sin(w0 t).  At m1 = 0.3 kg the two
    # pairs are the roots of the quartic (numpy, beside the report's scipy residues)
    from flexarm_core.report.chapter4 import _printed_two_masses
    p = load_platform('duraluminium_ch4')
    c, ell, m = p.link.stiffness, p.link.length, 3.0
    w0 = np.sqrt(c / (m * ell ** 2))
    tiny = _printed_two_masses(c, ell, 1e-9, m)
    assert tiny['first'] == pytest.approx(w0, rel=1e-6)
    assert tiny['amp_first'] == pytest.approx(w0, rel=1e-6)
    gam = 32 * c / (7 * ell ** 2)
    lam = np.roots([0.3 * m, (0.3 + 8 * m) * gam, 7 / 4 * gam ** 2])
    two = _printed_two_masses(c, ell, 0.3, m)
    np.testing.assert_allclose(sorted(np.sqrt(-lam)), [two['first'], two['second']],
                               rtol=1e-9)
