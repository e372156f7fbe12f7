# The vbi emulator and its ROS 2 Jazzy graph, from the PyPI wheels: no ROS install, nothing to
# source. The same install as `make setup`, without the dev tools and not editable.
#   docker build -f docker/Dockerfile -t vbi .        (from the repository root)
#   docker run --rm vbi modes --preset kph             (the entrypoint is the vbi command)
# docker/compose.yaml runs one container per node of the graph.
FROM python:3.11-slim

ENV PYTHONUNBUFFERED=1 \
    PIP_NO_CACHE_DIR=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1

# cmake, g++ and make build ros2_pkgs/vbi_interfaces (the custom messages) and ros2_pkgs/tf2_msgs
# (no wheel) through pip:
# --no-install-recommends would otherwise leave out make, cmake's build tool here.
RUN apt-get update \
    && apt-get install -y --no-install-recommends cmake g++ make \
    && rm -rf /var/lib/apt/lists/*

WORKDIR /opt/vbi
COPY . .

# The Makefile's setup steps into the image's Python prefix: the pinned pip, the project with
# the build dependencies of the messages, then the messages (no build isolation: CMake must
# find the ROS wheels' CMake configs under the prefix's share/).
RUN python -m pip install pip==25.3 \
    && python -m pip install '.[interfaces-build]' \
    && python -m pip install --no-build-isolation ./ros2_pkgs/vbi_interfaces \
    && python -m pip install --no-build-isolation ./ros2_pkgs/tf2_msgs \
    && rm -rf build ros2_pkgs/vbi_interfaces/build ros2_pkgs/tf2_msgs/build \
    && python -c 'import rclpy, vbi_interfaces.msg, tf2_msgs.msg' \
    && vbi modes --count 1 --quiet

# A non-root user; bags go to /bags (the compose file's volume).
RUN useradd --create-home --uid 1000 --shell /usr/sbin/nologin vbi \
    && mkdir /bags \
    && chown vbi:vbi /bags
USER vbi
WORKDIR /bags

ENTRYPOINT ["vbi"]
CMD ["--help"]
