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


def test_package_xml_is_well_formed_and_names_its_build_type():
    # colcon-ros takes the package for a ROS one only if package.xml parses (a "--" inside an
    # XML comment is enough to make it a plain Python package with no ament index hook)
    import xml.etree.ElementTree as ET
    root = ET.parse(Path(__file__).resolve().parents[1] / 'package.xml').getroot()
    assert root.tag == 'package' and root.get('format') == '3'
    assert root.findtext('name') == 'flexarm_ros'
    assert root.find('export').findtext('build_type') == 'ament_python'
