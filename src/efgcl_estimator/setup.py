from setuptools import find_packages, setup

package_name = "efgcl_estimator"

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
    description="The robot side's state estimator: odometry, contacts, flight and rotation from encoders and IMU.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "state_estimator = efgcl_estimator.estimator_node:main",
            "estimate = efgcl_estimator.offline:main",
        ]
    },
)
