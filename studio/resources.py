"""The files that ship with the studio: the robot models (``robots/``) and the landing page
(``frontend_assets/``).

In the repository they stay at its top level; the wheel and the sdist carry them inside the package as
``studio/_robots`` and ``studio/_assets`` (the package-dir mapping of ``pyproject.toml``).
:func:`resource_dir` reads the installed copy with :mod:`importlib.resources` and falls back to the
checkout (an editable install, or ``python -m studio`` run from the repository root).
"""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path

from studio.exceptions import ResourceMissing

RESOURCES: dict[str, str] = {"robots": "_robots", "frontend_assets": "_assets"}
"""Folder in the repository -> folder inside the installed package."""
_CHECKOUT = Path(__file__).resolve().parent.parent


def _candidates(name: str) -> list[Path]:
    if name not in RESOURCES:
        raise KeyError(f"resource {name!r} is unknown; resources: {sorted(RESOURCES)}")
    places = [Path(str(files("studio").joinpath(RESOURCES[name])))]
    if (_CHECKOUT / "pyproject.toml").is_file():  # a checkout, not site-packages next to other packages
        places.append(_CHECKOUT / name)
    return places


def resource_path(name: str) -> Path:
    """The folder of resource ``name`` (``"robots"`` or ``"frontend_assets"``): the installed copy, else
    the checkout's; the installed place when neither exists (:func:`resource_dir` says so)."""
    places = _candidates(name)
    return next((place for place in places if place.is_dir()), places[0])


def resource_dir(name: str) -> Path:
    """Like :func:`resource_path`, but :class:`~studio.exceptions.ResourceMissing` (an installation fault,
    HTTP 500) when the folder is in neither place."""
    path = resource_path(name)
    if not path.is_dir():
        looked = " or ".join(str(place) for place in _candidates(name))
        raise ResourceMissing(
            f"this installation of RbD Studio has no {name}/ folder (looked in {looked}); "
            "reinstall it (pip install --force-reinstall rbd-studio) or run it from a full checkout"
        )
    return path


def missing_resources() -> dict[str, str]:
    """The resources this installation lacks, each with the message :func:`resource_dir` raises."""
    missing = {}
    for name in RESOURCES:
        try:
            resource_dir(name)
        except ResourceMissing as error:
            missing[name] = str(error)
    return missing
