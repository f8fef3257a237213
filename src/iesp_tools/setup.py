from glob import glob

from setuptools import find_packages, setup

package_name = "iesp_tools"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"] + glob("README.md")),
        ("share/" + package_name + "/launch", glob("launch/*.launch.py")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="IESP maintainers",
    maintainer_email="iesp-maintainers@example.com",
    description="Tools of the IESP project: run orchestration (node graph and in-process), recorder and replay nodes, bag inspection and plots, campaigns and their reports.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "recorder = iesp_tools.recorder_node:main",
            "replay = iesp_tools.replay_node:main",
            "iesp-bag = iesp_tools.bag_cli:main",
            "iesp-campaign = iesp_tools.campaign:main",
            "iesp-calibrate = iesp_tools.calibrate:main",
            "iesp-maneuver = iesp_tools.maneuver:main",
        ],
    },
)
