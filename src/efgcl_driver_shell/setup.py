from setuptools import find_packages, setup

package_name = "efgcl_driver_shell"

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
    description="The engine-agnostic simulated KLEIYN driver: the shared driver model and its ROS 2 node shell.",
    license="Apache-2.0",
)
