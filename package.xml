<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>flexarm_ros</name>
  <version>0.1.0</version>
  <description>
    Simulation, estimation and control of a very lightweight single-link flexible arm, after
    Francisco Ramos de la Flor, "Vibration Control Strategies for a Very Lightweight One
    Degree-Of-Freedom Flexible Arm Built with Composite Material", PhD thesis, University of
    Castilla-La Mancha, 2009 (supervisor Vicente Feliu Batlle): models, chapter 3
    trajectories, robust, adaptive and wave-based control, payload estimation, with rclpy
    nodes for a simulated plant and a hardware bridge.
  </description>
  <maintainer email="flexarm@example.org">flexarm developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>launch_yaml</exec_depend>
  <exec_depend>ros2launch</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-serial</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>
  <!-- python-control: the LQR and shaped controllers, flexarm shaper/compare (pip: control) -->
  <exec_depend>python-control-pip</exec_depend>
  <!-- flexarm_ros.graph.domains (the demo, the benchmarks and the tests reserve a domain id) -->
  <exec_depend>domain_coordinator</exec_depend>

  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-pytest-timeout</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <test_depend>python3-pil</test_depend>
  <!-- optional, with no rosdep key: dask.distributed for `flexarm sweep/compare
       scheduler` (pip install 'flexarm_ros[sweep]'); the suite's sweep tests need it -->

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
