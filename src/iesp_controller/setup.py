from glob import glob

from setuptools import find_packages, setup

package_name = "iesp_controller"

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
    description="Stability ECUs of the IESP project: the Improved ESP (reference model eq. 9-14, slip-angle estimator, fuzzy DeltaMyaw and engine-torque-cut controllers, yaw-moment dispenser eq. 18-22), a linear ESC and no control.",
    license="Apache-2.0",
    entry_points={
        # the controller node: any registered controller (-p controller:=NAME); iesp, linear and
        # none are the same node with that default
        "console_scripts": [
            "controller = iesp_controller.controller_node:main",
            "iesp = iesp_controller.controller_node:main_iesp",
            "linear = iesp_controller.controller_node:main_linear",
            "none = iesp_controller.controller_node:main_none",
        ],
        # the controller plug-in group (iesp_common.controllers): name = factory(cfg) -> controller
        "iesp.controllers": [
            "iesp = iesp_controller.iesp:Iesp",
            "linear = iesp_controller.linear_esc:LinearEsc",
            "none = iesp_controller.pipeline:NoControl",
        ],
    },
)
