"""The files of a demonstration: ``<stem>.npz`` holds the arrays (written without pickle, with fixed zip
timestamps so the same data give the same bytes) and ``<stem>.json`` the metadata plus the npz's SHA-256,
so a mismatched or damaged pair is detected. Both are written atomically (temporary file, fsync,
``os.replace``). :func:`demonstration_arrays` and :func:`demonstration_from_arrays` are the arrays and
description these files (and a session's array bundles) hold.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import zipfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from studio.demos.demonstration import Demonstration
from studio.exceptions import DemonstrationError
from studio.store.files import atomic_write

SCHEMA_VERSION = 1


def _npz_bytes(arrays: Mapping[str, np.ndarray]) -> bytes:
    """An ``np.savez_compressed``-compatible archive with fixed timestamps (same arrays, same bytes)."""
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", compression=zipfile.ZIP_DEFLATED) as archive:
        for name, array in arrays.items():
            info = zipfile.ZipInfo(f"{name}.npy", date_time=(1980, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            with archive.open(info, "w") as member:
                np.lib.format.write_array(member, np.ascontiguousarray(array), allow_pickle=False)
    return buffer.getvalue()


def demonstration_arrays(demo: Demonstration) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """The arrays of a demonstration and its JSON-safe description, as files hold them.

    Returns
    -------
    arrays : dict
        ``t``, ``joint_angles``, ``joint_velocities``, ``hand_path``, ``gripper`` and ``objects``
        (n_objects, T, 3), the objects in the order of ``description["objects"]``.
    description : dict
        ``robot``, ``arm``, ``joint_names``, ``objects`` (names) and ``meta``.
    """
    names = list(demo.objects)
    arrays = {
        "t": demo.t,
        "joint_angles": demo.joint_angles,
        "joint_velocities": demo.joint_velocities,
        "hand_path": demo.hand_path,
        "gripper": demo.gripper,
        "objects": np.stack([demo.objects[n] for n in names]) if names else np.zeros((0, len(demo.t), 3)),
    }
    description = {
        "robot": demo.robot,
        "arm": demo.arm,
        "joint_names": list(demo.joint_names),
        "objects": names,
        "meta": dict(demo.meta),
    }
    return arrays, description


def demonstration_from_arrays(
    arrays: Mapping[str, np.ndarray], description: Mapping[str, Any]
) -> Demonstration:
    """Inverse of :func:`demonstration_arrays` (extra keys of ``description`` are ignored).

    Raises
    ------
    DemonstrationError
        When a key is missing or a value is malformed ("damaged (...)", field "file"), or the arrays do not
        make a valid :class:`Demonstration`.
    """
    try:
        objects = dict(zip(description["objects"], arrays["objects"], strict=True))
        return Demonstration(
            t=arrays["t"],
            joint_names=tuple(description["joint_names"]),
            joint_angles=arrays["joint_angles"],
            joint_velocities=arrays["joint_velocities"],
            hand_path=arrays["hand_path"],
            gripper=arrays["gripper"],
            objects=objects,
            robot=description["robot"],
            arm=description["arm"],
            meta=description["meta"],
        )
    except DemonstrationError:
        raise
    except (KeyError, TypeError, ValueError) as error:
        raise DemonstrationError(f"damaged ({type(error).__name__}: {error})", field="file") from None


def save_demonstration(demo: Demonstration, path_stem: str | os.PathLike[str]) -> Path:
    """Write ``<stem>.npz`` (arrays) and ``<stem>.json`` (metadata); return the npz path.

    Each file is replaced atomically; the JSON is written last and names the npz's SHA-256.
    """
    stem = Path(path_stem)
    if stem.suffix in (".npz", ".json"):
        stem = stem.with_suffix("")
    arrays, description = demonstration_arrays(demo)
    payload = _npz_bytes(arrays)
    header = {
        "schema_version": SCHEMA_VERSION,
        **description,
        "samples": len(demo.t),
        "npz_sha256": hashlib.sha256(payload).hexdigest(),
    }
    npz_path, json_path = stem.with_suffix(".npz"), stem.with_suffix(".json")
    header_bytes = (json.dumps(header, indent=2, sort_keys=True) + "\n").encode()
    atomic_write(npz_path, lambda f: f.write(payload))
    atomic_write(json_path, lambda f: f.write(header_bytes))
    return npz_path


def load_demonstration(path: str | os.PathLike[str]) -> Demonstration:
    """Read a demonstration written by :func:`save_demonstration` (``.npz``, ``.json`` or the stem).

    Raises :class:`DemonstrationError` naming the file if either file is missing, damaged or inconsistent.
    Nothing is written.
    """
    stem = Path(path)
    if stem.suffix in (".npz", ".json"):
        stem = stem.with_suffix("")
    npz_path, json_path = stem.with_suffix(".npz"), stem.with_suffix(".json")
    try:
        header = json.loads(json_path.read_text())
        payload = npz_path.read_bytes()
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
        raise DemonstrationError(f"file {stem}: cannot read ({error})", field="file") from None
    if not isinstance(header, dict) or header.get("schema_version") != SCHEMA_VERSION:
        raise DemonstrationError(
            f"file {json_path}: not a schema-{SCHEMA_VERSION} demonstration", field="file"
        )
    if hashlib.sha256(payload).hexdigest() != header.get("npz_sha256"):
        raise DemonstrationError(f"file {npz_path}: checksum does not match {json_path.name}", field="file")
    try:
        with np.load(io.BytesIO(payload), allow_pickle=False) as data:
            arrays = {key: data[key] for key in data.files}
        return demonstration_from_arrays(arrays, header)
    except DemonstrationError as error:
        raise DemonstrationError(f"file {npz_path}: {error}", field=error.field) from None
    except (KeyError, TypeError, ValueError, OSError, zipfile.BadZipFile) as error:
        raise DemonstrationError(
            f"file {npz_path}: damaged ({type(error).__name__}: {error})", field="file"
        ) from None
