from setuptools import find_packages, setup

package_name = "efgcl_tools"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    extras_require={"test": ["pytest"]},
    maintainer="EFGCL developers",
    maintainer_email="dev@efgcl.local",
    description="Workstation tools: ROS 2 demo, transfer campaign, recording analysis and comparison, driver conformance.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "demo = efgcl_tools.demo:main",
            "campaign = efgcl_tools.campaign:main",
            "compare = efgcl_tools.compare:main",
            "driver_conformance = efgcl_tools.conformance:main",
            "driver_requirements = efgcl_tools.driver_requirements:main",
            "excitation = efgcl_tools.excitation:main",
            "identify = efgcl_tools.identify:main",
            "replay_gate = efgcl_tools.replay_gate:main",
        ],
    },
)
