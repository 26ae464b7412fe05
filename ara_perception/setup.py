from glob import glob

from setuptools import find_packages, setup

package_name = "ara_perception"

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
    description="ARA perception: plane, boundary, foothold and height checks (switching control)",
    license="BSD-2-Clause",
    tests_require=["pytest"],
    entry_points={
        "console_scripts": [
            "surface_assessor = ara_perception.surface_assessor_node:main",
            "ara-assess = ara_perception.cli:main",
        ],
    },
)
