from glob import glob

from setuptools import find_packages, setup

package_name = "ara_bringup"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test", "bench"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/config", glob("config/*.yaml")),
        ("share/" + package_name + "/config/sim", glob("config/sim/*.yaml")),
        ("share/" + package_name + "/launch", glob("launch/*.launch.py")),
        ("share/" + package_name + "/data/sample_bag", glob("data/sample_bag/*")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="ARA team",
    maintainer_email="ara@example.org",
    description="ARA bringup, launch file, record and replay",
    license="BSD-2-Clause",
    tests_require=["pytest"],
    entry_points={
        "console_scripts": [
            "ara-bringup = ara_bringup.bringup_cli:main",
            "ara-record = ara_bringup.record_cli:main",
            "ara-replay = ara_bringup.replay_cli:main",
        ],
    },
)
