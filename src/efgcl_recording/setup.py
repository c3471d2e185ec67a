from setuptools import find_packages, setup

package_name = "efgcl_recording"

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
    description="The robot side's MCAP stack: recorder (rosbag2's layout), replay, repair.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "mcap_recorder = efgcl_recording.recorder:main",
            "mcap_replay = efgcl_recording.replay:main",
            "mcap_repair = efgcl_recording.mcap_repair:main",
        ],
    },
)
