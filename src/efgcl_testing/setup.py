from setuptools import find_packages, setup

package_name = "efgcl_testing"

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
    maintainer="EFGCL developers",
    maintainer_email="dev@efgcl.local",
    description="Test support: the multi-process ROS 2 harness of the workspace's tests and benchmarks.",
    license="Apache-2.0",
)
