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
