"""The studio's Python API (``import studio`` re-exports it): :func:`open`, :class:`Studio`,
:class:`Session`, :class:`Job` and the results as numpy arrays."""

from studio.client.job import Job, Progress
from studio.client.results import RelearningResult, Reproduction
from studio.client.studio import Session, Studio, open

__all__ = ["Job", "Progress", "RelearningResult", "Reproduction", "Session", "Studio", "open"]
