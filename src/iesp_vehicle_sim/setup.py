from glob import glob

from setuptools import find_packages, setup

package_name = "iesp_vehicle_sim"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"] + glob("README.md")),
        ("share/" + package_name + "/config", glob("config/*.yaml")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="IESP maintainers",
    maintainer_email="iesp-maintainers@example.com",
    description="Vehicle plant of the IESP project: 14-DOF car, inflated (paper, Pacejka) and deflated tyre-road models, tyre burst, the lockstep plant node.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "plant = iesp_vehicle_sim.plant_node:main",
        ],
    },
)
