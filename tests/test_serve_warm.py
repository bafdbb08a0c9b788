"""The warm-up of the compiled kernels after ``studio serve`` starts: it waits for the server, loads them
without an error, and gives up when the server stops before starting."""

import logging
import sys
import threading
import time

from studio.serve import warm_kernels


class FakeServer:
    started = False
    should_exit = False


def test_warming_waits_for_the_server_and_loads_the_kernels(caplog) -> None:
    server, took = FakeServer(), []
    with caplog.at_level(logging.ERROR, logger="studio.serve"):
        thread = threading.Thread(target=lambda: took.append(warm_kernels(server)))
        thread.start()
        time.sleep(0.3)
        assert thread.is_alive() and took == []  # nothing before the server has started
        server.started = True
        thread.join(120)
    assert not thread.is_alive() and took[0] > 0
    assert caplog.records == []
    assert "numba" in sys.modules


def test_warming_gives_up_when_the_server_stops_before_starting() -> None:
    server = FakeServer()
    server.should_exit = True
    assert warm_kernels(server) == 0.0


def blocked_while_heavy_is_held(work) -> bool:
    """Whether ``work()``, run in a thread while this thread holds :data:`studio.lazy_imports.HEAVY`, waits
    for it (still running after 1 s), and then finishes once it is released."""
    from studio.lazy_imports import HEAVY

    with HEAVY:
        thread = threading.Thread(target=work, daemon=True)
        thread.start()
        thread.join(1.0)
        waited = thread.is_alive()
    thread.join(300)
    return waited and not thread.is_alive()


def test_the_warm_up_and_the_first_session_import_scipy_and_rerun_one_at_a_time(tmp_path) -> None:
    """Two threads importing ``scipy.spatial``'s submodules at once: CPython hands one a partially
    initialised package (a first request answered 500 beside the warm-up; 15 of 15 bare runs failed). The
    warm-up's imports and the session's recorder import both wait for the one lock."""
    from studio.session.manager import SessionManager

    assert blocked_while_heavy_is_held(lambda: warm_kernels(None))
    manager = SessionManager(tmp_path)
    assert blocked_while_heavy_is_held(manager.create)
    assert len(manager.list()) == 1
