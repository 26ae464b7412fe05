from setuptools import find_packages, setup

package_name = "ara_common"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/config", ["config/fastdds_profile.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="ARA team",
    maintainer_email="ara@example.org",
    description="ARA shared core: transforms, stamps, enums, event names, node parameters, run_node",
    license="BSD-2-Clause",
    tests_require=["pytest"],
    entry_points={"console_scripts": []},
)
