"""``gazeexport view``: audition OCEAN codes on a local page before exporting them.

The server answers on 127.0.0.1 only. ``/`` is the page, ``/static/...`` the files shipped in
gazeexport/view/static (three.js r187 among them, with its license). ``/api/sample?ocean=HMLHL
&seed=0&duration=10&model=events`` samples a clip through the same library call as ``gazeexport
sample`` and answers JSON: its id, the code and model it was sampled as, the track (time, x, y,
pupil_mm, blink) and the download names (POST, carrying the page's per-run token in
``X-Gazeexport-Token``);
``/api/clip/<id>.<format>`` gives that clip's files, the same bytes ``gazeexport
sample --ocean CODE --seed N --duration Ds --format glb,usda,vrma,csv`` writes (for ``--rig``: the
character copy, its .vrma for a .vrm, and the track CSV). Requests are bounded: clips of at most
``MAX_VIEW_S`` seconds, one sampled at a time (another request meanwhile gets 429), the last
``KEPT_CLIPS`` kept; bad parameters get 400 and a one-line message the page shows.

It answers only itself: a request whose Host is not 127.0.0.1:PORT or localhost:PORT (a DNS-rebinding
page's), or whose Origin is another site's, gets 403; sampling takes POST with the token the server
wrote into the page it served, so no other page can start it; a download's file name is sent as
printable ASCII (with the UTF-8 name beside it, percent-encoded), so a character file's name cannot
add a header; a client that leaves mid-answer ends its request quietly. ``/static/`` serves only the
shipped files, by their exact names (a request's path is never looked up on disk); a method other than
GET and POST gets 405; every answer, to a malformed request line too, has a status line and headers.
"""

from __future__ import annotations

import hmac
import json
import mimetypes
import re
import secrets
import threading
from collections import OrderedDict
from functools import cache
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from importlib import resources
from pathlib import Path
from urllib.parse import parse_qs, quote, urlparse

from gazeexport.core.direction import direction_from
from gazeexport.core.errors import InputError
from gazeexport.core.parsing import parse_duration, parse_number, parse_seed
from gazeexport.formats.suffixes import GLTF_CONTAINERS, suffix
from gazeexport.jobs import CharacterChoice, Clip, Motion, check_character, sample_files

MAX_VIEW_S = 60.0
KEPT_CLIPS = 8
MODELS = ("events", "paper")
DOWNLOADS = "glb,usda,vrma,csv"  # for a built-in rig; a character file: its copy (+ .vrma for a .vrm) and the CSV
STATIC = resources.files("gazeexport.view") / "static"
TOKEN_HEADER = "X-Gazeexport-Token"
TOKEN_SLOT = b'<meta name="gazeexport-token" content="">'


class Clips:
    """The sampled clips, newest last; one sampled at a time."""

    def __init__(self, character: CharacterChoice):
        self.character = character
        self.busy = threading.Lock()
        self.clips: OrderedDict[str, dict] = OrderedDict()
        self.count = 0

    def sample(self, query: dict[str, str]) -> dict:
        """A new clip from the query's ocean, seed, duration, model and art direction (blink_rate, gaze_range,
        pupil_offset: sample's --blink-rate, --gaze-range, --pupil-offset; empty for the defaults); InputError
        for bad ones."""
        code = query.get("ocean", "")
        seed = parse_seed(query.get("seed", "0"))
        duration = parse_duration(query.get("duration", "10"))
        if not 0 < duration <= MAX_VIEW_S:
            raise InputError(f"duration must be more than 0 s and at most {MAX_VIEW_S:g} s here, not {duration:g} s")
        model = query.get("model", "events")
        if model not in MODELS:
            raise InputError(f"model must be one of {', '.join(MODELS)}, not {model[:20]!r}")
        direction = direction_from(
            blink_rate=query.get("blink_rate") or None,
            gaze_range=parse_number(query.get("gaze_range"), "gaze_range", 1.0),
            pupil_offset_mm=parse_number(query.get("pupil_offset"), "pupil_offset", 0.0),
        )
        if not self.busy.acquire(blocking=False):
            raise Busy("one clip is being sampled; try again when it is done")
        try:  # the bookkeeping too: another request may start the moment the lock is free
            formats = "csv" if self.character.is_file else DOWNLOADS
            clip = Clip(code, duration, seed, model, direction=direction)
            sampled, files = sample_files(clip, self.character, Motion(), formats)
            self.count += 1
            clip_id = f"c{self.count}"
            kept = {fmt: (path.name, data) for fmt, (path, data) in files.items()}
            self.clips[clip_id] = kept
            while len(self.clips) > KEPT_CLIPS:
                self.clips.popitem(last=False)
        finally:
            self.busy.release()
        track = sampled.track
        return {
            "id": clip_id,
            "code": sampled.choice.code,
            "model": sampled.choice.conditioning.name,
            "family": sampled.family,  # the kind of network, as sample's log line names it
            "files": {fmt: name for fmt, (name, _) in kept.items()},
            "play": "avatar" if "avatar" in files else "glb",  # what the page loads
            "track": {name: getattr(track, name).tolist() for name in ("time", "x", "y", "pupil_mm", "blink")},
        }

    def file(self, clip_id: str, fmt: str) -> tuple[str, bytes]:
        try:
            return self.clips[clip_id][fmt]
        except KeyError:
            raise InputError(
                f"no {fmt} of clip {clip_id[:20]} (clips are kept until {KEPT_CLIPS} newer ones)"
            ) from None


