from glob import glob

from setuptools import setup

package_name = "kleiyn_description"

setup(
    name=package_name,
    version="0.1.0",
    packages=[package_name],
    package_data={package_name: ["mjcf/*.xml", "urdf/*.urdf"]},
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/mjcf", glob(package_name + "/mjcf/*.xml")),
        ("share/" + package_name + "/urdf", glob(package_name + "/urdf/*.urdf")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    extras_require={"test": ["pytest"]},
    maintainer="EFGCL developers",
    maintainer_email="dev@efgcl.local",
    description="KLEIYN quadruped robot description: MJCF, URDF and a Python API.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "generate = kleiyn_description.generate:main",
            "describe = kleiyn_description.describe:main",
        ],
    },
)
