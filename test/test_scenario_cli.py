"""Scenarios and `flexarm simulate`: overrides, JSON keys, refusals that write nothing."""

import json
import subprocess
import sys

import pytest
import yaml

from flexarm_core.errors import ConfigError
from flexarm_core.scenario import default_scenario_path, load_scenario
from flexarm_ros.cli import main

KEYS = ('overshoot', 'settling_time', 'steady_state_error', 'max_tracking_error',
        'residual_vibration', 'peak_voltage', 'energy')


def test_simulate_json_has_the_documented_keys_and_a_plot(tmp_path, capsys):
    png = tmp_path / 'out.png'
    assert main(['simulate', '--json', '--plot', str(png)]) == 0
    report = json.loads(capsys.readouterr().out)
    for k in KEYS:
        assert k in report
    assert png.stat().st_size > 10_000
    assert report['platform'] == 'carbon_fibre'


def test_set_overrides_dotted_keys(capsys):
    assert main(['simulate', '--json', '--set', 'payload=0.09982',
                 '--set', 'controller.a=0.03']) == 0
    report = json.loads(capsys.readouterr().out)
    assert report['payload'] == 0.09982
    sc = load_scenario(None, ['controller.a=0.03'])
    assert sc.data['controller']['a'] == 0.03


def test_the_motor_loop_alone_tracks_the_ramp_with_the_lag_of_m_s(capsys):
    # a ramp of slope r through M(s) = 1/(a s + 1)^2 lags by 2 a r at steady slope, plus
    # r T / 2 for the zero-order hold of the sampled reference; the motor angle (not the
    # tip) is the loop output; tuned with the plant's own Km
    sc = load_scenario(None, ['controller.inner_loop=analog', 'controller.km=platform',
                              'reference.slope=0.5',
                              'reference.target=1.0', 'duration=2.5'])
    res, _ = sc.run()
    k = int(round(1.5 / 0.002))
    lag = res.reference[k, 0] - res.theta_m[0, k]
    assert lag == pytest.approx(2 * 0.02 * 0.5 + 0.5 * 0.002 / 2, rel=1e-6)


@pytest.mark.parametrize('override,message', [
    ('payload=-0.1', r'payload: must be > 0'),
    ('sample_time=0', r'sample_time: must be > 0'),
    ('model.type=quantum', r"model.type: unknown model 'quantum'"),
    ('controller.a=-1', r'a: must be > 0'),
    ('noise.strain_std=-1', r'noise.strain_std: must be >= 0'),
    ('reference.slope=0', r'reference.slope: must be > 0'),
    ('colour=red', r'colour: unknown key'),
])
def test_bad_scenarios_are_refused_naming_file_and_key(override, message):
    with pytest.raises(ConfigError, match=message):
        load_scenario(None, [override])


def test_a_refused_file_writes_nothing_and_exits_2(tmp_path, capsys):
    data = yaml.safe_load(default_scenario_path().read_text())
    data['model'] = {'type': 'lumped', 'n': 0}
    bad = tmp_path / 'bad.yaml'
    bad.write_text(yaml.safe_dump(data))
    png = tmp_path / 'never.png'
    assert main(['simulate', str(bad), '--json', '--plot', str(png)]) == 2
    cap = capsys.readouterr()
    assert cap.out == ''
    assert 'bad.yaml' in cap.err and 'model.masses' in cap.err and '>= 1' in cap.err
    assert not png.exists()


def test_the_flexarm_console_script_runs():
    out = subprocess.run([sys.executable, '-m', 'flexarm_ros.cli', 'simulate', '--json'],
                         capture_output=True, text=True, check=True)
    assert json.loads(out.stdout)['controller'] == 'motor_pd'


def test_the_lazy_verb_table_matches_what_each_module_registers():
    # `flexarm --help` lists the verbs from cli.VERBS without importing their modules; each
    # module registers exactly the verbs the table maps to it, under the same help text
    import argparse
    import importlib
    from flexarm_ros.cli import VERBS
    for module in dict.fromkeys(m for m, _ in VERBS.values()):
        parser = argparse.ArgumentParser()
        sub = parser.add_subparsers()
        importlib.import_module(f'flexarm_ros.{module}').register(sub)
        helps = {a.dest: a.help for a in sub._choices_actions}
        assert set(helps) == {v for v, (m, _) in VERBS.items() if m == module}, module
        for verb, text in helps.items():
            assert VERBS[verb][1] == text, verb
