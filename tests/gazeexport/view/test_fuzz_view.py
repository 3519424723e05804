"""Hostile requests to the audition page's server, sent as raw bytes to the real server on an ephemeral port:
whatever the method, request target, query, headers and body, it answers with a well-formed status line
and headers, 200 only with the page or a file shipped in gazeexport/view/static, 4xx for anything else,
and nothing raises out of its handler (no traceback on stderr, no connection closed unanswered).

The budget is a bounded share of the fuzz suite's (FUZZ_EXAMPLES): each case is one connection, and the
module stays within about 20 s.
"""

from __future__ import annotations

import hashlib
import re
from dataclasses import dataclass
from pathlib import Path

import pytest
from hypothesis import event, given, settings
from hypothesis import strategies as st

from gazeexport.jobs import CharacterChoice
from gazeexport.view.server import STATIC, TOKEN_HEADER
from helpers.view_server import exchange, serving

EXAMPLES = max(10, settings.default.max_examples // 2)  # 75 at the default budget of 150
SHIPPED = {hashlib.sha256(path.read_bytes()).digest() for path in Path(str(STATIC)).rglob("*") if path.is_file()}
STATUS_LINE = re.compile(rb"HTTP/1\.[01] (\d{3}) [^\r\n]*")
HEADER_LINE = re.compile(rb"[!#$%&'*+.^_`|~0-9A-Za-z-]+: [^\r\n]*")


@pytest.fixture(scope="module")
def page():
    """(port, token) of a page server for the reference head, serving on a thread."""
    with serving(CharacterChoice()) as (httpd, _):
        yield httpd.server_address[1], httpd.RequestHandlerClass.token


# The pieces of a request a hostile page or client could send. Path segments that try to leave static/.
SEGMENTS = st.sampled_from(
    ["..", ".", "", "%2e%2e", "%2E%2e", ".%2e", "%2e.", "..%2f", "%2f", "%00", "\x00", "..\\..", "\\", "~"]
    + ["static", "api", "clip", "sample", "vendor", "three", "build", "app.js", "index.html", "server.py"]
    + ["etc", "passwd", "c1.glb", "c0.csv", "%", "%zz", "\u00e9", "a" * 255, "\x7f", ";", "#", "?"]
)
PREFIXES = st.sampled_from(["/", "/static/", "/static//", "/api/clip/", "/api/sample", "//", "", "http://127.0.0.1/"])
TARGETS = st.one_of(
    st.tuples(PREFIXES, st.lists(SEGMENTS, max_size=8).map("/".join)).map("".join),
    st.text(st.characters(blacklist_characters="\r\n"), max_size=200),
    st.integers(300, 70_000).map(lambda n: "/static/" + "a/" * (n // 2)),  # past PATH_MAX and the line limit
    st.sampled_from(["/etc/passwd", "/static/../server.py", "/static/%2e%2e/server.py", "/static/./app.js"]),
)
METHODS = st.one_of(
    st.sampled_from(["GET", "POST", "HEAD", "PUT", "DELETE", "OPTIONS", "PATCH", "TRACE", "CONNECT", "get"]),
    st.text(st.characters(min_codepoint=33, max_codepoint=126), min_size=1, max_size=12),
)
VERSIONS = st.sampled_from(
    ["HTTP/1.1", "HTTP/1.1", "HTTP/1.0", "HTTP/", "http/1.1", "HTTP/1.1.1", "HTTP/x.y", "HTTP/1"]
)
VALUES = st.text(st.characters(min_codepoint=32, max_codepoint=255, blacklist_characters="\x7f"), max_size=80)
NAMES = st.text(st.sampled_from("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789-_"), min_size=1)
BODIES = st.one_of(st.just(b""), st.binary(max_size=2000))


@dataclass(frozen=True)
class Asked:
    """What a generated request asked for: its method, and whether its Host and Origin are the server's own."""

    method: str
    own_host: bool
    own_origin: bool


def request_of(port: int, token: str, parts) -> tuple[bytes, Asked]:
    """The raw bytes of one generated request (REQUESTS), and what it asked for."""
    method, target, query, version, host, origin, send_token, headers, body, length = parts
    own = [f"127.0.0.1:{port}", f"localhost:{port}"]
    host_value = {"own": own[0], "localhost": own[1], "none": None}.get(host, host)
    origin_value = {"own": f"http://{own[0]}", "none": None}.get(origin, origin)
    lines = [f"{method} {target}{'?' + query if query is not None else ''} {version}"]
    if host_value is not None:
        lines.append(f"Host: {host_value}")
    if origin_value is not None:
        lines.append(f"Origin: {origin_value}")
    if send_token is not None:
        lines.append(f"{TOKEN_HEADER}: {token if send_token else 'guess'}")
    lines += [f"{name}: {value}" for name, value in headers]
    if length is not None:
        lines.append(f"Content-Length: {len(body) if length == 'true' else length}")
    head = ("\r\n".join(lines) + "\r\n\r\n").encode("utf-8", "surrogatepass")  # lone surrogates: not UTF-8
    own_origin = origin_value is None or origin_value in {f"http://{value}" for value in own}
    return head + body, Asked(method, host_value in own, own_origin)


REQUESTS = st.tuples(
    METHODS,
    TARGETS,
    st.none() | st.text(st.characters(blacklist_characters="\r\n #"), max_size=120),
    VERSIONS,
    st.sampled_from(["own", "own", "own", "localhost", "none"]) | VALUES,
    st.sampled_from(["none", "none", "own"]) | VALUES,
    st.none() | st.booleans(),
    st.lists(st.tuples(NAMES, VALUES), max_size=4),
    BODIES,
    st.none() | st.sampled_from(["true", "0", "-1", "99999999", "x", "1e3"]),
)


def parse_answer(answer: bytes) -> tuple[int, list[bytes], bytes]:
    """(status, header lines, body) of a well-formed HTTP/1.x answer; AssertionError for anything else."""
    head, separator, body = answer.partition(b"\r\n\r\n")
    assert separator, f"no end of headers in {answer[:200]!r}"
    status_line, *headers = head.split(b"\r\n")
    match = STATUS_LINE.fullmatch(status_line)
    assert match, f"not a status line: {status_line[:200]!r}"
    for line in headers:
        assert HEADER_LINE.fullmatch(line), f"not a header line: {line[:200]!r}"
    return int(match[1]), headers, body


@settings(max_examples=EXAMPLES)
@given(parts=REQUESTS)
def test_any_request_gets_a_well_formed_answer_and_only_shipped_files(page, capfd, parts):
    port, token = page
    request, asked = request_of(port, token, parts)
    status, headers, body = parse_answer(exchange(port, request))
    event(f"status {status}")  # counted by --hypothesis-show-statistics
    length = [line for line in headers if line.lower().startswith(b"content-length:")]
    if length and asked.method != "HEAD":
        assert int(length[0].split(b":")[1]) == len(body)
    if status == 200:  # only the page, a shipped file, or a clip the page's own request sampled
        assert asked.own_host and asked.own_origin, asked
        served = hashlib.sha256(body).digest() in SHIPPED or b'name="gazeexport-token"' in body
        sampled = asked.method == "POST" and body.startswith(b'{"id": ')
        assert served or sampled, (asked, body[:200])
    else:
        assert 400 <= status < 500, (status, asked, body[:200])
    assert "Traceback" not in capfd.readouterr().err
