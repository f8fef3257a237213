from glob import glob

from setuptools import find_packages, setup

package_name = "iesp_scenario"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"] + glob("README.md")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="IESP maintainers",
    maintainer_email="iesp-maintainers@example.com",
    description="Scenarios of the IESP project: the scenario file schema (pydantic, JSON Schema), the scenario node (path, burst, run summary) and the run metrics.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "scenario = iesp_scenario.scenario_node:main",
        ],
    },
)
