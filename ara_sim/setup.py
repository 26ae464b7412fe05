from glob import glob

from setuptools import setup

package_name = "ara_sim"

setup(
    name=package_name,
    version="0.1.0",
    packages=[package_name],
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/config", glob("config/*.yaml")),
        ("share/" + package_name + "/worlds", glob("worlds/*.yaml")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="ARA control stack team",
    maintainer_email="ara@example.org",
    description="Simulated steel structure, robot base and Xtion-like RGB-D camera for the ARA robot",
    license="BSD-2-Clause",
    tests_require=["pytest"],
    entry_points={
        "console_scripts": [
            "sim_world = ara_sim.sim_world_node:main",
            "ara-sim = ara_sim.cli:main",
            "ara-demo = ara_sim.mission_demo:main",
        ],
    },
)
