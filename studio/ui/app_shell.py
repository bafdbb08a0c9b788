"""The two doors of the studio: the viser server (3-D studio) and the landing page that leads to it.

:func:`start_viser` starts viser with the studio's look (no share button: it would call a server outside;
the camera looks at the robot and its table). :func:`landing_router` serves ``frontend_assets/`` at
``/`` and sends the Start button, through ``/studio``, to the address of the 3-D studio, which the API gives
as a function of the request (the host the browser used, the viser port, a token when one is set).
"""

from __future__ import annotations

import contextlib
import io
from collections.abc import Callable

import viser
from fastapi import APIRouter, HTTPException, Request
from fastapi.responses import FileResponse, RedirectResponse

from studio.exceptions import ResourceMissing
from studio.resources import resource_dir, resource_path

ASSETS = resource_path("frontend_assets")
"""The landing page, its style sheet and the educators' lesson (no external resources): ``studio/_assets`` in
an installed package, ``frontend_assets/`` in a checkout."""

TITLE = "RbD Studio"
BRAND_COLOUR = (31, 119, 180)
CAMERA_POSITION = (0.50, -0.32, 0.72)
"""Initial viewpoint [m] (viser's own Reset View): studio.ui.camera's Reset view of HOAP-3's upper body,
right arm and box, in front of the robot (x forward, y left, z up) and to its right. Each browser's camera is
then framed on its own session's robot and objects."""
CAMERA_LOOK_AT = (0.10, -0.02, 0.42)

StudioUrl = Callable[[Request], str]


def start_viser(host: str = "127.0.0.1", port: int = 8080, *, label: str = TITLE) -> viser.ViserServer:
    """Start the viser server of the 3-D studio and give it the studio's theme and viewpoint.

    Parameters
    ----------
    host, port : str, int
        Address to bind; ``port=0`` lets the system choose. A busy port makes viser try the next ones, so
        read the bound port with ``server.get_port()``.
    label : str
        Title shown at the top of the control panel.
    """
    # Viser prints a banner with its own address even when not verbose; the studio's address is the one to
    # give people (viser is reached through it), so the banner is kept off the terminal.
    with contextlib.redirect_stdout(io.StringIO()):
        server = viser.ViserServer(host=host, port=port, label=label, verbose=False)
    server.gui.configure_theme(
        titlebar_content=None, show_logo=False, show_share_button=False, brand_color=BRAND_COLOUR
    )
    server.scene.set_up_direction("+z")
    server.initial_camera.position = CAMERA_POSITION
    server.initial_camera.look_at = CAMERA_LOOK_AT
    return server


def viser_url(request: Request, port: int) -> str:
    """The 3-D studio's address on the host name the browser used for ``request`` (so that ``localhost``,
    ``127.0.0.1`` and a LAN address all work), with the request's ``token`` query parameter kept."""
    host = request.url.hostname or "127.0.0.1"
    host = f"[{host}]" if ":" in host else host
    token = request.query_params.get("token")
    return f"http://{host}:{port}/" + (f"?token={token}" if token else "")


def _asset(name: str) -> FileResponse:
    try:
        folder = resource_dir("frontend_assets")
    except ResourceMissing as error:  # an installation fault, not the client's: a 500 that says so
        raise HTTPException(status_code=500, detail=str(error)) from None
    files = {path.name: path for path in folder.iterdir() if path.is_file()}
    if name not in files:
        raise HTTPException(status_code=404, detail=f"asset: {name!r} not found; available: {sorted(files)}")
    return FileResponse(files[name])


def landing_router(studio_url: StudioUrl) -> APIRouter:
    """Routes of the landing page, to include in the API app: ``/`` (the page), ``/lesson`` (the guided
    lesson for educators), ``/admin`` (the administrator's page), ``/assets/{name}`` (its files),
    ``/studio`` (a redirect to the 3-D studio) and ``GET /api/studio-url`` (the same address as JSON).

    Parameters
    ----------
    studio_url : callable
        Gives the 3-D studio's address for a request, e.g. ``lambda r: viser_url(r, server.get_port())``.
    """
    router = APIRouter()

    @router.get("/", include_in_schema=False)
    def landing() -> FileResponse:
        return _asset("index.html")

    @router.get("/admin", include_in_schema=False)
    def admin() -> FileResponse:
        return _asset("admin.html")

    @router.get("/lesson", include_in_schema=False)
    def lesson() -> FileResponse:
        return _asset("lesson.html")

    @router.get("/assets/{name}", include_in_schema=False)
    def asset(name: str) -> FileResponse:
        return _asset(name)

    @router.get("/studio", include_in_schema=False)
    def studio(request: Request) -> RedirectResponse:
        return RedirectResponse(studio_url(request), status_code=307)

    @router.get("/api/studio-url", tags=["studio"], summary="Address of the 3-D studio (viser)")
    def studio_address(request: Request) -> dict[str, str]:
        """The address the landing page's Start button opens: the 3-D studio served by viser."""
        return {"url": studio_url(request)}

    return router
