"""The README's promises that are commands: its hand-start section, run as written."""

import os
from pathlib import Path
import re
import signal
import subprocess
import sys

ROOT = Path(__file__).resolve().parent.parent


def _block(marker):
    text = (ROOT / 'README.md').read_text()
    m = re.search(rf'<!-- {marker} -->\n```bash\n(.*?)```\n<!-- /{marker} -->', text, re.S)
    assert m, f'README has no {marker} block'
    return m.group(1)


def test_the_readme_hand_start_section_runs_as_written(tmp_path, ros_domain):
    script = _block('hand-start')
    # the one change: the README's domain id becomes this test's reserved one
    assert 'export ROS_DOMAIN_ID=17 ' in script
    script = script.replace('ROS_DOMAIN_ID=17', f'ROS_DOMAIN_ID={ros_domain}')
    env = dict(os.environ, PATH=f'{Path(sys.executable).parent}:{os.environ["PATH"]}')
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
                 'trajectory_server', 'adaptive_controller', 'recorder'):
        assert f'/flexarm/{node}\n' in out
    assert re.search(r'^average rate: [1-9]', out, re.M)
    assert re.search(r'^- tip\n- tip_d34$', out, re.M)          # the hold's reference
    assert re.search(r'^accepted: .* -> 0\.5 rad', out, re.M)
    assert 'Set parameter successful' in out and 'Double value is: 0.04' in out
    assert 'std_srvs.srv.Trigger_Response(success=True' in out
    assert '/flexarm/joint_states' in out and (tmp_path / 'handrun').is_dir()
