"""ament_python package setup for uav_manip_planner."""
from glob import glob

from setuptools import find_packages, setup

PACKAGE = "uav_manip_planner"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(include=[PACKAGE, PACKAGE + ".*"]),
    # message definitions of interfaces that have no wheel (tf2_msgs), read by interfaces.py
    package_data={PACKAGE: ["interfaces/share/*/msg/*.msg", "interfaces/share/*/msg/*.json"]},
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE]),
        ("share/" + PACKAGE, ["package.xml"]),
        ("share/" + PACKAGE + "/scenarios", sorted(glob("scenarios/*.yaml"))),
        ("share/" + PACKAGE + "/scenarios/worlds", sorted(glob("scenarios/worlds/*.yaml"))),
        ("share/" + PACKAGE + "/config", sorted(glob("config/*.yaml")) + sorted(glob("config/*.json"))),
        ("share/" + PACKAGE + "/launch", sorted(glob("launch/*.launch.py"))),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="uav_manip_planner maintainers",
    maintainer_email="maintainers@uav-manip-planner.dev",
    description="Contact-mode-guided RRT for cable-suspended manipulation with several drones",
    license="BSD-3-Clause",
    tests_require=["pytest"],
    entry_points={
        "console_scripts": [
            "uav-manip-plan = uav_manip_planner.cli:main",
            "uav-manip-bench = uav_manip_planner.benchmark:main",
            "uav-manip-fly = uav_manip_planner.fly_cli:main",
            "planner_node = uav_manip_planner.ros.planner_node:main",
            "scenario_publisher = uav_manip_planner.ros.scenario_publisher:main",
            "plan_client = uav_manip_planner.ros.plan_client:main",
        ],
    },
)
