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
