"""``flexarm sweep``: grids, rows, linearity, and the same table on a dask cluster."""

import re

import numpy as np
import pytest
import yaml

from flexarm_core.errors import ConfigError
from flexarm_core.study.sweep import grid_points, parse_grid, sweep, write_table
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
    from flexarm_core.study.sweep import local_cluster
    with local_cluster(workers=2) as addr:      # dask's scheduler and two worker processes
        assert main(args + ['--scheduler', addr, '--out', str(tmp_path / 'dask.csv')]) == 0
    assert (tmp_path / 'dask.csv').read_text() == (tmp_path / 'local.csv').read_text()
    rows = (tmp_path / 'local.csv').read_text().splitlines()
    assert len(rows) == 1 + 3 * 2 * 2
    assert np.isfinite([float(x) for x in rows[1].split(',')[3:]]).all()


def test_a_point_that_cannot_run_is_refused_before_the_sweep_naming_the_key(tmp_path, capsys):
    sc = _linear_scenario(tmp_path)
    out = tmp_path / 't.csv'
    for grid, match in (('controller.z_factor=1.0,abc', r'--grid: controller\.z_factor=abc: '
                         r"could not convert string to float: 'abc'"),
                        ('controller.a=0.02,-1',
                         r'--grid: controller\.a=-1: .*a: must be > 0, got -1\.0')):
        assert main(['sweep', sc, '--grid', grid, '--out', str(out)]) == 2
        err = capsys.readouterr().err
        assert re.search('flexarm sweep: error: ' + match, err), err
        assert 'sweep: 1/' not in err                                # no point ran
    assert main(['sweep', sc, '--payloads', '0.02,x', '--out', str(out)]) == 2
    assert "--payloads: '0.02,x'" in capsys.readouterr().err
    assert main(['sweep', sc, '--out', str(tmp_path / 'bad.txt')]) == 2
    err = capsys.readouterr().err
    assert "--out: only .csv tables are written, got 'bad.txt'" in err and 'sweep: 1/' not in err
    assert not out.exists()


def test_a_scheduler_that_is_malformed_or_not_there_is_one_error_line(tmp_path, capsys):
    pytest.importorskip('distributed')
    import socket
    with socket.socket() as s:              # a port nobody listens on
        s.bind(('127.0.0.1', 0))
        port = s.getsockname()[1]
    sc = _linear_scenario(tmp_path)
    for addr, said in ((f'tcp://127.0.0.1:{port}', 'no dask scheduler answered at'),
                       ('xx::', "'xx::' is not a scheduler address")):
        assert main(['sweep', sc, '--scheduler', addr, '--out', str(tmp_path / 'x.csv')]) == 2
        err = capsys.readouterr().err
        assert f'flexarm sweep: error: --scheduler: {said}' in err and 'sweep: 1/' not in err


def _listening(pids):
    """Local (address, port) of every TCP socket the processes ``pids`` listen on."""
    import os
    inodes = set()
    for pid in pids:
        try:
            for fd in os.listdir(f'/proc/{pid}/fd'):
                link = os.readlink(f'/proc/{pid}/fd/{fd}')
                if link.startswith('socket:['):
                    inodes.add(link[8:-1])
        except OSError:
            continue
    found = []
    for table in ('/proc/net/tcp', '/proc/net/tcp6'):
        for line in open(table).read().splitlines()[1:]:
            f = line.split()
            if f[3] == '0A' and f[9] in inodes:            # LISTEN
                addr, port = f[1].split(':')
                found.append((addr, int(port, 16)))
    return found


def test_the_local_cluster_listens_on_the_loopback_only():
    pytest.importorskip('distributed')
    import os
    from flexarm_core.study.sweep import local_cluster

    def descendants(root):
        kids = {}
        for d in os.listdir('/proc'):
            if d.isdigit():
                try:
                    ppid = int(open(f'/proc/{d}/stat').read().rsplit(')', 1)[1].split()[1])
                except OSError:
                    continue
                kids.setdefault(ppid, []).append(int(d))
        out, todo = [], [root]
        while todo:
            p = todo.pop()
            out.append(p)
            todo.extend(kids.get(p, []))
        return out[1:]
    with local_cluster(workers=2):
        socks = _listening(descendants(os.getpid()))
    # scheduler, nanny and worker servers, the scheduler's and workers' http servers
    assert len(socks) >= 5, socks
    loopback = {'0100007F', '00000000000000000000000001000000'}    # 127.0.0.1, ::1
    assert all(a in loopback for a, _ in socks), socks
    assert 8787 not in {p for _, p in socks}
