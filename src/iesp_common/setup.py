from glob import glob

from setuptools import find_packages, setup

package_name = "iesp_common"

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
    description="Shared ROS-free pieces of the IESP project: wheel order, the scikit-fuzzy compiler used by every fuzzy ECU, the load-transfer estimate (eq. 4-8), and the process supervisor that starts a node graph.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
        ],
    },
)
