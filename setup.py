"""The lists setuptools cannot find by itself; everything else is in pyproject.toml.

The packages are discovered (a new sub-package of ``studio`` ships without editing anything), and
``robots/<name>/`` and ``frontend_assets/`` ship inside the package as ``studio._robots.<name>`` and
``studio._assets`` (the package-dir mapping of pyproject.toml), one package per robot so that setuptools
copies each robot's files.
"""

from pathlib import Path

from setuptools import find_packages, setup

HERE = Path(__file__).resolve().parent
ROBOTS = sorted(p.name for p in (HERE / "robots").iterdir() if (p / f"{p.name}.xml").is_file())

setup(
    packages=[
        *find_packages(include=["studio", "studio.*"]),
        "studio._robots",
        *(f"studio._robots.{robot}" for robot in ROBOTS),
        "studio._assets",
    ],
    package_data={
        "studio": ["py.typed"],
        "studio._assets": ["*.html", "*.css"],
        **{f"studio._robots.{robot}": ["*.xml", "LICENSE", "*.md"] for robot in ROBOTS},
    },
)
