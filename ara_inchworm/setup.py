from glob import glob

from setuptools import find_packages, setup

package_name = "ara_inchworm"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test", "bench"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/config", glob("config/*.yaml")),
        ("share/" + package_name + "/urdf", glob("urdf/*.urdf")),
        ("share/" + package_name + "/data", glob("data/*.npz")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="ARA team",
    maintainer_email="ara@example.org",
    description="ARA inch-worm: robot model, IK, OMPL jump planning, jump sequence, planner and arm driver nodes",
    license="BSD-2-Clause",
    tests_require=["pytest"],
    entry_points={
        "console_scripts": [
            "inchworm_planner = ara_inchworm.inchworm_planner_node:main",
            "arm_driver = ara_inchworm.arm_driver_node:main",
            "ara-plan-jump = ara_inchworm.cli:plan_jump_main",
            "ara-worm-bench = ara_inchworm.cli:worm_bench_main",
            "ara-fake-dynamixel = ara_inchworm.fake_dynamixel:main",
            "ara-reach-table = ara_inchworm.reach_table:main",
        ],
    },
)