class Busy(InputError):
    """The server is sampling another clip."""


@cache
def shipped_files() -> dict[str, Path]:
    """What /static/ serves: each file shipped in gazeexport/view/static by its path there (``vendor/three/LICENSE``).
    A request names one of them exactly or gets 400; the name is never looked up on disk."""
    root = Path(str(STATIC))
    return {path.relative_to(root).as_posix(): path for path in sorted(root.rglob("*")) if path.is_file()}


def attachment(name: str) -> str:
    """A Content-Disposition value for a download named ``name``: its printable ASCII letters, digits and
    ``._-`` as they are and every other character as ``_``, plus the exact UTF-8 name percent-encoded."""
    plain = re.sub(r"[^A-Za-z0-9._-]", "_", name) or "download"
    return f"attachment; filename=\"{plain}\"; filename*=UTF-8''{quote(name, safe='')}"


class PageHandler(BaseHTTPRequestHandler):
    """The page's requests: GET / (the page with this run's token), /static/*, /api/clip/ID.FORMAT; POST
    /api/sample with the token. Anything whose Host or Origin is not this server's is refused (403)."""

    clips: Clips  # the server's clips and the page's token: set on each server's own subclass (make_server)
    token: str
    default_request_version = "HTTP/1.0"  # a request line without one (malformed, or HTTP/0.9) is still
    # answered with a status line and headers; http.server's default, HTTP/0.9, answers with neither

    def handle(self) -> None:
        try:
            super().handle()
        except (BrokenPipeError, ConnectionResetError):
            pass  # the client left; nothing to tell it

    def do_GET(self) -> None:  # noqa: N802 (the http.server name)
        self._answer("GET")

    def do_POST(self) -> None:  # noqa: N802
        self._answer("POST")

    def __getattr__(self, name: str):
        """``do_<METHOD>`` for every other method (HEAD, PUT, any word): a 405 from _answer, where http.server
        would answer 501."""
        if name.startswith("do_"):
            return lambda: self._answer(name.removeprefix("do_"))
        raise AttributeError(name)

    def _answer(self, method: str) -> None:
        url = urlparse(self.path)
        try:
            refused = self._foreign()
            if refused:
                self._json(HTTPStatus.FORBIDDEN, {"error": refused})
            elif url.path == "/api/sample":
                if method != "POST":
                    self._json(HTTPStatus.METHOD_NOT_ALLOWED, {"error": "sampling takes POST, from the page"}, "POST")
                elif not hmac.compare_digest(self.headers.get(TOKEN_HEADER, ""), self.token):
                    self._json(HTTPStatus.FORBIDDEN, {"error": "sampling takes the token of the page served here"})
                else:
                    query = {key: values[0] for key, values in parse_qs(url.query).items()}
                    self._json(HTTPStatus.OK, self.clips.sample(query))
            elif method != "GET":
                self._json(HTTPStatus.METHOD_NOT_ALLOWED, {"error": f"{url.path[:60]} takes GET"}, "GET")
            elif url.path == "/":
                page = (STATIC / "index.html").read_bytes()
                page = page.replace(TOKEN_SLOT, TOKEN_SLOT.replace(b'content=""', f'content="{self.token}"'.encode()))
                self._send(HTTPStatus.OK, page, "text/html; charset=utf-8")
            elif url.path.startswith("/static/"):
                self._static(url.path.removeprefix("/static/"))
            elif url.path.startswith("/api/clip/"):
                clip_id, _, fmt = url.path.removeprefix("/api/clip/").partition(".")
                name, data = self.clips.file(clip_id, fmt)
                self._send(HTTPStatus.OK, data, "application/octet-stream", {"Content-Disposition": attachment(name)})
            else:
                self._json(HTTPStatus.NOT_FOUND, {"error": f"nothing at {url.path[:60]}"})
        except Busy as error:
            self._json(HTTPStatus.TOO_MANY_REQUESTS, {"error": str(error)})
        except InputError as error:
            self._json(HTTPStatus.BAD_REQUEST, {"error": str(error)})

    def _foreign(self) -> str:
        """Why the request is not the page's own (a Host or Origin other than this server's), or ''."""
        port = self.server.server_address[1]
        hosts = {f"127.0.0.1:{port}", f"localhost:{port}"}
        if self.headers.get("Host", "") not in hosts:
            return f"this server answers only http://127.0.0.1:{port}/"
        origin = self.headers.get("Origin")
        if origin is not None and origin not in {f"http://{host}" for host in hosts}:
            return "this server answers only its own page"
        return ""

    def _static(self, name: str) -> None:
        target = shipped_files().get(name)
        if target is None:
            raise InputError(f"no file {name[:60]}")
        kind = "text/javascript" if target.suffix == ".js" else mimetypes.guess_type(target.name)[0]
        self._send(HTTPStatus.OK, target.read_bytes(), kind or "application/octet-stream")

    def _json(self, status: HTTPStatus, value: dict, allow: str | None = None) -> None:
        """Answer ``value`` as JSON; ``allow``: the methods a 405's resource takes."""
        headers = {"Allow": allow} if allow else None
        self._send(status, json.dumps(value).encode("utf-8"), "application/json", headers)

    def _send(self, status: HTTPStatus, body: bytes, kind: str, headers: dict | None = None) -> None:
        """Answer ``status`` with ``body`` (its headers only, to a HEAD request)."""
        self.send_response(status)
        for key, value in {"Content-Type": kind, "Content-Length": str(len(body)), **(headers or {})}.items():
            self.send_header(key, value)
        self.end_headers()
        if self.command != "HEAD":
            self.wfile.write(body)

    def log_message(self, format: str, *args) -> None:  # quiet: the CLI prints the URL only
        pass


