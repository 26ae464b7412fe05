from glob import glob

from setuptools import find_packages, setup

package_name = "ara_inspection"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test", "bench"]),
    # The shipped model travels as package data, so importlib.resources finds it in an
    # editable install, a wheel and a colcon install alike (no network needed to load it).
    package_data={package_name: ["models/*.pt"]},
    include_package_data=True,
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml", "README.md"]),
        ("share/" + package_name + "/config", glob("config/*.yaml")),
    ],
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="ARA team",
    maintainer_email="ara@example.org",
    description="ARA visual inspection: corrosion segmentation CNN, training, inspector node",
    license="BSD-2-Clause",
    tests_require=["pytest"],
    entry_points={
        "console_scripts": [
            "inspector = ara_inspection.inspector_node:main",
            "live_view = ara_inspection.live_view_node:main",
            "ara-train-inspection = ara_inspection.cli:train_main",
            "ara-inspect = ara_inspection.cli:inspect_main",
        ],
    },
)
