"""The audition page's server on a thread, and raw exchanges with it (tests of gazeexport.view)."""

from __future__ import annotations

import contextlib
import socket
import threading

from gazeexport.jobs import CharacterChoice
from gazeexport.view.server import make_server


@contextlib.contextmanager
def serving(character: CharacterChoice):
    """The page's server for ``character``, serving on a thread: (server, its URL)."""
    httpd = make_server(character, 0)
    threading.Thread(target=httpd.serve_forever, daemon=True).start()
    try:
        yield httpd, f"http://127.0.0.1:{httpd.server_address[1]}/"
    finally:
        httpd.shutdown()
        httpd.server_close()


def exchange(port: int, request: bytes) -> bytes:
    """Everything the server answers to the raw bytes ``request`` on a fresh connection, until it closes it."""
    with socket.create_connection(("127.0.0.1", port), timeout=30) as client:
        try:
            client.sendall(request)
            client.shutdown(socket.SHUT_WR)
        except OSError:
            pass  # the server answered and closed before it read everything (a request line too long)
        answer = b""
        while chunk := client.recv(1 << 16):
            answer += chunk
        return answer
