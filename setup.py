"""Packaging glue that TOML cannot express: ship the top-level conf/ as the panama.conf package."""

from setuptools import find_packages, setup

setup(
    packages=[*find_packages(include=["panama", "panama.*"]), "panama.conf"],
    package_dir={"panama.conf": "conf"},
)
