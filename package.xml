<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>spindle_sim_ros</name>
  <version>0.1.0</version>
  <description>
    Virtual machine-tool spindle: a real-time node integrating a motor, spur
    gear and rolling bearing model, publishing accelerometer, speed and
    ground-truth topics and accepting cutting-load and torque commands.
  </description>
  <maintainer email="maintainers@spindle-sim-ros.invalid">spindle_sim_ros maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <!-- python3-numba is a rosdep key for Debian and Ubuntu only; elsewhere
       install numba with pip (requirements.txt). The model runs without it,
       more slowly. -->
  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>
  <!-- mcap, mcap-ros2-support, tqdm, pyarrow and dask[distributed] (the
       dataset tool) have no rosdep keys we rely on: they are pip-only, see
       requirements.txt. -->

  <test_depend>ament_copyright</test_depend>
  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>ament_xmllint</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
