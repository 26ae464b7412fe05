from glob import glob

from setuptools import setup

package_name = "ara_magnet"

setup(
    name=package_name,
    version="0.1.0",
    packages=[package_name],
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/config", glob("config/*.yaml")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="ARA team",
    maintainer_email="ara@example.org",
    description="ARA Arduino protocol, arduino_bridge node, fake Arduino and simavr runner",
    license="BSD-2-Clause",
    entry_points={
        "console_scripts": [
            "arduino_bridge = ara_magnet.arduino_bridge_node:main",
            "ara-fake-arduino = ara_magnet.fake_arduino:main",
        ],
    },
)
