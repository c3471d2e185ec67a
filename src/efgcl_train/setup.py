from setuptools import find_packages, setup

package_name = "efgcl_train"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ],
    install_requires=["setuptools"],
    extras_require={"test": ["pytest"]},
    zip_safe=True,
    maintainer="EFGCL developers",
    maintainer_email="dev@efgcl.local",
    description="EFGCL training: batched MuJoCo env, Jump/Backflip/Lateral-flip tasks, assist forces, adaptive curriculum, PPO.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "train = efgcl_train.cli:train_main",
            "evaluate = efgcl_train.cli:evaluate_main",
            "compare_methods = efgcl_train.cli:compare_main",
            "benchmark = efgcl_train.cli:benchmark_main",
            "distill = efgcl_train.cli:distill_main",
            "mujoco_demo = efgcl_train.demo:main",
            "study = efgcl_train.study:main",
            "value_analysis = efgcl_train.value_analysis:main",
            "render = efgcl_train.render:main",
            "calibrate = efgcl_train.calibration:main",
            "export_onnx = efgcl_train.export:export_onnx_main",
            "export_pt2 = efgcl_train.export:export_pt2_main",
        ],
    },
)
