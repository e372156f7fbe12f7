"""colcon (ament_python) build of vbi_ros for users with a ROS 2 install.

With plain pip, the repository's root pyproject.toml installs vbi_ros, sim_core and the
``vbi`` command together. This file is for ``colcon build`` in a ROS workspace: it installs
``vbi_ros`` and, from the repository's ``sim_core/`` two folders up (``package_dir``, which
colcon's ``--symlink-install`` maps into its build folder too), the pure-physics package
``sim_core``; the launch files and the Fast DDS profile go to ``share/vbi_ros``, and the
executables to ``lib/vbi_ros`` (setup.cfg), where ``ros2 run vbi_ros NODE`` finds them.
"""

from pathlib import Path

from setuptools import find_packages, setup

PACKAGE = "vbi_ros"
HERE = Path(__file__).resolve().parent
# Relative to this folder, as setuptools and colcon take package_dir.
SIM_CORE = "../../sim_core"
NODES = (
    "wind_node",
    "simulator_node",
    "estimator_node",
    "recorder_node",
    "player_node",
    "foxglove_node",
)


def _files(pattern: str) -> list[str]:
    return sorted(str(p.relative_to(HERE)) for p in HERE.glob(pattern))


setup(
    name=PACKAGE,
    version="0.1.0",
    packages=[
        *find_packages(exclude=["test", "sim_core*"]),
        "sim_core",
        *(f"sim_core.{name}" for name in find_packages(str(HERE / SIM_CORE))),
    ],
    package_dir={"sim_core": SIM_CORE},
    # The Fast DDS profile that `vbi launch` gives its nodes (vbi_ros.launcher.FASTDDS_PROFILE),
    # as the root pyproject.toml's package-data installs it.
    package_data={PACKAGE: ["dds/*.xml"]},
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/launch", _files("launch/*.yaml")),
        (f"share/{PACKAGE}/dds", _files("vbi_ros/dds/*.xml")),
    ],
    install_requires=["setuptools"],
    python_requires=">=3.11,<3.13",
    zip_safe=False,
    maintainer="vbi maintainers",
    maintainer_email="vbi@example.org",
    description="ROS 2 nodes, launcher, recorder, player and vbi CLI of the vbi emulator",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "vbi = vbi_ros.cli.main:main",
            *(f"{node} = vbi_ros.nodes.{node}:main" for node in NODES),
        ]
    },
)
