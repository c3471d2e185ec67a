from setuptools import setup

package_name = "efgcl_system_tests"

# tests only: nothing is installed but the package's index entry and manifest
setup(
    name=package_name,
    version="0.1.0",
    packages=[],
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ],
    install_requires=["setuptools"],
    extras_require={"test": ["pytest"]},
    zip_safe=True,
    maintainer="EFGCL developers",
    maintainer_email="dev@efgcl.local",
    description="The workspace's system tests (the tests that span packages).",
    license="Apache-2.0",
)
