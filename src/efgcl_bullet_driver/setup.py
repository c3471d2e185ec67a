from setuptools import find_packages, setup

package_name = "efgcl_bullet_driver"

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
    description="KLEIYN on PyBullet behind the driver topic contract: a second physics engine for the students.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "bullet_driver = efgcl_bullet_driver.bullet_driver:main",
        ],
    },
)
