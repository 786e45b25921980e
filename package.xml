<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>igwo_planner</name>
  <version>0.1.0</version>
  <description>
    Global path planner for UAVs using an Improved Grey Wolf Optimizer (GWO + Advanced
    Cooperative Predation + Lens Opposition-based Learning) on a nav_msgs/OccupancyGrid,
    publishing nav_msgs/Path, with a MAVLink mission bridge.
  </description>
  <maintainer email="igwo-planner@example.org">igwo_planner developers</maintainer>
  <license>Apache-2.0</license>

  <!-- the C extensions (_collision.c, planning/_grid_search.c): a C compiler and Python.h -->
  <build_depend>python3-dev</build_depend>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <!-- apt: ros-jazzy-nav2-msgs; the PyPI set-up (make) builds interfaces/nav2_msgs instead -->
  <exec_depend>nav2_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-pymavlink</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-pil</exec_depend>
  <exec_depend>python3-shapely</exec_depend>
  <!-- pymap3d (mission geodesy) has no rosdep key: `pip install pymap3d` (requirements.txt) -->

  <test_depend>ament_copyright</test_depend>
  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
