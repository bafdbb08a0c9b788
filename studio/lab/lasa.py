"""Loader of the LASA handwriting dataset (Khansari-Zadeh & Billard 2011), read in place from a folder.

The dataset's licence allows non-commercial academic use and forbids redistribution: the studio never copies
the files, it reads ``<data_dir>/<Shape>.mat`` where the user keeps them. Each file holds 7 demonstrations of
1000 samples in 2-D, every one ending at (0, 0) with zero velocity. Positions are in the dataset's own units
(read as mm), velocities in those units per second; ``vel`` and ``acc`` are forward differences whose last
sample is 0.
"""

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import scipy.io

from studio.exceptions import InvalidInput, NotFound

SHAPES: tuple[str, ...] = (
    "Angle", "BendedLine", "CShape", "DoubleBendedLine", "GShape", "heee", "JShape", "JShape_2", "Khamesh",
    "Leaf_1", "Leaf_2", "Line", "LShape", "NShape", "PShape", "RShape", "Saeghe", "Sharpc", "Sine", "Snake",
    "Spoon", "Sshape", "Trapezoid", "Worm", "WShape", "Zshape",
    "Multi_Models_1", "Multi_Models_2", "Multi_Models_3", "Multi_Models_4",
)  # fmt: skip
"""The 30 shapes in the order of the dataset's own loader (26 single patterns, then Multi_Models_1-4)."""

SINGLE_PATTERN_SHAPES: tuple[str, ...] = SHAPES[:26]
"""The 26 single-pattern shapes over which SEDS's published means are taken."""


@dataclass(frozen=True)
class LasaDemo:
    """One demonstration of a LASA shape.

    Attributes
    ----------
    t : ndarray of shape (T,)
        Time [s] from 0.
    pos : ndarray of shape (T, 2)
        Positions [mm].
    vel : ndarray of shape (T, 2)
        Velocities [mm/s] (forward differences; the last is 0).
    acc : ndarray of shape (T, 2)
        Accelerations [mm/s^2] (forward differences of ``vel``).
    dt : float
        Sampling period [s].
    """

    t: np.ndarray
    pos: np.ndarray
    vel: np.ndarray
    acc: np.ndarray
    dt: float

    def subsample(self, step: int) -> "LasaDemo":
        """Every ``step``-th sample (ds-opt evaluates LASA at ``step = 2``, 500 samples per demo)."""
        if step < 1:
            raise InvalidInput(f"step must be an int >= 1, got {step!r}", field="step")
        s = slice(None, None, step)
        return LasaDemo(self.t[s], self.pos[s], self.vel[s], self.acc[s], self.dt * step)


def check_data_dir(data_dir: str | Path) -> Path:
    """The dataset folder as a Path; raise :class:`InvalidInput` naming it if it holds no LASA shape."""
    path = Path(data_dir).expanduser()
    if not path.is_dir():
        raise InvalidInput(
            f"data_dir {str(path)!r} is not a folder: give the folder holding the LASA .mat files "
            "(the LASA handwriting dataset, downloaded from its authors; it is not shipped here)",
            field="data_dir",
        )
    if not any((path / f"{name}.mat").is_file() for name in SHAPES):
        raise InvalidInput(
            f"data_dir {str(path)!r} holds none of the LASA files ({SHAPES[0]}.mat, ..., {SHAPES[-1]}.mat)",
            field="data_dir",
        )
    return path


def list_shapes(data_dir: str | Path) -> list[str]:
    """The shapes of :data:`SHAPES` whose file is present in ``data_dir``, in that order."""
    path = check_data_dir(data_dir)
    return [name for name in SHAPES if (path / f"{name}.mat").is_file()]


def load_shape(data_dir: str | Path, name: str) -> list[LasaDemo]:
    """The 7 demonstrations of shape ``name``, from ``scipy.io.loadmat(file)["demos"][0, n][0, 0]``.

    Raises
    ------
    InvalidInput
        ``data_dir`` is not a LASA folder.
    NotFound
        ``name`` is not a shape, or its file is missing (the message lists the shapes present).
    """
    path = check_data_dir(data_dir)
    file = path / f"{name}.mat"
    if name not in SHAPES or not file.is_file():
        raise NotFound(
            f"shape {name!r} not found in {str(path)!r}; available: {', '.join(list_shapes(path))}"
        )
    demos = scipy.io.loadmat(file)["demos"]
    out = []
    for n in range(demos.shape[1]):
        record = demos[0, n][0, 0]
        out.append(
            LasaDemo(
                t=np.asarray(record["t"], dtype=float).ravel(),
                pos=np.asarray(record["pos"], dtype=float).T,
                vel=np.asarray(record["vel"], dtype=float).T,
                acc=np.asarray(record["acc"], dtype=float).T,
                dt=float(np.asarray(record["dt"]).ravel()[0]),
            )
        )
    return out
