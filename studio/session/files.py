"""The learned files of a session, read and written through the :class:`~studio.store.folder.Store`.

Under ``sessions/<id>/``: ``demonstrations/<k>.npz``, ``model.json`` (the task model, chapter 3),
``ds_model.json`` (the dynamical-system model of chapters 4-5, for tasks with a box) and
``reproductions/<r>.npz``. ``session.json``, which lists them, is the session's to write, last.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np

from studio.arm.ds_model import DSModel
from studio.demos.demonstration import Demonstration
from studio.demos.files import demonstration_arrays, demonstration_from_arrays
from studio.learn.reproduce import TaskModel
from studio.store.folder import Store


def demonstration_bundle(demo: Demonstration, index: int) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """Arrays and metadata of ``demonstrations/<index>.npz``."""
    arrays, description = demonstration_arrays(demo)
    return arrays, {"index": index, **description}


def save_demonstration(store: Store, session_id: str, index: int, demo: Demonstration) -> None:
    """Write ``demonstrations/<index>.npz``."""
    arrays, meta = demonstration_bundle(demo, index)
    store.save_array_bundle(session_id, f"demonstrations/{index}.npz", arrays, meta)


def load_demonstrations(store: Store, session_id: str, indices: Iterable[int]) -> dict[int, Demonstration]:
    """The demonstrations ``indices`` of the session, by index."""
    demonstrations = {}
    for k in indices:
        arrays, meta = store.load_array_bundle(session_id, f"demonstrations/{int(k)}.npz")
        demonstrations[int(k)] = demonstration_from_arrays(arrays, meta)
    return demonstrations


def save_models(store: Store, session_id: str, model: TaskModel, ds_model: DSModel | None) -> None:
    """Write ``model.json`` and ``ds_model.json`` (removed when ``ds_model`` is None)."""
    if ds_model is not None:
        store.save_json(session_id, "ds_model.json", ds_model.to_dict())
    elif store.path_of(session_id, "ds_model.json").is_file():
        store.delete_file(session_id, "ds_model.json")
    store.save_json(session_id, "model.json", model.to_dict())


def load_models(store: Store, session_id: str) -> tuple[TaskModel, DSModel | None]:
    """The task model and, if it was fitted, the dynamical-system model."""
    model = TaskModel.from_dict(store.load_json(session_id, "model.json"))
    if not store.path_of(session_id, "ds_model.json").is_file():
        return model, None
    return model, DSModel.from_dict(store.load_json(session_id, "ds_model.json"))


def save_reproduction(
    store: Store, session_id: str, view: Mapping[str, Any], arrays: Mapping[str, np.ndarray]
) -> None:
    """Write ``reproductions/<view["id"]>.npz``."""
    store.save_array_bundle(session_id, f"reproductions/{view['id']}.npz", arrays, view)


def prune_reproductions(store: Store, session_id: str, first_kept: int) -> None:
    """Remove the reproductions older than ``first_kept``."""
    for old in store.files(session_id, "reproductions"):
        if int(old.split("/")[1].removesuffix(".npz")) < first_kept:
            store.delete_file(session_id, old)
