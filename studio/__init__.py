"""RbD Studio: robot programming by demonstration, after Guenter (EPFL thesis, 2009).

The Python API, imported on first use so that ``import studio`` stays cheap::

    import studio
    with studio.open("sessions") as lab, lab.create(task="box") as session:
        session.demonstrate(5, seed=1)
        session.train()
        result = session.reproduce("ds")          # numpy arrays: result.hand_path, result.joint_angles
        job = session.relearn("taguchi", budget=200, seed=1)
        job.wait(progress=lambda done, total, trial: print(done, total, trial["reward"]))
"""

from __future__ import annotations

from typing import Any

__version__ = "0.1.0"

_API = ("open", "Studio", "Session", "Job", "Reproduction", "RelearningResult")
__all__ = ["__version__", *_API]


def __getattr__(name: str) -> Any:
    if name in _API:
        import studio.client

        return getattr(studio.client, name)
    raise AttributeError(f"module 'studio' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted({*globals(), *_API})
