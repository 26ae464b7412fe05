from glob import glob

from setuptools import find_packages, setup

package_name = "ara_mobile"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test", "bench"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/config", glob("config/*.yaml")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="ARA team",
    maintainer_email="ara@example.org",
    description="ARA mobile transformation: mixed-PID path tracker, wheel/IMU odometry, ArUco localization",
    license="BSD-2-Clause",
    tests_require=["pytest"],
    entry_points={
        "console_scripts": [
            "mobile_tracker = ara_mobile.mobile_tracker_node:main",
            "odometry = ara_mobile.odometry_node:main",
            "marker_localizer = ara_mobile.marker_localizer_node:main",
            "ara-track-bench = ara_mobile.cli:main",
        ],
    },
)
