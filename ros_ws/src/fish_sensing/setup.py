from glob import glob

from setuptools import find_packages, setup

PACKAGE = "fish_sensing"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE]),
        ("share/" + PACKAGE, ["package.xml"]),
        ("share/" + PACKAGE + "/config", glob("config/*.yaml")),
    ],
    package_data={"": ["*.yaml", "*.pt", "*.json", "*.npz"]},
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="Fish robot maintainers",
    maintainer_email="maintainers@fish-robot.example.org",
    description=open("package.xml").read().split("<description>")[1].split("</description>")[0],
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "wake_classifier = fish_sensing.nodes.wake_classifier:main",
            "koopman_localizer = fish_sensing.nodes.koopman_localizer:main",
            "flow_reconstructor = fish_sensing.nodes.flow_reconstructor:main",
        ],
    },
)
