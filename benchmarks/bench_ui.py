"""Figures of the 3-D studio's drawing: pose update cost and rate, and page load in headless Chromium.

Prints: the cost of one ``RobotView.update`` (HOAP-3, all bodies, one atomic group); the rate at which a
websocket client (tests/ui_client.py) receives pose updates, and their latency, when the simulation pushes
them at 20 Hz and 60 Hz; and, when a Chromium is installed, the time from opening the studio's address to
an interactive page and the browser's frame rate while poses stream at 20 Hz.

Run: ``.venv/bin/python benchmarks/bench_ui.py``
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

import mujoco
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

from browser import FLAGS, chromium_executable, skip_reason  # noqa: E402
from ui_client import FakeBrowser  # noqa: E402

from studio.sim.robot import load_robot  # noqa: E402
from studio.ui import app_shell, render  # noqa: E402


def poses(model: mujoco.MjModel, k: int) -> tuple[np.ndarray, np.ndarray]:
    data = mujoco.MjData(model)
    hinges = model.jnt_qposadr[model.jnt_type == mujoco.mjtJoint.mjJNT_HINGE]
    data.qpos[hinges] = 0.4 * np.sin(0.1 * k + np.arange(len(hinges)))
    mujoco.mj_kinematics(model, data)
    return data.xpos.copy(), data.xquat.copy()


def stream(view: render.RobotView, model: mujoco.MjModel, rate_hz: float, seconds: float) -> list[float]:
    """Push poses at ``rate_hz`` for ``seconds``; the send times."""
    sent, period, start = [], 1.0 / rate_hz, time.perf_counter()
    for k in range(int(rate_hz * seconds)):
        time.sleep(max(0.0, start + k * period - time.perf_counter()))
        sent.append(time.perf_counter())
        view.update(*poses(model, k))
    return sent


def client_rate(
    server: object, view: render.RobotView, model: mujoco.MjModel, rate_hz: float, seconds: float = 3.0
) -> tuple[float, list[float]]:
    """Rate [Hz] at which a websocket client receives the hand's pose pushed at ``rate_hz``, and the
    latency [s] of each update it receives (matched by position)."""
    hand = f"/robot/body{model.nbody - 2}"
    sent_at: dict[tuple[float, ...], float] = {}
    arrivals: list[float] = []
    latencies: list[float] = []
    with FakeBrowser.connect(f"ws://127.0.0.1:{server.get_port()}") as client:  # type: ignore[attr-defined]
        time.sleep(0.5)

        def track(message: dict) -> None:
            if message["type"] == "SetPositionMessage" and message["name"] == hand:
                arrivals.append(time.perf_counter())
                key = tuple(np.round(message["position"], 6))
                if key in sent_at:
                    latencies.append(arrivals[-1] - sent_at[key])

        client.listeners.append(track)
        period, start = 1.0 / rate_hz, time.perf_counter()
        for k in range(int(rate_hz * seconds)):
            time.sleep(max(0.0, start + k * period - time.perf_counter()))
            xpos, xquat = poses(model, k)
            sent_at[tuple(np.round(xpos[model.nbody - 2], 6))] = time.perf_counter()
            view.update(xpos, xquat)
        time.sleep(0.3)
    return (len(arrivals) - 1) / (arrivals[-1] - arrivals[0]), latencies


def main() -> None:
    model = load_robot("hoap3").mj_model
    server = app_shell.start_viser("127.0.0.1", 0)
    view = render.RobotView(server, model)
    costs = []
    for k in range(200):
        xpos, xquat = poses(model, k)
        start = time.perf_counter()
        view.update(xpos, xquat)
        costs.append(time.perf_counter() - start)
    print(f"RobotView.update, HOAP-3 ({model.nbody} bodies): median {1e3 * statistics.median(costs):.3f} ms")

    for rate in (20.0, 60.0):
        received, latencies = client_rate(server, view, model, rate)
        print(
            f"poses pushed at {rate:.0f} Hz: a websocket client receives {received:.1f} Hz; latency from "
            f"update() to received: median {1e3 * statistics.median(latencies):.1f} ms, "
            f"max {1e3 * max(latencies):.1f} ms"
        )

    reason = skip_reason()
    if reason is not None:
        print(f"browser figures skipped: {reason}")
        server.stop()
        return
    from playwright.sync_api import sync_playwright

    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=chromium_executable(), args=list(FLAGS))
        ready_label = "ready"
        server.gui.add_button(ready_label)
        loads = []
        for _ in range(3):
            page = browser.new_page(viewport={"width": 1280, "height": 800})
            start = time.perf_counter()
            page.goto(f"http://127.0.0.1:{server.get_port()}/")
            page.get_by_text(ready_label).wait_for(state="visible", timeout=20_000)
            loads.append(time.perf_counter() - start)
            page.close()
        print(f"page load to interactive (viser page, HOAP-3): {', '.join(f'{t:.2f}' for t in loads)} s")
        page = browser.new_page(viewport={"width": 1280, "height": 800})
        page.goto(f"http://127.0.0.1:{server.get_port()}/")
        page.get_by_text(ready_label).wait_for(state="visible", timeout=20_000)
        page.evaluate(
            "window.__frames = 0; (function f() { window.__frames++; requestAnimationFrame(f); })()"
        )
        time.sleep(3.0)
        idle = page.evaluate("window.__frames") / 3.0
        page.evaluate("window.__frames = 0")
        stream(view, model, 20.0, 3.0)
        frames = page.evaluate("window.__frames") / 3.0
        print(
            f"headless browser frames (software WebGL): idle {idle:.1f} fps, poses at 20 Hz {frames:.1f} fps"
        )
        browser.close()
    server.stop()


if __name__ == "__main__":
    main()
