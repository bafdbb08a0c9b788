"""`studio serve`'s listening socket: TCP, so that asyncio turns Nagle's algorithm off on every connection."""

import socket
import time

from studio.api.security import Settings
from studio.serve import listening_socket


def test_the_listening_socket_is_tcp_so_keep_alive_responses_are_not_delayed(tmp_path) -> None:
    sock = listening_socket(Settings(port=0, sessions=tmp_path))
    try:
        assert sock.proto == socket.IPPROTO_TCP
        sock.listen()
        client = socket.create_connection(sock.getsockname()[:2])
        server, _ = sock.accept()
        # What asyncio does for TCP sockets (and only for them): without it, a response written in two parts
        # waits ~40 ms for the client's delayed ACK on a kept-alive connection.
        server.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        start = time.perf_counter()
        for _ in range(5):
            server.sendall(b"head")
            server.sendall(b"body")
            received = b""
            while len(received) < 8:
                received += client.recv(8 - len(received))
            client.sendall(b"next")
            server.recv(4)
        assert (time.perf_counter() - start) / 5 < 0.02
        server.close()
        client.close()
    finally:
        sock.close()
