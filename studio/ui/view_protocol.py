"""What the controllers of one browser's panel (:mod:`studio.ui.actions`, :mod:`studio.ui.practise`,
:mod:`studio.ui.teach`, :mod:`studio.ui.imitator_body`) use of the view that owns them
(``studio.ui.view.ClientView``).

The view imports its controllers, so they cannot import it back (``tests/test_imports.py`` forbids the
circle even under ``TYPE_CHECKING``); they are typed with these protocols instead, which the view meets.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Protocol

import numpy as np
import viser

from studio.session.manager import SessionManager
from studio.session.session import Session
from studio.sim.robot import Arm
from studio.ui.live import SessionLive
from studio.ui.overlays import ObjectNodes
from studio.ui.panels import Panels
from studio.ui.render import RobotView


class TryIt(Protocol):
    """The Try it controls, as Practise and the scene's drags use them (``studio.ui.actions.Actions``)."""

    start_chosen: bool

    def reproduce(self, weighted: bool = False) -> None: ...
    def practice_start(self) -> dict[str, Any] | None: ...


class StudioView(Protocol):
    """One browser's view of a session: its handles, its controls and the helpers its controllers call."""

    client: viser.ClientHandle
    session: Session
    live: SessionLive
    manager: SessionManager
    watch: bool
    recording: bool
    arm: Arm
    panels: Panels
    controls: dict[str, Any]
    robot_view: RobotView
    object_nodes: dict[str, ObjectNodes]
    actions: TryIt

    def guarded(self, action: Callable[..., Any]) -> Callable[..., None]: ...
    def notify(self, title: str, body: str) -> None: ...
    def place_kind(self) -> str | None: ...
    def move_object(self, name: str, position: np.ndarray) -> None: ...
    def select_object(self, name: str) -> None: ...
    def show_handle(self, visible: bool) -> None: ...
