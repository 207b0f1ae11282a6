"""Input shapers at their edges: the shaped signal, the JSON form, convolution, plant modes.

Written for the survivors of the mutation run on flexarm_core/shaping.py
(benchmarks/mutation.py).  Expected values come from the shapers' closed forms (Singhose:
ZV amplitudes 1 / (1 + K), K / (1 + K) at 0 and half the damped period, K = exp(-z pi /
sqrt(1 - z^2)); ZV convolved with itself is ZVD) and from the documented JSON keys.
"""

import math

import numpy as np
import pytest

from flexarm_core.control.modes import closed_loop_modes, plant_modes_shaper
from flexarm_core.errors import ConfigError
from flexarm_core.models.builders import build_model
from flexarm_core.platforms import load_platform
from flexarm_core.shaping import convolve, design_shaper, design_si, Shaper, SI_GRID

F, Z = 2.5, 0.05


def _zv_closed_form(f, z):
    k = math.exp(-z * math.pi / math.sqrt(1 - z * z))
    return np.array([1, k]) / (1 + k), np.array([0.0, 1 / (2 * f * math.sqrt(1 - z * z))])


def test_a_shaped_ramp_is_the_sum_of_the_delayed_weighted_ramps():
    # sum A_i u(t - t_i), the delay rounded to samples, u held at its first value before 0
    dt = 0.002
    amps, times = _zv_closed_form(F, Z)
    sh = design_shaper('zv', F, Z)
    u = 0.3 + np.arange(600) * dt
    k = int(round(times[1] / dt))
    expected = amps[0] * u + amps[1] * np.concatenate([np.full(k, u[0]), u[:-k]])
    np.testing.assert_allclose(sh.shape(u, dt), expected, rtol=1e-14, atol=1e-15)


def test_impulses_within_half_a_sample_of_the_start_add_at_the_first_sample():
    # a delay rounds to whole samples: two impulses both rounding to sample 0 give the
    # signal itself (their amplitudes sum to 1)
    from flexarm_core.shaping import Shaper
    dt = 0.002
    sh = Shaper('zv', np.array([0.3, 0.7]), np.array([0.0, 0.2 * dt]), F, 0.0)
    u = np.linspace(0.0, 1.0, 50)
    np.testing.assert_allclose(sh.shape(u, dt), u, rtol=1e-15, atol=1e-16)


def test_an_integer_signal_is_shaped_as_the_numbers_it_holds():
    dt = 0.002
    sh = design_shaper('zvd', F, Z)
    u = np.arange(400)                       # integers, as a hand-made list gives them
    np.testing.assert_allclose(sh.shape(u, dt), sh.shape(u.astype(float), dt), rtol=0)
    assert sh.shape([0, 1, 2], dt).dtype == np.float64


def test_the_json_form_carries_every_documented_key():
    amps, times = _zv_closed_form(F, Z)
    d = design_shaper('zv', F, Z).as_dict()
    assert set(d) == {'type', 'amplitudes', 'times', 'frequency', 'damping', 'vtol',
                      'duration'}
    assert d['type'] == 'zv' and d['frequency'] == F and d['damping'] == Z
    assert d['vtol'] == 0.0
    np.testing.assert_allclose(d['amplitudes'], amps, rtol=1e-14)
    np.testing.assert_allclose(d['times'], times, rtol=1e-14)
    np.testing.assert_allclose(d['duration'], times[-1], rtol=1e-14)
    si = design_shaper('si', F, Z, vtol=0.05, insensitivity=0.4).as_dict()
    assert si['band'] == 0.4 and si['vtol'] == 0.05
    two = convolve(design_shaper('zv', F, Z), design_shaper('zv', 7.0, 0.01)).as_dict()
    assert two['modes'] == [[F, Z], [7.0, 0.01]]
    assert two['type'] == 'zv*zv'


