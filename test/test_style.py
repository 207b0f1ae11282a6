"""Style: ament's flake8 settings (setup.cfg) and a ROS-free core."""

from pathlib import Path
import re
import shutil
import subprocess
import sys

import pytest

ROOT = Path(__file__).resolve().parent.parent


def test_flexarm_core_never_imports_rclpy():
    pattern = re.compile(r'^\s*(import|from)\s+(rclpy|rosbags|rosidl|sensor_msgs|std_msgs)\b',
                         re.M)
    offenders = [str(p) for p in (ROOT / 'flexarm_core').rglob('*.py')
                 if pattern.search(p.read_text())]
    assert offenders == []


@pytest.mark.skipif(shutil.which('flake8') is None and
                    subprocess.run([sys.executable, '-m', 'flake8', '--version'],
                                   capture_output=True).returncode != 0,
                    reason='flake8 not installed')
def test_flake8_with_ament_settings_is_clean():
    res = subprocess.run([sys.executable, '-m', 'flake8', 'flexarm_core', 'flexarm_ros',
                          'test', 'benchmarks', 'setup.py', 'dev.py'],
                         cwd=ROOT, capture_output=True, text=True)
    assert res.returncode == 0, res.stdout + res.stderr
