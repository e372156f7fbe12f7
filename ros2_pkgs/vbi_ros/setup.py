"""colcon (ament_python) build of vbi_ros for users with a ROS 2 install.

With plain pip, the repository's root pyproject.toml installs vbi_ros, sim_core and the
``vbi`` command together; this file is for ``colcon build`` in a ROS workspace, where
``sim_core`` must be installed beside it (``pip install`` of the repository root).
"""

from setuptools import find_packages, setup

PACKAGE = "vbi_ros"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    # The Fast DDS profile that `vbi launch` gives its nodes (vbi_ros.launcher.FASTDDS_PROFILE),
    # as the root pyproject.toml's package-data installs it.
    package_data={PACKAGE: ["dds/*.xml"]},
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="vbi maintainers",
    description="ROS 2 nodes, launcher, recorder and player of the vbi emulator",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "vbi = vbi_ros.cli.main:main",
            "wind_node = vbi_ros.nodes.wind_node:main",
            "simulator_node = vbi_ros.nodes.simulator_node:main",
            "estimator_node = vbi_ros.nodes.estimator_node:main",
            "recorder_node = vbi_ros.nodes.recorder_node:main",
            "player_node = vbi_ros.nodes.player_node:main",
        ]
    },
)
