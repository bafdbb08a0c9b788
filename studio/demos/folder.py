"""A folder of demonstrations as ``studio teach`` writes it (``<task>_<i>.npz`` + ``.json`` pairs), read from
disk or from a zip archive of its files, in the order of their names."""

from __future__ import annotations

import io
import os
import zipfile
from pathlib import Path, PurePosixPath

from studio.demos.demonstration import Demonstration
from studio.demos.files import demonstration_from_bytes, load_demonstration
from studio.exceptions import DemonstrationError

MAX_DEMONSTRATIONS = 100
"""Most demonstrations one folder may bring."""


def _check_count(n: int, where: str) -> None:
    if not 1 <= n <= MAX_DEMONSTRATIONS:
        raise DemonstrationError(
            f"{where}: {n} demonstrations (.json + .npz pairs), expected 1 to {MAX_DEMONSTRATIONS}",
            field="folder",
        )


def load_demonstration_folder(folder: str | os.PathLike[str]) -> list[Demonstration]:
    """Every demonstration of ``folder`` (each ``.json`` with its ``.npz``), sorted by file name.

    Raises
    ------
    DemonstrationError
        Field "folder" when it is not a folder or holds none or too many; field "file" naming the file
        that is missing, damaged or does not match its pair.
    """
    path = Path(folder)
    if not path.is_dir():
        raise DemonstrationError(f"folder {path}: not a folder", field="folder")
    stems = sorted(p.with_suffix("") for p in path.glob("*.json"))
    _check_count(len(stems), f"folder {path}")
    return [load_demonstration(stem) for stem in stems]


def demonstrations_from_zip(data: bytes) -> list[Demonstration]:
    """Every demonstration of a zip archive of a ``studio teach`` folder (members at any depth, paired by
    name), sorted by member name; errors as :func:`load_demonstration_folder`'s (field "archive" for a
    file that is not a zip)."""
    try:
        with zipfile.ZipFile(io.BytesIO(data)) as archive:
            members = {n: archive.read(n) for n in archive.namelist() if n.endswith((".json", ".npz"))}
    except (zipfile.BadZipFile, OSError, ValueError) as error:
        raise DemonstrationError(f"archive: not a zip file ({error})", field="archive") from None
    stems = sorted(n.removesuffix(".json") for n in members if n.endswith(".json"))
    _check_count(len(stems), "archive")
    demos = []
    for stem in stems:
        if f"{stem}.npz" not in members:
            raise DemonstrationError(f"file {stem}.npz: missing", field="file")
        name = str(PurePosixPath(stem))
        demos.append(demonstration_from_bytes(members[f"{stem}.json"], members[f"{stem}.npz"], name))
    return demos
