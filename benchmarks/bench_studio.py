"""Figures of the browser studio, measured through the gate as ``studio serve`` runs it, and its screenshot.

Prints: the rate of arm pose updates a browser receives while the hand is dragged at 20 Hz; the latency
from a drag update to the first arm pose after it; the time from moving an obstacle's gizmo to the
recomputed plan arriving (the studio's default method: the dynamical system of chapter 4, studio.arm.rollout);
and, with Chromium, page load to interactive. The reproduction with the obstacle uses that method too.
Saves ``docs/studio-relearning.png``: the studio mid-relearning (box task, an obstacle, Taguchi trials), seen
from the studio's own default camera.

Run: ``.venv/bin/python benchmarks/bench_studio.py``
"""

from __future__ import annotations

import statistics
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np
import uvicorn
from fastapi import FastAPI

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

from browser import launch, open_page  # noqa: E402
from ui_client import FakeBrowser  # noqa: E402

from studio.api.security import SecurityMiddleware, Settings  # noqa: E402
from studio.exceptions import StudioError  # noqa: E402
from studio.session.manager import SessionManager  # noqa: E402
from studio.store.folder import Store  # noqa: E402
from studio.ui import app_shell, gate  # noqa: E402
from studio.ui.live import PLAN_METHOD  # noqa: E402
from studio.ui.studio import StudioUI  # noqa: E402
from studio.ui.teach import HANDLE  # noqa: E402

OBSTACLE = {"name": "obstacle", "kind": "obstacle", "size": [0.04, 0.04, 0.2]}
OBSTACLE_OFFSETS = [
    np.array(d) for d in ((0.06, 0.0, 0.0), (0.07, 0.03, 0.0), (0.0, -0.07, 0.0), (0.07, -0.04, 0.0))
]
"""Places beside the box [m] tried for the obstacle: the first in the learned approach's way is used."""


def serve(ui: StudioUI) -> tuple[uvicorn.Server, str]:
    app = FastAPI()
    app.include_router(app_shell.landing_router(gate.studio_url))
    app.include_router(gate.router(lambda: ui))
    config = uvicorn.Config(SecurityMiddleware(app, Settings(port=0)), host="127.0.0.1", port=0,
                            log_level="warning", lifespan="off")  # fmt: skip
    server = uvicorn.Server(config)
    threading.Thread(target=server.run, daemon=True).start()
    while not server.started:
        time.sleep(0.02)
    return server, f"127.0.0.1:{server.servers[0].sockets[0].getsockname()[1]}"


def arrivals(browser: FakeBrowser, prefix: str) -> list[float]:
    """Arrival times of messages that move or create nodes under ``prefix``, one per received batch."""
    times: list[float] = []

    def listen(message: dict) -> None:
        if str(message.get("name", "")).startswith(prefix):
            now = time.perf_counter()
            if not times or now - times[-1] > 1e-3:
                times.append(now)

    browser.listeners.append(listen)
    return times


def drag_figures(address: str, manager: SessionManager) -> None:
    session = manager.create()
    with FakeBrowser.connect(f"ws://{address}/viser/s/{session.id}") as browser:
        browser.wait_for_gui("Record", timeout=30.0)
        browser.wait_until(lambda: HANDLE in browser.owners)
        poses = arrivals(browser, "/robot/")
        hand = np.asarray(session.recording_state()["hand"])
        path = hand + np.linspace(0, 1, 60)[:, None] * [0.0, -0.05, -0.06]
        sent = []
        for k, point in enumerate(path):
            sent.append(time.perf_counter())
            phase = "start" if k == 0 else "end" if k == len(path) - 1 else "update"
            browser.send_node_drag(HANDLE, path[0], point, phase)  # the mouse on the hand's ball
            time.sleep(0.05)
        time.sleep(0.5)
    window = [t for t in poses if sent[0] <= t <= sent[-1]]
    latencies = [next(t for t in poses if t > s) - s for s in sent[1:-1] if any(t > s for t in poses)]
    print(f"pose updates received while dragging at 20 Hz: {len(window) / (sent[-1] - sent[0]):.1f} Hz")
    print(f"drag update -> next arm pose: median {1e3 * statistics.median(latencies):.1f} ms, "
          f"p90 {1e3 * np.percentile(latencies, 90):.1f} ms")  # fmt: skip
    print(
        f"demonstration recorded: {len(session.demonstrations)} ({session.demonstrations[0].t.size} samples)"
    )


