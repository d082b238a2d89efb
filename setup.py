"""Package discovery (the rest of the metadata is in pyproject.toml): every package under
drake_servo/, found rather than listed, and the top-level data folders robots/ and scenarios/
installed as the packages drake_servo.robot_files and drake_servo.scenario_files."""

from setuptools import find_packages, setup

setup(
    packages=[
        *find_packages(include=["drake_servo", "drake_servo.*"]),
        "drake_servo.robot_files",
        "drake_servo.scenario_files",
    ]
)
