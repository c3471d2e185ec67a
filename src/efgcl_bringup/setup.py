from glob import glob

from setuptools import setup

package_name = "efgcl_bringup"

# the repository keeps one copy of each file (config/, policies/); this package installs them to share/
setup(
    name=package_name,
    version="0.1.0",
    packages=[package_name],
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/launch", glob("launch/*.launch.xml")),
        ("share/" + package_name + "/config/nodes", glob("../../config/nodes/*.yaml")),
        ("share/" + package_name + "/config/campaign", glob("../../config/campaign/*.yaml")),
        (
            "share/" + package_name + "/policies",
            glob("../../policies/*_student.pt")
            + glob("../../policies/*_student.onnx")
            + glob("../../policies/*_student.json")
            + ["../../policies/excitation.pt"],
        ),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="EFGCL developers",
    maintainer_email="dev@efgcl.local",
    description="Launch files for the simulated and the real KLEIYN, with the parameter files and students they use.",
    license="Apache-2.0",
)
