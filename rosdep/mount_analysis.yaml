# rosdep keys of the run-time dependencies that are on PyPI only (pip keys, named as in
# ros/rosdistro's rosdep/python.yaml).  Register this file once, then `rosdep install` works:
#   echo "yaml file://$PWD/rosdep/mount_analysis.yaml" \
#     | sudo tee /etc/ros/rosdep/sources.list.d/50-mount-analysis.list && rosdep update
python3-mcap-pip:
  debian:
    pip:
      packages: [mcap]
  fedora:
    pip:
      packages: [mcap]
  osx:
    pip:
      packages: [mcap]
  ubuntu:
    pip:
      packages: [mcap]
python3-mcap-ros2-support-pip:
  debian:
    pip:
      packages: [mcap-ros2-support]
  fedora:
    pip:
      packages: [mcap-ros2-support]
  osx:
    pip:
      packages: [mcap-ros2-support]
  ubuntu:
    pip:
      packages: [mcap-ros2-support]