def test_zv_convolved_with_itself_is_zvd():
    # coincident impulses merge: (A1 + A2 D)^2 = ZVD's three impulses
    zv, zvd = design_shaper('zv', F, Z), design_shaper('zvd', F, Z)
    both = convolve(zv, zv)
    np.testing.assert_allclose(both.times, zvd.times, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(both.amplitudes, zvd.amplitudes, rtol=1e-12)


def test_a_convolution_keeps_the_first_factors_tolerance_and_band():
    si = design_shaper('si', F, Z, vtol=0.03, insensitivity=0.5)
    out = convolve(si, design_shaper('zv', 6.0, 0.0))
    assert (out.vtol, out.band, out.frequency, out.damping) == (0.03, 0.5, F, Z)


def test_convolving_nothing_is_refused_naming_the_shaper():
    with pytest.raises(ConfigError, match='^shaper: needs at least one shaper$'):
        convolve()


@pytest.fixture(scope='module')
def carbon():
    return load_platform('carbon_fibre')


def test_plant_modes_use_the_motor_constant_given(carbon):
    model = build_model(carbon, 0.06082, {'type': 'two_mass'})
    for km in (None, 0.25):
        sh = plant_modes_shaper('zv', model, carbon, km=km)
        modes = closed_loop_modes(model, carbon, 0.02, km)
        assert [sh.frequency] + [m[0] for m in sh.modes] == \
            pytest.approx([m[0] for m in modes[:2]], rel=1e-12)
    f_plat = plant_modes_shaper('zv', model, carbon).frequency
    assert plant_modes_shaper('zv', model, carbon, km=0.25).frequency != \
        pytest.approx(f_plat, rel=1e-6)


def test_plant_mode_ei_shapers_tolerate_5_percent_by_default(carbon):
    # Singhose's EI: V <= 5 % by default
    model = build_model(carbon, 0.06082, {'type': 'two_mass'})
    assert plant_modes_shaper('ei', model, carbon).vtol == 0.05


def test_plant_modes_of_a_model_without_them_are_refused_naming_modes(carbon):
    single = build_model(carbon, 0.06082, {'type': 'single_mass'})
    with pytest.raises(ConfigError, match=r'^modes: 2 modes, but the single_mass model has 1 '
                                          r'vibratory mode\(s\): use a two_mass or '
                                          r'distributed model$'):
        plant_modes_shaper('zv', single, carbon)
    glass = load_platform('glass_fibre')
    nonlinear = build_model(glass, 0.04376, {'type': 'nonlinear'})
    with pytest.raises(ConfigError, match='^modes: 2 modes need a linear plant model: '):
        plant_modes_shaper('zv', nonlinear, glass)


def test_plant_mode_si_shapers_take_the_tolerance_and_band_given(carbon):
    model = build_model(carbon, 0.06082, {'type': 'two_mass'})
    default = plant_modes_shaper('si', model, carbon)
    assert (default.vtol, default.band) == (0.05, 0.4)        # design_shaper's defaults
    given = plant_modes_shaper('si', model, carbon, vtol=0.03, insensitivity=0.5)
    assert (given.vtol, given.band) == (0.03, 0.5)


@pytest.mark.parametrize('kwargs, words', [
    ({'a': 0.0}, '^a: '),
    ({'km': 0.0}, '^km: '),
])
def test_closed_loop_modes_refuse_a_bad_constant_naming_it(carbon, kwargs, words):
    model = build_model(carbon, 0.06082, {'type': 'two_mass'})
    with pytest.raises(ValueError, match=words):
        closed_loop_modes(model, carbon, **kwargs)


def test_closed_loop_modes_of_a_nonlinear_model_are_refused_naming_its_type():
    glass = load_platform('glass_fibre')
    nonlinear = build_model(glass, 0.04376, {'type': 'nonlinear'})
    with pytest.raises(ConfigError, match='^model: the modes need a linear model, got '
                                          'NonlinearModel$'):
        closed_loop_modes(nonlinear, glass)


def _band(v_of_r, level, span=0.6, points=6001):
    """Width of the contiguous grid band around r = 1 where V <= level (brute force)."""
    r = np.linspace(1 - span, 1 + span, points)
    ok = np.asarray(v_of_r(r)) <= level + 1e-12
    i0 = points // 2
    if not ok[i0]:
        return 0.0
    bad = np.flatnonzero(~ok)
    lo = bad[bad < i0].max() + 1 if np.any(bad < i0) else 0
    hi = bad[bad > i0].min() - 1 if np.any(bad > i0) else points - 1
    return float(r[hi] - r[lo])


@pytest.mark.parametrize('kind, v_of_r', [
    ('zv', lambda r: np.abs(np.cos(np.pi * r / 2))),          # undamped ZV: |cos(pi r / 2)|
    ('zvd', lambda r: np.cos(np.pi * r / 2) ** 2),            # undamped ZVD: cos^2
])
@pytest.mark.parametrize('level', [0.05, 0.2, 1.0])
def test_the_insensitivity_is_the_band_of_the_analytic_residual_on_its_grid(
        kind, v_of_r, level):
    # on the default grid (+-60 %, 6001 points); level 1 keeps the whole grid: 1.2
    sh = design_shaper(kind, F, 0.0)
    expected = _band(v_of_r, level)
    assert sh.insensitivity(level) == pytest.approx(expected, abs=1e-12)
    if level == 0.05:
        assert sh.insensitivity() == pytest.approx(expected, abs=1e-12)    # the default
        # and the continuous band: (4 / pi) asin(level) for ZV, within a grid step
        width = {'zv': 4 / np.pi * np.arcsin(0.05), 'zvd': 4 / np.pi * np.arcsin(0.05 ** 0.5)}
        assert abs(expected - width[kind]) <= 2 * 1.2 / 6000
    if level == 1.0:
        assert expected == pytest.approx(1.2, abs=1e-12)


def test_an_ei_shaper_has_no_band_below_its_own_tolerance():
    # EI leaves vtol at its design frequency: under a lower level the centre fails
    assert design_shaper('ei', F, 0.0, vtol=0.05).insensitivity(0.01) == 0.0


def test_an_ei_design_the_solver_cannot_meet_is_refused_naming_the_damping():
    # large tolerances with damping: the solution followed from the undamped closed form
    # ends (near damping 0.185 here); the refusal says so and quotes the solver, on one line
    with pytest.raises(ConfigError, match=r'^damping: no EI shaper for damping 0\.2, vtol '
                                          r'0\.4: followed from the undamped closed form, the '
                                          r'solution ends near damping 0\.\d+ \(scipy fsolve: '
                                          r'The iteration is not making good progress, as '
                                          r'measured by the improvement [^\n]*\)$'):
        design_shaper('ei', F, 0.2, vtol=0.4)


def test_an_ei_shaper_is_named_and_keeps_its_tolerance():
    sh = design_shaper('ei', F, 0.1, vtol=0.07)
    assert (sh.kind, sh.vtol) == ('ei', 0.07)


def test_the_closed_loop_mode_takes_the_platforms_km_unless_given(carbon):
    from flexarm_core.control.modes import closed_loop_mode
    f_default = closed_loop_mode(carbon, 0.06082)
    assert f_default == closed_loop_mode(carbon, 0.06082, km=carbon.actuator.km)
    assert closed_loop_mode(carbon, 0.06082, km=0.25)[0] != pytest.approx(f_default[0],
                                                                          rel=1e-6)
    with pytest.raises(ValueError, match='^km: '):
        closed_loop_mode(carbon, 0.06082, km=0.0)
    with pytest.raises(ValueError, match='^a: '):
        closed_loop_mode(carbon, 0.06082, a=0.0)


def test_the_closed_loop_modes_of_a_damped_arm_keep_their_damping_in_order(carbon):
    # a damped beam (xi of (2.63)): its modes are damped, listed by frequency
    damped = build_model(carbon, 0.06082, {'type': 'two_mass', 'damping': 0.5})
    modes = closed_loop_modes(damped, carbon)
    assert len(modes) == 2
    assert modes[0][0] < modes[1][0]
    assert all(z > 1e-6 for _, z in modes)
    undamped = closed_loop_modes(build_model(carbon, 0.06082, {'type': 'two_mass'}), carbon)
    assert all(z == 0.0 for _, z in undamped)


def _singhose_v(amps, times, f, z):
    """Residual vibration of an impulse sequence (Singhose's definition), one frequency."""
    w = 2 * np.pi * f
    wd = w * np.sqrt(1 - z * z)
    c = np.sum(amps * np.exp(z * w * times) * np.cos(wd * times))
    s = np.sum(amps * np.exp(z * w * times) * np.sin(wd * times))
    return np.exp(-z * w * times[-1]) * np.hypot(c, s)


def test_the_residual_at_another_damping_is_the_definitions():
    sh = design_shaper('zv', F, 0.0)
    for z in (0.0, 0.1, 0.3):
        for f in (0.8 * F, F, 1.3 * F):
            np.testing.assert_allclose(sh.residual(f, damping=z),
                                       _singhose_v(sh.amplitudes, sh.times, f, z),
                                       rtol=1e-12, atol=1e-15)
    assert sh.residual(F, damping=0.1) > 1e-3 > sh.residual(F)   # the design damping: 0


def test_an_si_shaper_has_a_40_percent_band_by_default():
    assert design_shaper('si', F, Z).band == 0.4


def test_the_closed_loop_mode_refuses_a_non_positive_payload_naming_it(carbon):
    from flexarm_core.control.modes import closed_loop_mode
    with pytest.raises(ValueError, match='^payload: '):
        closed_loop_mode(carbon, 0.0)


@pytest.mark.parametrize('kwargs, words', [
    ({'kind': 'ei', 'frequency': F, 'vtol': 0.5}, '^vtol: '),       # (0, 0.5): open
    ({'kind': 'si', 'frequency': F, 'vtol': 0.7}, '^vtol: '),
    ({'kind': 'ei', 'frequency': F, 'vtol': 0.0}, '^vtol: '),
    ({'kind': 'zv', 'frequency': F, 'damping': 1.0}, '^damping: '),  # [0, 1): open
])
def test_a_shaper_tolerance_or_damping_at_its_open_bound_is_refused(kwargs, words):
    with pytest.raises(ConfigError, match=words):
        design_shaper(**kwargs)


def test_design_si_refuses_a_bad_mode_naming_it_and_defaults_to_a_40_percent_band():
    from flexarm_core.shaping import design_si
    with pytest.raises(ValueError, match='^frequency: '):
        design_si(0.0)
    with pytest.raises(ValueError, match='^damping: '):
        design_si(F, 1.0)
    assert design_si(F, Z).band == 0.4


@pytest.mark.parametrize('z', [0.05, 0.15])
def test_a_damped_si_shaper_holds_its_tolerance_over_its_band(z):
    # V <= vtol over f (1 -+ I/2) by Singhose's definition on a grid 65x finer than the
    # design's 61 points (between them V may exceed vtol by the LP's sampling: 1e-4 here)
    from flexarm_core.shaping import design_si
    sh = design_si(F, z, 0.05, 0.4)
    v = [_singhose_v(sh.amplitudes, sh.times, r * F, z) for r in np.linspace(0.8, 1.2, 4001)]
    assert max(v) <= 0.05 * (1 + 1e-4)


@pytest.mark.parametrize('kwargs, words', [
    ({'vtol': 0.5}, '^vtol: '), ({'vtol': 0.0}, '^vtol: '), ({'vtol': 0.7}, '^vtol: '),
    # under the LP's tolerance x 100: 1e-12 over a band of 1.5 was "met" (within HiGHS' 1e-7)
    ({'vtol': 5e-6}, r'^vtol: must be in \[1e-05, 0\.5\), got 5e-06$'),
    ({'damping': 1.5}, '^damping: '),
])
def test_design_si_refuses_a_tolerance_or_damping_out_of_its_open_range(kwargs, words):
    from flexarm_core.shaping import design_si
    with pytest.raises(ValueError, match=words):
        design_si(F, **kwargs)


@pytest.mark.parametrize('z', [0.0, 0.1])
def test_si_impulses_are_positive(z):
    # Singhose's SI shapers are sequences of positive impulses (no overshoot of the command)
    from flexarm_core.shaping import design_si
    for band in (0.3, 0.8):
        assert np.all(design_si(F, z, 0.05, band).amplitudes >= 0.0)


@pytest.mark.parametrize('band, vtol', [(0.01, 0.05), (0.01, 0.2), (0.05, 0.05), (0.05, 0.2)])
def test_a_narrow_band_si_shaper_is_as_short_as_positive_impulses_allow(band, vtol):
    # positive impulses summing to 1 within [0, t] are unit phasors spread over an arc of
    # omega t, and a convex combination of those is at least cos(omega t / 2) long (the two
    # end points, halves each, reach it): V <= vtol at the band's lowest frequency
    # f (1 - I/2) needs t >= acos(vtol) / (pi f (1 - I/2)).  On a narrow band the two-impulse
    # shaper at that length also holds the upper edge, so it is the optimum.  The LP bounds
    # P by a 16-sided polygon (it holds where |P| <= vtol cos(pi / 16), fails where
    # |P| > vtol) and places impulses on a grid of SI_GRID steps a period: the shortest
    # shaper is the first grid time at or after the bound, between the two circles' ones
    f = 1.0
    si = design_si(f, 0.0, vtol, band)
    low = 1.0 - band / 2.0
    step = 1.0 / (f * SI_GRID)
    shortest = math.acos(vtol) / (math.pi * f * low)
    polygon = math.acos(vtol * math.cos(math.pi / 16)) / (math.pi * f * low)
    first, last = (math.ceil(x / step - 1e-9) * step for x in (shortest, polygon))
    assert first - 1e-9 <= si.duration <= last + 1e-9
    assert np.max(si.residual(f * np.linspace(low, 1.0 + band / 2.0, 201))) <= vtol + 1e-9


def _segment_distance(p, q):
    # the distance from 0 to the segment p-q of the complex plane
    d = q - p
    s = min(1.0, max(0.0, -(p.real * d.real + p.imag * d.imag) / abs(d) ** 2))
    return abs(p + s * d)


@pytest.mark.parametrize('z', [0.05, 0.1])
def test_a_narrow_band_damped_si_shaper_is_as_short_as_two_impulses_allow(z):
    # with damping the residual of two impulses a, 1 - a at 0 and t is
    # |a exp(-z w t) + (1 - a) exp(i w_d t)| (the definition's phasor at the last impulse):
    # the best a gives the distance from 0 to the segment between those two points.  The
    # shortest t where it reaches vtol (at the band's lowest frequency, the binding edge of a
    # narrow band) is found by bisection on that geometry, outside the code; the LP's grid
    # (SI_GRID steps a damped period) and polygon (vtol cos(pi / 16) inside) bracket it
    f, band, vtol = 1.0, 0.01, 0.05
    si = design_si(f, z, vtol, band)
    w = 2 * math.pi * f * (1.0 - band / 2.0)
    wd = w * math.sqrt(1 - z * z)

    def reaches(t, level):
        p, q = complex(math.exp(-z * w * t), 0.0), complex(math.cos(wd * t), math.sin(wd * t))
        return _segment_distance(p, q) <= level

    def shortest(level):
        # the first t on a 1e-5 T scan, then bisection inside that scan step (the distance
        # falls to 0 near half a period and rises again: not monotone over a longer span)
        grid = np.arange(0.3, 0.6, 1e-5) / f
        k = next(i for i, t in enumerate(grid) if reaches(t, level))
        lo, hi = grid[k - 1], grid[k]
        for _ in range(60):
            t = 0.5 * (lo + hi)
            lo, hi = (lo, t) if reaches(t, level) else (t, hi)
        return hi

    step = 1.0 / (f * math.sqrt(1 - z * z) * SI_GRID)
    first = math.ceil(shortest(vtol) / step - 1e-9) * step
    last = math.ceil(shortest(vtol * math.cos(math.pi / 16)) / step - 1e-9) * step
    assert first - 1e-9 <= si.duration <= last + 1e-9


@pytest.mark.parametrize('amplitudes, times, words', [
    ([0.5, 0.5], [0.0], r'^shaper: amplitudes \(2,\) and times \(1,\) must be equal 1-D$'),
    ([[1.0]], [[0.0]], r'^shaper: amplitudes \(1, 1\) and times \(1, 1\) must be equal 1-D$'),
    ([], [], r'^shaper: amplitudes \(0,\) and times \(0,\) must be equal 1-D$'),
    ([0.5, 1.0], [0.0, 0.1], r'^shaper\.amplitudes: amplitudes must be finite and sum to 1, '
                             r'sum 1\.5$'),
    ([np.nan, 1.0], [0.0, 0.1], r'^shaper\.amplitudes: amplitudes must be finite'),
    ([0.5, 0.5], [0.1, 0.2], r'^shaper\.times: times must start at 0 and increase$'),
    ([0.5, 0.5], [0.0, 0.0], r'^shaper\.times: times must start at 0 and increase$'),
])
def test_a_shaper_that_is_no_impulse_sequence_is_refused_naming_the_field(amplitudes, times,
                                                                          words):
    # amplitudes and times of one length, one dimension, at least one impulse; amplitudes
    # summing to 1 (the shaped move keeps its size); times from 0, increasing
    with pytest.raises(ConfigError, match=words):
        Shaper('zv', amplitudes, times, F, 0.0)


def test_an_si_design_is_named_si_in_its_json():
    si = design_si(F, 0.0, 0.05, 0.2)
    assert si.kind == 'si' and si.as_dict()['type'] == 'si'
    assert math.fsum(si.amplitudes) == pytest.approx(1.0, abs=1e-12)


@pytest.mark.parametrize('spec', [{'type': 'distributed', 'modes': 3},
                                  {'type': 'lumped', 'n': 4}])
def test_the_closed_loop_modes_are_listed_by_frequency(carbon, spec):
    # the eigenvalue solver returns the poles in no particular order (here 30.9, 1.15 and
    # 99.7 Hz for the distributed beam): the modes come out lowest first, as documented
    modes = closed_loop_modes(build_model(carbon, 0.06082, spec), carbon)
    freqs = [f for f, _ in modes]
    assert len(freqs) == (spec.get('modes') or spec.get('n'))
    assert freqs == sorted(freqs) and len(set(freqs)) == len(freqs)


@pytest.mark.parametrize('z, vtol', [(0.1, 0.001), (0.1, 0.0005)])
def test_an_ei_shaper_the_fits_start_badly_is_found_by_following_the_damping(z, vtol):
    # Singhose's fits start the exact solve outside its basin here (refused before): the
    # solution followed in damping from the undamped closed form must meet the EI's
    # definition, checked on Singhose's residual (_singhose_v, written from the paper):
    # V = vtol at the design mode and a maximum there, V = 0 at one frequency each side
    sh = design_shaper('ei', F, z, vtol=vtol)
    v = [_singhose_v(sh.amplitudes, sh.times, F * r, z) for r in (1.0 - 1e-4, 1.0, 1.0 + 1e-4)]
    assert v[1] == pytest.approx(vtol, abs=2e-9)      # the solve's residual bound, 1e-9
    assert v[0] < v[1] and v[2] < v[1]
    for side in (np.linspace(0.8, 1.0, 20001), np.linspace(1.0, 1.2, 20001)):
        # the grid's step 1e-5 puts a sample within 5e-6 of the zero, where V <= |V'| 5e-6
        assert min(_singhose_v(sh.amplitudes, sh.times, F * r, z) for r in side) < 1e-4
    assert np.all(sh.amplitudes > 0)


@pytest.mark.parametrize('kwargs, words', [
    ({'grid': 1}, r'^grid: must be an integer >= 2, got 1$'),      # hung: impulses in phase
    ({'grid': 0}, r'^grid: must be an integer >= 2, got 0$'),      # divided by zero
    ({'grid': 50.0}, r'^grid: must be an integer >= 2, got 50\.0$'),
    ({'angles': 2}, r'^angles: must be an integer >= 3, got 2$'),  # an unbounded "polygon"
    ({'points': 1}, r'^points: must be an integer >= 2, got 1$'),
    ({'points': True}, r'^points: must be an integer >= 2, got True$'),
])
def test_design_si_refuses_a_discretisation_that_cannot_bound_the_band(kwargs, words):
    with pytest.raises(ConfigError, match=words):
        design_si(F, 0.0, 0.05, 0.4, **kwargs)


def test_a_shaper_made_from_lists_of_integers_holds_float_arrays():
    # the frozen shaper normalises what it is given: the one-impulse shaper written as [1]
    # at [0] holds float arrays (a list would repeat under * 2 instead of doubling)
    sh = Shaper('zv', [1], [0], F, 0.0)
    for arr in (sh.amplitudes, sh.times):
        assert isinstance(arr, np.ndarray) and arr.dtype == np.float64
    np.testing.assert_array_equal(2 * sh.amplitudes, [2.0])
    np.testing.assert_array_equal(sh.residual([F, 2 * F]), [1.0, 1.0])   # one impulse: V = 1


def test_design_si_accepts_its_coarsest_discretisation():
    # the bounds themselves: 2 grid steps a period, a triangle, the band's two ends
    si = design_si(F, 0.0, 0.05, 0.4, grid=2, angles=3, points=2)
    assert np.all(si.residual(F * np.array([0.8, 1.2])) <= 0.05 + 1e-9)
    half_periods = si.times * 2.0 * F                             # on the half-period grid
    np.testing.assert_allclose(half_periods, np.round(half_periods), atol=1e-9)
