from glob import glob

from setuptools import find_packages, setup

PACKAGE = "fish_bringup"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE]),
        ("share/" + PACKAGE, ["package.xml"]),
        ("share/" + PACKAGE + "/config", glob("config/*.yaml")),
        ("share/" + PACKAGE + "/config/params", glob("config/params/*.yaml")),
        ("share/" + PACKAGE + "/config/foxglove", glob("config/foxglove/*.json")),
        ("share/" + PACKAGE + "/launch", glob("launch/*.py")),
    ],
    package_data={"": ["*.yaml", "*.pt", "*.json"]},
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="Fish robot maintainers",
    maintainer_email="maintainers@fish-robot.example.org",
    description=open("package.xml").read().split("<description>")[1].split("</description>")[0],
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "demo = fish_bringup.nodes.demo:main",
            "bringup = fish_bringup.nodes.bringup:main",
            "recorder = fish_bringup.nodes.recorder:main",
            "player = fish_bringup.nodes.player:main",
            "bag_recover = fish_bringup.bag_cli:recover_main",
            "bag_info = fish_bringup.bag_cli:info_main",
            "foxglove_bridge = fish_bringup.nodes.foxglove_bridge:main",
        ],
    },
)
