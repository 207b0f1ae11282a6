"""Platform files: thesis values load, bad files are refused with file, key and bound."""

import math

import pytest
import yaml

from flexarm_core.errors import ConfigError
from flexarm_core.paths import config_dir
from flexarm_core.platforms import available_platforms, load_platform


def test_every_shipped_platform_loads():
    names = available_platforms()
    assert {'carbon_fibre', 'glass_fibre', 'duraluminium', 'duraluminium_ch4'} <= set(names)
    for n in names:
        assert load_platform(n).name == n


def test_carbon_fibre_matches_tables_2_4_and_2_5(carbon):
    assert carbon.actuator.jm == 6.873e-5 and carbon.actuator.km == 0.21
    assert carbon.actuator.km_thesis == 0.226
    assert carbon.link.youngs_modulus == 122.7e9 and carbon.link.length == 0.7
    # solid rod with Iz = 3.017e-12 m^4 has a 2.80 mm diameter (THESIS-NOTES)
    assert carbon.link.diameter == pytest.approx(2.80e-3, rel=2e-3)
    # ~6.9 g at 1600 kg/m^3 (THESIS-NOTES)
    assert carbon.link.mass == pytest.approx(6.9e-3, rel=0.01)
    assert carbon.link.stiffness == pytest.approx(3 * 122.7e9 * 3.017e-12 / 0.7, rel=1e-12)


def test_duraluminium_matches_tables_2_1_to_2_3_as_printed():
    p = load_platform('duraluminium')
    link, act, pay = p.link, p.actuator, p.payload
    # Table 2.1 (E, sigma_e), Table 2.2 (Iz, l, m_b, Jp; payloads 0.96 / 1.9 / 3.06 kg)
    assert (link.youngs_modulus, link.yield_strength) == (6.89e10, 1.45e8)
    assert (link.iz, link.length, link.mass) == (1.858e-9, 0.87, 0.160)
    assert (pay.min, pay.nominal, pay.max, pay.inertia) == (0.96, 1.9, 3.06, 2.95e-4)
    # Table 2.3 (Jm, nu, Km, nr; Jm and nu read as seen from the link, docs/platforms.md,
    # so stored on the motor side divided by nr^2) and the servo's +-9.64 V (section 2.6.1)
    assert (act.km, act.nr, act.v_max) == (0.226, 50, 9.64)
    assert act.jm * 50 ** 2 == pytest.approx(0.055, rel=1e-12)
    assert act.nu * 50 ** 2 == pytest.approx(56.05e-3, rel=1e-12)


def test_glass_fibre_matches_tables_2_4_and_2_6_as_printed():
    p = load_platform('glass_fibre')
    link, act, pay, nl = p.link, p.actuator, p.payload, p.nonlinear
    # Table 2.6: E, Iz, l, the nominal 43.76 g (range to 101 g, section 2.6.3) ...
    assert (link.youngs_modulus, link.iz, link.length) == (39e9, 3.976e-12, 1.0)
    assert (pay.nominal, pay.min, pay.max) == (0.04376, 0.04376, 0.101)
    # ... and the identified nonlinear model (2.67): alpha, beta, xi, gamma
    assert (nl.alpha, nl.beta, nl.xi, nl.gamma) == (8.7907, 0.5139, 0.0458, 0.4462)
    # Table 2.4: the motor of the composite rigs
    assert (act.jm, act.nu, act.km, act.nr) == (6.873e-5, 1.041e-3, 0.21, 50)
    # alpha of (2.65) is c/(m l^2) = 3 E Iz / (m l^3) of the linear part: 10.63 1/s^2 at
    # 43.76 g from Table 2.6's E and Iz, against the identified 8.79 (17 % softer)
    assert 3 * 39e9 * 3.976e-12 / (0.04376 * 1.0) == pytest.approx(10.63, abs=5e-3)
    assert nl.alpha / p.omega0(0.04376) ** 2 == pytest.approx(8.7907 / 10.63, rel=1e-3)


def test_chapter_4_variant_gives_the_quoted_frequencies():
    p = load_platform('duraluminium_ch4')
    # chapter 4: 5.96 Hz at 1 kg and 2.66 Hz at 5 kg (within 1 %)
    assert p.omega0(1.0) / (2 * math.pi) == pytest.approx(5.96, rel=0.01)
    assert p.omega0(5.0) / (2 * math.pi) == pytest.approx(2.66, rel=0.01)


def _write(tmp_path, data):
    path = tmp_path / 'bad.yaml'
    path.write_text(yaml.safe_dump(data))
    return path


def _base():
    with open(config_dir() / 'platforms' / 'carbon_fibre.yaml') as fh:
        return yaml.safe_load(fh)


def test_unknown_key_is_refused_naming_file_and_key(tmp_path):
    data = _base()
    data['link']['youngs_modulos'] = 1.0
    path = _write(tmp_path, data)
    with pytest.raises(ConfigError, match=r'bad\.yaml: link\.youngs_modulos: unknown key'):
        load_platform(path)


def test_missing_key_is_refused_naming_file_and_key(tmp_path):
    data = _base()
    del data['actuator']['km']
    path = _write(tmp_path, data)
    with pytest.raises(ConfigError, match=r'bad\.yaml: actuator\.km: missing required key'):
        load_platform(path)


def test_non_positive_mass_is_refused_with_the_bound(tmp_path):
    data = _base()
    data['payload']['nominal'] = 0.0
    path = _write(tmp_path, data)
    with pytest.raises(ConfigError, match=r'bad\.yaml: payload\.nominal: must be > 0, got 0'):
        load_platform(path)


def test_payload_outside_its_range_is_refused(tmp_path):
    data = _base()
    data['payload']['nominal'] = 1.0
    with pytest.raises(ConfigError, match=r'payload\.nominal: must satisfy min <= nominal'):
        load_platform(_write(tmp_path, data))


def test_unknown_platform_name_lists_the_known_ones():
    with pytest.raises(ConfigError, match='available: carbon_fibre'):
        load_platform('aluminum')


def test_config_error_is_a_value_error():
    assert issubclass(ConfigError, ValueError)