def make_server(character: CharacterChoice, port: int = 0) -> ThreadingHTTPServer:
    """The page's server on 127.0.0.1:``port`` (0: a free one), not yet serving."""
    handler = type("Handler", (PageHandler,), {"clips": Clips(character), "token": secrets.token_urlsafe(24)})
    server = ThreadingHTTPServer(("127.0.0.1", port), handler)
    server.daemon_threads = True
    return server


def serve(character: CharacterChoice, port: int, open_browser: bool, log) -> None:
    """Serve the page until Ctrl-C; log its URL, open it in the browser unless told not to."""
    if character.is_file and suffix(character.rig) not in GLTF_CONTAINERS:
        raise InputError("gazeexport view shows glTF characters (.glb, .vrm, .gltf); export a USD character instead")
    check_character(character, log)  # a character that cannot be animated is refused now, not after Generate
    try:
        server = make_server(character, port)
    except OSError as error:
        raise InputError(f"cannot listen on 127.0.0.1:{port}: {error.strerror}") from None
    url = f"http://127.0.0.1:{server.server_address[1]}/"
    log(f"gazeexport view: {url} (Ctrl-C stops it)")
    if open_browser:
        import webbrowser

        threading.Thread(target=webbrowser.open, args=(url,), daemon=True).start()
    try:
        server.serve_forever()
    except KeyboardInterrupt:
        pass
    finally:
        server.server_close()
