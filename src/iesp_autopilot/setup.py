from glob import glob

from setuptools import find_packages, setup

package_name = "iesp_autopilot"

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
    description="Driver of the IESP project: the paper's kinematic and fuzzy autopilot following a trajectory of parametric bends.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "autopilot = iesp_autopilot.autopilot_node:main",
            "steering_robot = iesp_autopilot.steering_robot_node:main",
        ],
    },
)
