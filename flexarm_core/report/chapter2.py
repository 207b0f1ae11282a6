"""Chapter 2 page: the platforms' models (frequencies, gains, the two-mass check)."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from flexarm_core.report.page import extras, Row, table


def chapter2(out: Path) -> str:
    """Tables 2.1-2.6: the platform files against the printed data."""
    from flexarm_core.control.motor import gains_from_a, gains_from_budget
    from flexarm_core.platforms import load_platform
    dur, carbon, glass = (load_platform(n) for n in ('duraluminium', 'carbon_fibre',
                                                     'glass_fibre'))
    exact = 1e-9                 # data entry: the file must hold the printed number
    rows = [
        Row("Young's modulus E (Pa)", 'Table 2.1, p. 39', 6.89e10, dur.link.youngs_modulus,
            exact),
        Row('tensile yield strength σe (Pa)', 'Table 2.1, p. 39', 1.45e8,
            dur.link.yield_strength, exact),
        Row('cross-section inertia Iz (m⁴)', 'Table 2.2, p. 39', 1.858e-9, dur.link.iz, exact),
        Row('beam length l (m)', 'Table 2.2, p. 39', 0.87, dur.link.length, exact,
            note='the text (p. 38) says 0.89 m; the table is used'),
        Row('beam mass mb (kg)', 'Table 2.2, p. 39', 0.160, dur.link.mass, exact),
        Row('nominal payload inertia Jp (kg m²)', 'Table 2.2, p. 39', 2.95e-4,
            dur.payload.inertia, exact),
        Row('minimum payload (kg)', 'Table 2.2, p. 39', 0.96, dur.payload.min, exact),
        Row('nominal payload (kg)', 'Table 2.2, p. 39', 1.9, dur.payload.nominal, exact),
        Row('maximum payload (kg)', 'Table 2.2, p. 39', 3.06, dur.payload.max, exact),
        Row('motor inertia Jm (kg m², read link side)', 'Table 2.3, p. 39', 0.055,
            dur.actuator.j_link, exact,
            note='read as seen from the link (../platforms.md); chapter 4 needs other motor '
                 'constants (duraluminium_ch4, chapter 4 page)'),
        Row('viscous friction ν (N m s, read link side)', 'Table 2.3, p. 39', 56.05e-3,
            dur.actuator.nu_link, exact),
        Row('motor constant Km (N m/V)', 'Table 2.3, p. 39', 0.226, dur.actuator.km, exact),
        Row('reduction nr', 'Table 2.3, p. 39', 50.0, float(dur.actuator.nr), exact),
        Row('servo amplifier command range (V)', 'p. 39', 9.64, dur.actuator.v_max, exact),
    ]
    act = carbon.actuator
    g21 = gains_from_budget(act.jm, act.nu, act.km, act.nr, carbon.link.stiffness, 0.8, 0.2)
    g21a = gains_from_a(act.jm, act.nu, act.km, 0.02)
    rows += [
        Row('motor inertia Jm (kg m², motor side)', 'Table 2.4, p. 42', 6.873e-5, act.jm,
            exact),
        Row('viscous friction ν (N m s, motor side)', 'Table 2.4, p. 42', 1.041e-3, act.nu,
            exact),
        Row('motor constant Km (N m/V)', 'Table 2.4, p. 42', 0.21, act.km, exact),
        Row('Km behind the gains of chapters 3 and 5 (N m/V)', 'Table 2.4, p. 42', 0.21,
            act.km_thesis, exact, status='not reproducible',
            note=f'with Km = 0.21, (3.4) at a = 0.02 s gives Kpm = {g21a.kpm:.3f}, Kvm = '
                 f'{g21a.kvm:.4f} (printed 0.760, 0.0258, p. 126) and (3.14) Kvm = '
                 f'{g21.kvm:.4f}, a = {g21.a:.5f} (printed 0.0639, 0.00888, p. 65); Km = 0.226 '
                 'gives every printed gain of chapters 3 and 5 within 0.1 % (chapter 3 page), '
                 'so those chapters use 0.226'),
        Row('reduction nr', 'Table 2.4, p. 42', 50.0, float(act.nr), exact),
        Row("carbon link: Young's modulus (Pa)", 'Table 2.5, p. 45', 122.7e9,
            carbon.link.youngs_modulus, exact),
        Row('carbon link: Iz (m⁴)', 'Table 2.5, p. 45', 3.017e-12, carbon.link.iz, exact),
        Row('carbon link: length (m)', 'Table 2.5, p. 45', 0.7, carbon.link.length, exact),
        Row('carbon link: minimum payload (kg)', 'Table 2.5, p. 45', 0.02134,
            carbon.payload.min, exact),
        Row('carbon link: nominal payload (kg)', 'Table 2.5, p. 45', 0.06082,
            carbon.payload.nominal, exact),
        Row('carbon link: maximum payload (kg)', 'Table 2.5, p. 45', 0.19992,
            carbon.payload.max, exact),
        Row("glass link: Young's modulus (Pa)", 'Table 2.6, p. 45', 39e9,
            glass.link.youngs_modulus, exact),
        Row('glass link: Iz (m⁴)', 'Table 2.6, p. 45', 3.976e-12, glass.link.iz, exact),
        Row('glass link: length (m)', 'Table 2.6, p. 45', 1.0, glass.link.length, exact),
        Row('glass link: nominal payload (kg)', 'Table 2.6, p. 45', 0.04376,
            glass.payload.nominal, exact),
    ]
    nl = glass.nonlinear
    rows += [Row(f'glass link, nonlinear model (2.65): {k}', 'Table 2.6, p. 45', v,
                 getattr(nl, k), exact)
             for k, v in (('alpha', 8.7907), ('beta', 0.5139), ('xi', 0.0458),
                          ('gamma', 0.4462))]
    more = [('not used by flexarm: shear modulus G (Table 2.1)', '2.58e10 Pa'),
            ('not used: density ρV (Table 2.1)', '2.7 printed, evidently 2700 kg/m³'),
            ('beam masses the tables do not give (carbon, glass): from an assumed density',
             f'{carbon.link.mass * 1e3:.1f} g, {glass.link.mass * 1e3:.1f} g '
             '(../platforms.md)')]
    rows = [r if r.status is not None else replace(r, kind='data') for r in rows]
    return ('# Chapter 2\n\nThe platform files of config/platforms against the printed data '
            '(a data check, tolerance 1e-9: `consistent`, never counted as reproduced).  '
            'Where a chapter needs other values than its '
            'table, the row says so; the variant platforms are on the chapter pages.\n\n'
            + table(rows) + extras(more))
