"""``flexarm sweep``: grids, rows, linearity, and the same table on a dask cluster."""

import numpy as np
import pytest
import yaml

from flexarm_core.errors import ConfigError
from flexarm_core.sweep import grid_points, parse_grid, sweep, write_table
from flexarm_ros.cli import main


def _linear_scenario(tmp_path):
    # the wave controller on the linear single-mass arm, no noise, no saturation: linear
    data = {'name': 'lin', 'platform': 'carbon_fibre', 'km': 'thesis', 'payload': 0.06082,
            'model': {'type': 'single_mass'}, 'sample_time': 0.002, 'duration': 3.0,
            'v_max': 50.0, 'sensors': {'encoder': False},
            'reference': {'type': 'step', 'target': 1.0, 't0': 0.1},
            'controller': {'type': 'wave', 'mode': 'force', 'a': 0.02,
                           'compensate_coupling': True, 'km': 'thesis'}}
    p = tmp_path / 'lin.yaml'
    p.write_text(yaml.safe_dump(data))
    return str(p)


def test_a_grid_is_the_product_of_its_keys_the_last_varying_fastest():
    g = parse_grid(['a=1,2', 'b=x,y,z'])
    assert grid_points(g) == [{'a': '1', 'b': 'x'}, {'a': '1', 'b': 'y'}, {'a': '1', 'b': 'z'},
                              {'a': '2', 'b': 'x'}, {'a': '2', 'b': 'y'}, {'a': '2', 'b': 'z'}]
    for bad, match in (('a', 'expected KEY=V1,V2'), ('a=', 'expected KEY=V1,V2'),
                       ('=1', 'expected KEY=V1,V2')):
        with pytest.raises(ConfigError, match=match):
            parse_grid([bad])
    with pytest.raises(ConfigError, match='a given twice'):
        parse_grid(['a=1', 'a=2'])
    with pytest.raises(ConfigError, match=r'--out: only \.csv'):
        write_table([{'a': 1}], 'x.parquet')


def test_a_linear_loop_scales_its_metrics_with_the_move(tmp_path):
    # Linear plant and controller, no noise, no saturation, a step: doubling the move doubles
    # the residual vibration, the tracking error and the peak voltage, quadruples the energy
    # (its integrand |Km nr V theta_m'| is quadratic in the move), leaves the overshoot
    sc = _linear_scenario(tmp_path)
    rows = sweep(sc, parse_grid(['reference.target=0.5,1.0']), [0.02134, 0.09982], seeds=1)
    assert len(rows) == 4 and [r['reference.target'] for r in rows] == ['0.5'] * 2 + ['1.0'] * 2
    half, full = rows[:2], rows[2:]
    for h, f in zip(half, full):
        assert h['payload'] == f['payload']
        for key in ('residual_vibration', 'max_tracking_error', 'peak_voltage'):
            assert f[key] == pytest.approx(2 * h[key], rel=1e-9), key
        assert f['energy'] == pytest.approx(4 * h['energy'], rel=1e-9)
        assert f['overshoot'] == pytest.approx(h['overshoot'], rel=1e-9, abs=1e-12)


def test_the_sweep_on_a_dask_cluster_writes_the_same_table_as_in_process(tmp_path):
    pytest.importorskip('distributed')
    sc = _linear_scenario(tmp_path)
    args = ['sweep', sc, '--grid', 'controller.z_factor=0.7,1.0,1.4', '--grid',
            'reference.target=0.5,1.0', '--payloads', '0.02134,0.06082', '--seeds', '1']
    assert main(args + ['--out', str(tmp_path / 'local.csv')]) == 0
    from flexarm_core.sweep import local_cluster
    with local_cluster(workers=2) as addr:      # dask's scheduler and two worker processes
        assert main(args + ['--scheduler', addr, '--out', str(tmp_path / 'dask.csv')]) == 0
    assert (tmp_path / 'dask.csv').read_text() == (tmp_path / 'local.csv').read_text()
    rows = (tmp_path / 'local.csv').read_text().splitlines()
    assert len(rows) == 1 + 3 * 2 * 2
    assert np.isfinite([float(x) for x in rows[1].split(',')[3:]]).all()
