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
    proc = subprocess.Popen(['bash', '-e', '-c', script], cwd=tmp_path, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    try:
        out, err = proc.communicate(timeout=240)
    finally:
        try:
            os.killpg(proc.pid, signal.SIGKILL)          # nothing of it survives the test
        except ProcessLookupError:
            pass
    assert proc.returncode == 0, out[-2000:] + err[-3000:]
    for node in ('plant_sim', 'strain_torque_estimator', 'payload_estimator',
                 'trajectory_server', 'robust_controller', 'recorder'):
        assert f'/flexarm/{node}\n' in out
    assert 'average rate: ' in out
    assert re.search(r'^accepted: .* -> 0\.5 rad', out, re.M)
    assert 'Set parameter successful' in out and 'Double value is: 0.7' in out
    assert re.search(r'^data: 0\.0[4-8]\d*$', out, re.M)          # the payload estimate, kg
    assert '/flexarm/joint_states' in out and (tmp_path / 'handrun').is_dir()
