"""The scikit-learn estimator protocol without importing scikit-learn, and models saved as JSON.

:class:`Estimator` gives ``get_params``/``set_params`` (read from ``__init__``'s keyword arguments, as
:class:`sklearn.base.BaseEstimator` does, so ``sklearn.base.clone`` and pipelines work), the tags
scikit-learn's checks read, and ``save(path)``/``load(path)`` through the subclass's ``to_dict``/``from_dict``
(JSON, never pickle). scikit-learn is imported only when it asks for the tags.
"""

from __future__ import annotations

import inspect
import json
import os
import tempfile
from abc import ABC, abstractmethod
from pathlib import Path
from typing import Any, Self

from studio.exceptions import InvalidInput


class Estimator(ABC):
    """Base of the studio's estimators: parameters are the keyword arguments of ``__init__``, stored as
    given; fitted attributes end with ``_``."""

    _estimator_type = "density_estimator"

    @classmethod
    def _param_names(cls) -> list[str]:
        signature = inspect.signature(cls.__init__)
        return sorted(p.name for p in signature.parameters.values() if p.name != "self")

    def get_params(self, deep: bool = True) -> dict[str, Any]:
        """The constructor's parameters and their values (``deep`` is accepted for scikit-learn)."""
        return {name: getattr(self, name) for name in self._param_names()}

    def set_params(self, **params: Any) -> Self:
        """Set parameters by name; :class:`InvalidInput` names an unknown one and lists the valid ones."""
        valid = self._param_names()
        for name, value in params.items():
            if name not in valid:
                message = f"{name!r} is not a parameter of {type(self).__name__}; parameters: {valid}"
                raise InvalidInput(message, field=name)
            setattr(self, name, value)
        return self

    def __repr__(self) -> str:
        defaults = {
            p.name: p.default for p in inspect.signature(type(self).__init__).parameters.values()
        }
        changed = [f"{k}={v!r}" for k, v in self.get_params().items() if defaults.get(k) != v]
        return f"{type(self).__name__}({', '.join(changed)})"

    def __sklearn_is_fitted__(self) -> bool:
        return any(k.endswith("_") and not k.startswith("_") for k in vars(self))

    def __sklearn_tags__(self) -> Any:
        from sklearn.utils import InputTags, Tags, TargetTags

        return Tags(
            estimator_type=self._estimator_type,
            target_tags=TargetTags(required=False),
            input_tags=InputTags(two_d_array=True),
        )

    # --- JSON files ---------------------------------------------------------------------------------------
    @abstractmethod
    def to_dict(self) -> dict[str, Any]:
        """The fitted model as JSON-safe data (each estimator defines it)."""

    @classmethod
    @abstractmethod
    def from_dict(cls, data: dict[str, Any]) -> Self:
        """The model :meth:`to_dict` gave (each estimator defines it)."""

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the fitted model to ``path`` as JSON (replaced atomically); returns the path."""
        path = Path(path)
        text = json.dumps(self.to_dict(), indent=1)
        with tempfile.NamedTemporaryFile("w", dir=path.parent, suffix=".tmp", delete=False) as file:
            file.write(text)
        os.replace(file.name, path)
        return path

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> Self:
        """Read a model written by :meth:`save`; :class:`InvalidInput` for a file that is not one."""
        try:
            data = json.loads(Path(path).read_text())
        except (OSError, ValueError) as error:
            raise InvalidInput(f"{path}: not a saved {cls.__name__} ({error})", field="path") from None
        if not isinstance(data, dict):
            raise InvalidInput(f"{path}: not a saved {cls.__name__} (a JSON object expected)", field="path")
        return cls.from_dict(data)
