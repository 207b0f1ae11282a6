"""A ROS-free core (the lint tests are test_flake8.py and test_pep257.py)."""

from pathlib import Path
import re

ROOT = Path(__file__).resolve().parent.parent


def test_flexarm_core_never_imports_rclpy():
    pattern = re.compile(r'^\s*(import|from)\s+(rclpy|rosbags|rosidl|sensor_msgs|std_msgs)\b',
                         re.M)
    offenders = [str(p) for p in (ROOT / 'flexarm_core').rglob('*.py')
                 if pattern.search(p.read_text())]
    assert offenders == []
