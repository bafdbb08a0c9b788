"""The bytes of a session's files: JSON without NaN, array bundles (.npz without pickle) with their
metadata, and the session.json schema versions with their migrations."""

from __future__ import annotations

import io
import json
import re
import zipfile
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from studio.exceptions import InvalidInput

SCHEMA_VERSION = 1
META_KEY = "__meta__"
MIGRATIONS: dict[int, Callable[[dict[str, Any]], dict[str, Any]]] = {}
"""``MIGRATIONS[v]`` upgrades a session.json of version ``v`` to ``v + 1`` (none yet: 1 is the first)."""


def _reject_constant(name: str) -> None:
    raise ValueError(f"{name} is not a finite number")


def dumps_json(obj: Any, name: str) -> bytes:
    """Serialise ``obj`` to JSON bytes; NaN, infinity and non-JSON types raise :class:`InvalidInput`."""
    try:
        return json.dumps(obj, allow_nan=False, indent=1, sort_keys=True).encode()
    except (TypeError, ValueError) as exc:
        raise InvalidInput(f"{name}: cannot be written as JSON ({exc})", field=name) from exc


def loads_json(data: bytes, name: str) -> Any:
    """Parse JSON bytes; a syntax error or NaN/Infinity raises :class:`InvalidInput` naming ``name``."""
    try:
        return json.loads(data.decode("utf-8"), parse_constant=_reject_constant)
    except (UnicodeDecodeError, ValueError) as exc:
        raise InvalidInput(f"{name}: not valid JSON ({exc})", field=name) from exc


def check_arrays(arrays: Mapping[str, Any], name: str, max_elements: int) -> dict[str, np.ndarray]:
    """Return ``arrays`` as numpy arrays after checking names, dtypes, finiteness and size."""
    out: dict[str, np.ndarray] = {}
    for key, value in arrays.items():
        if not isinstance(key, str) or not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_:.-]{0,63}", key):
            raise InvalidInput(f"{name}: array name {str(key)[:40]!r} is not accepted", field=name)
        a = np.asarray(value)
        if a.dtype.kind not in "biufU":
            raise InvalidInput(f"{name}: array {key!r} has dtype {a.dtype}; numbers, bool or str", field=name)
        if a.size > max_elements:
            raise InvalidInput(
                f"{name}: array {key!r} has {a.size} elements, at most {max_elements}", field=name
            )
        if a.dtype.kind == "f" and not np.all(np.isfinite(a)):
            raise InvalidInput(f"{name}: array {key!r} has NaN or infinite values", field=name)
        out[key] = a
    return out


def loads_json_lines(data: bytes, name: str) -> list[Any]:
    """Parse JSON lines; an unfinished last line (no newline: a crash while appending) is left out."""
    lines = data.split(b"\n")
    return [loads_json(line, f"{name} line {k + 1}") for k, line in enumerate(lines[:-1]) if line.strip()]


def encode_array_bundle(
    arrays: Mapping[str, Any], meta: Mapping[str, Any], name: str, max_elements: int
) -> bytes:
    """The bytes of an .npz holding ``arrays`` (checked) and the JSON ``meta`` as the string ``__meta__``."""
    checked = check_arrays(arrays, name, max_elements)
    if META_KEY in arrays:
        raise InvalidInput(f"{name}: array name {META_KEY!r} is reserved", field=name)
    buffer = io.BytesIO()
    np.savez_compressed(buffer, **checked, **{META_KEY: np.array(dumps_json(dict(meta), name).decode())})
    return buffer.getvalue()


def decode_array_bundle(
    data: bytes, name: str, *, max_bytes: int, max_elements: int, require_meta: bool = True
) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """Validate and decode the bytes of an .npz (no pickle; finite; size-capped): ``(arrays, meta)``.

    With ``require_meta=False`` a plain .npz (no ``__meta__``) is accepted and its meta is ``{}``.
    """
    try:
        with zipfile.ZipFile(io.BytesIO(data)) as z:
            if sum(i.file_size for i in z.infolist()) > max_bytes:
                raise InvalidInput(f"{name}: arrays larger than {max_bytes} bytes", field=name)
        with np.load(io.BytesIO(data), allow_pickle=False) as npz:
            raw = {key: npz[key] for key in npz.files}
    except InvalidInput:
        raise
    except Exception as exc:  # np.load raises many types (ValueError, BadZipFile, EOFError, OSError).
        raise InvalidInput(f"{name}: not a valid array bundle ({exc})", field=name) from exc
    meta_array = raw.pop(META_KEY, None)
    if meta_array is None and not require_meta:
        return check_arrays(raw, name, max_elements), {}
    if meta_array is None or meta_array.dtype.kind != "U" or meta_array.ndim != 0:
        raise InvalidInput(f"{name}: array bundle has no {META_KEY} metadata", field=name)
    meta = loads_json(str(meta_array).encode(), name)
    if not isinstance(meta, dict):
        raise InvalidInput(f"{name}: metadata must be a JSON object", field=name)
    return check_arrays(raw, name, max_elements), meta


def migrate(meta: Any, name: str) -> dict[str, Any]:
    """Bring a session.json to :data:`SCHEMA_VERSION` through :data:`MIGRATIONS`; refuse unknown versions."""
    if not isinstance(meta, dict):
        raise InvalidInput(f"{name}: must be a JSON object", field=name)
    version = meta.get("schema_version")
    if not isinstance(version, int) or isinstance(version, bool) or version < 1:
        raise InvalidInput(
            f"{name}: schema_version {version!r} is not a version (1..{SCHEMA_VERSION})", field=name
        )
    if version > SCHEMA_VERSION:
        raise InvalidInput(
            f"{name}: schema_version {version} is from a newer studio (this one reads 1..{SCHEMA_VERSION})",
            field=name,
        )
    while version < SCHEMA_VERSION:
        meta = {**MIGRATIONS[version](meta), "schema_version": version + 1}
        version += 1
    return meta
