"""Errors raised by the studio.

Every error a user can cause is a :class:`StudioError`. Input errors are also ``ValueError`` and their message
names the field and the accepted range, so the API can answer 422 and the UI can show a notification.
"""


class StudioError(Exception):
    """Root of every error the studio raises on purpose."""


class InvalidInput(StudioError, ValueError):
    """A value given by a user, a file or a caller is outside what is accepted.

    The message names the field and the accepted range or options.
    """

    def __init__(self, message: str, *, field: str | None = None) -> None:
        super().__init__(message)
        self.field = field


class RobotError(InvalidInput):
    """Unknown robot or arm, or a robot file that cannot be loaded."""


class SceneError(InvalidInput):
    """An object that is not finite, off the table, or overlapping the robot."""


class DemonstrationError(InvalidInput):
    """A demonstration that fails validation (non-finite, too short, outside joint limits, ...)."""


class ModelError(StudioError):
    """A learning model used before it is fitted, or that cannot be fitted on the data given."""


class NotFittedError(ModelError, ValueError):
    """A model used before :meth:`fit` (a ``ValueError`` too, as scikit-learn's own)."""


class Conflict(StudioError):
    """A command that conflicts with one already running (HTTP 409)."""


class NotFound(StudioError, KeyError):
    """An id that names nothing (HTTP 404)."""

    def __str__(self) -> str:  # KeyError quotes its message; keep it readable.
        return str(self.args[0]) if self.args else ""


class ResourceMissing(StudioError):
    """A file that ships with the studio (a robot model, the landing page) is not installed (HTTP 500): the
    installation is broken, the request was fine."""