def prepared(manager: SessionManager) -> object:
    """A trained box-task session with an obstacle beside the box that makes the first reproduction fail
    (with :data:`~studio.ui.live.PLAN_METHOD`, the method "Try it" and the live plan use by default)."""
    session = manager.create()
    session.auto_demonstrate(4, seed=1)
    session.train(components=3)
    box = session.scene["box"].position
    plain = [o.to_dict() for o in session.scene]
    for offset in OBSTACLE_OFFSETS:
        obstacle = {**OBSTACLE, "position": (box + offset + [0, 0, 0.1]).tolist()}
        try:
            session.set_scene([*plain, obstacle])
            failed = not session.reproduce(PLAN_METHOD)["success"]
        except StudioError as error:  # overlaps the robot, or encloses the goal
            print(f"obstacle at box + {offset.tolist()} m: {error}")
            continue
        if failed:
            print(f"obstacle at box + {offset.tolist()} m: the first reproduction fails")
            return session
    raise SystemExit(f"no obstacle position among {OBSTACLE_OFFSETS} makes the reproduction fail")


def preview_figures(address: str, session: object) -> None:
    with FakeBrowser.connect(f"ws://{address}/viser/s/{session.id}") as browser:  # type: ignore[attr-defined]
        browser.wait_for_gui("Record", timeout=30.0)
        node = "/objects/obstacle/solid"  # the obstacle itself, dragged on the table
        browser.wait_until(lambda: node in browser.owners)
        plans = arrivals(browser, "/plan")
        start = np.asarray(session.scene["obstacle"].position)  # type: ignore[attr-defined]
        delays = []
        for k, dy in enumerate(np.linspace(0.0, 0.04, 12)):
            before = len(plans)
            sent = time.perf_counter()
            browser.send_node_drag(node, start, start + [0.0, dy, 0.0], "start" if k == 0 else "update")
            deadline = sent + 5.0
            while len(plans) == before and time.perf_counter() < deadline:
                time.sleep(0.002)
            if len(plans) > before:
                delays.append(plans[before] - sent)
        browser.send_node_drag(node, start, start, "end")
        time.sleep(1.0)
    print(f"obstacle moved -> plan redrawn: median {1e3 * statistics.median(delays):.0f} ms, "
          f"max {1e3 * max(delays):.0f} ms over {len(delays)} moves")  # fmt: skip


def browser_figures(address: str, session: object, screenshot: Path) -> None:
    from playwright.sync_api import Error as PlaywrightError

    with launch() as chromium, open_page(chromium, 1400, 860) as (page, log):
        started = time.perf_counter()
        page.goto(f"http://{address}/viser/s/{session.id}/")  # type: ignore[attr-defined]
        page.get_by_text("Record", exact=True).wait_for(state="visible", timeout=30_000)
        loaded = time.perf_counter() - started
        print(f"page load to interactive (headless Chromium, software GL): {loaded:.2f} s")
        page.get_by_role("tab", name="Practise").click()
        try:  # the browser's own "software WebGL" notice
            page.locator(".mantine-Notification-root button").first.click(timeout=3_000)
        except PlaywrightError:
            pass
        result = session.reproduce(PLAN_METHOD)  # type: ignore[attr-defined]
        print(
            f"reproduction with the obstacle: success {result['success']}, touched {result['collided_with']}"
        )
        job = session.start_relearning("taguchi", budget=200, seed=0, stop_on_success=False)  # type: ignore[attr-defined]
        while len(session.job(job["id"])["trials"]) < 30:  # type: ignore[attr-defined]
            page.wait_for_timeout(200)
        page.screenshot(path=str(screenshot))
        session.cancel_job(job["id"])  # type: ignore[attr-defined]
        print(f"screenshot mid-relearning: {screenshot} ({screenshot.stat().st_size} bytes)")
        print(f"external requests: {log.external_requests()}; console errors: {log.console_errors}")


def main() -> None:
    manager = SessionManager(Store(Path(tempfile.mkdtemp())), recording=False)
    viser_server = app_shell.start_viser("127.0.0.1", 0)
    ui = StudioUI(manager, viser_server)
    ui.start()
    http, address = serve(ui)
    try:
        drag_figures(address, manager)
        session = prepared(manager)
        preview_figures(address, session)
        browser_figures(address, session, ROOT / "docs" / "studio-relearning.png")
    finally:
        http.should_exit = True
        ui.close()
        viser_server.stop()
        manager.close()


if __name__ == "__main__":
    main()
