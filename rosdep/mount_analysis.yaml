# rosdep keys of the run-time dependencies that the upstream rosdep database (ros/rosdistro)
# does not define.  Register this file once, then `rosdep install` works:
#   echo "yaml file://$PWD/rosdep/mount_analysis.yaml" \
#     | sudo tee /etc/ros/rosdep/sources.list.d/50-mount-analysis.list && rosdep update
# mcap is on PyPI only: a pip key, named as ros/rosdistro names pip keys.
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
# threadpoolctl is packaged by Debian, Ubuntu and Fedora (python3-threadpoolctl).
python3-threadpoolctl:
  debian: [python3-threadpoolctl]
  fedora: [python3-threadpoolctl]
  osx:
    pip:
      packages: [threadpoolctl]
  ubuntu: [python3-threadpoolctl]
