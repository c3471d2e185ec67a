from setuptools import setup

package_name = "efgcl_interface"

setup(
    name=package_name,
    version="0.1.0",
    packages=[package_name],
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    extras_require={"test": ["pytest"]},
    maintainer="EFGCL developers",
    maintainer_email="dev@efgcl.local",
    description="The EFGCL policy contract: observation/action maps, artifact metadata, success tests, "
    "topic names, QoS and integer-nanosecond time (numpy only, no ROS, no MuJoCo).",
    license="Apache-2.0",
)
