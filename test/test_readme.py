"""The README's quick start, run as written.

Where ros2cli is installed the block runs with it; where it is not (it is not on PyPI), a
``ros2`` on the PATH hands each verb to the ``flexarm`` command's equivalent, which takes the
same arguments: ``ros2 launch`` -> ``flexarm launch``, ``ros2 run PKG EXE`` -> ``flexarm run
EXE``, ``ros2 topic|node|service|param|bag`` -> ``flexarm topic|...``.
"""

import os
from pathlib import Path
import re
import shutil
import signal
import subprocess
import sys

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
SHIM = """#!/usr/bin/env bash
# ros2 -> flexarm: the verbs the README uses, their arguments unchanged
verb=$1; shift
case "$verb" in
  run) shift; exec flexarm run "$@" ;;                 # ros2 run PKG EXE ... -> run EXE ...
  launch|topic|node|service|param|bag) exec flexarm "$verb" "$@" ;;
  *) echo "ros2 $verb: no flexarm equivalent" >&2; exit 2 ;;
esac
"""


def _block(marker):
    text = (ROOT / 'README.md').read_text()
    m = re.search(rf'<!-- {marker} -->\n```bash\n(.*?)```\n<!-- /{marker} -->', text, re.S)
    assert m, f'README has no {marker} block'
    return m.group(1)


def test_the_readme_is_short_enough_to_read_in_ten_minutes():
    lines = (ROOT / 'README.md').read_text().splitlines()
    assert len(lines) <= 200
    assert not [ln for ln in lines if len(ln) > 200 and not ln.startswith('|')]


def test_every_page_the_readme_links_exists():
    text = (ROOT / 'README.md').read_text()
    links = re.findall(r'\]\(([^)#]+)\)', text)
    assert links
    missing = [link for link in links if not (ROOT / link).exists()]
    assert not missing


def _ros2_path(tmp_path):
    """A PATH whose ``ros2`` is the real one if installed, else the shim to flexarm."""
    path = f'{Path(sys.executable).parent}:{os.environ["PATH"]}'
    if shutil.which('ros2', path=path):
        return path
    shim = tmp_path / 'bin'
    shim.mkdir()
    (shim / 'ros2').write_text(SHIM)
    (shim / 'ros2').chmod(0o755)
    return f'{shim}:{path}'


def test_the_readme_quick_start_runs_as_written(tmp_path, ros_domain):
    script = _block('hand-start')
    # the one change: the README's domain id becomes this test's reserved one
    assert 'export ROS_DOMAIN_ID=17 ' in script
    script = script.replace('ROS_DOMAIN_ID=17', f'ROS_DOMAIN_ID={ros_domain}')
    env = dict(os.environ, PATH=_ros2_path(tmp_path))
    log_out, log_err = tmp_path / 'stdout.txt', tmp_path / 'stderr.txt'
    with open(log_out, 'w') as fo, open(log_err, 'w') as fe:
        # files, not pipes: a step that fails must not leave the test waiting on the pipes
        # the background nodes still hold
        proc = subprocess.Popen(['bash', '-x', '-e', '-c', script], cwd=tmp_path, env=env,
                                stdout=fo, stderr=fe, start_new_session=True)
        try:
            proc.wait(timeout=240)
        except subprocess.TimeoutExpired:
            pass
        finally:
            try:
                os.killpg(proc.pid, signal.SIGKILL)          # nothing of it survives the test
            except ProcessLookupError:
                pass
            proc.wait()
    out, err = log_out.read_text(), log_err.read_text()
    steps = [ln for ln in err.splitlines() if ln.startswith('+ ')]
    assert proc.returncode == 0, f'stopped at {steps[-1:]}:\n{out[-1500:]}\n{err[-2500:]}'
    for node in ('plant_sim', 'strain_torque_estimator', 'payload_estimator',
                 'trajectory_server', 'adaptive_controller'):
        assert f'/flexarm/{node}\n' in out
    assert re.search(r'^- tip$', out, re.M)                     # the hold's reference
    assert 'Set parameter successful' in out and 'Double value is: 0.04' in out
    assert 'std_srvs.srv.Trigger_Response(success=True' in out
    assert '/flexarm/joint_states' in out
    # the bag holds the move: the reference went to the goal and the motor followed it
    from rosbags.highlevel import AnyReader
    with AnyReader([tmp_path / 'handrun']) as reader:
        ref, motor = [], []
        for conn, _t, raw in reader.messages():
            msg = reader.deserialize(raw, conn.msgtype)
            if conn.topic == '/flexarm/reference':
                ref.append(msg.position[list(msg.name).index('tip')])
            elif conn.topic == '/flexarm/joint_states':
                motor.append(msg.position[list(msg.name).index('motor')])
    assert ref and motor
    np.testing.assert_allclose(ref[0], 0.0, atol=1e-9)          # it held until the goal
    np.testing.assert_allclose(ref[-1], 0.5, atol=1e-9)         # and then went there
    assert abs(motor[-1] - 0.5) < 0.05
