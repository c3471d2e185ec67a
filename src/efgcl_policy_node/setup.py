from setuptools import find_packages, setup

package_name = "efgcl_policy_node"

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
    description="What runs on the robot: the 50 Hz policy node (controller, safety, real-time settings), the state publisher.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "policy_node = efgcl_policy_node.policy_node:main",
            "state_publisher = efgcl_policy_node.state_publisher:main",
        ],
    },
)
