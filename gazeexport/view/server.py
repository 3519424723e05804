"""``gazeexport view``: audition OCEAN codes on a local page before exporting them.

The server answers on 127.0.0.1 only. ``/`` is the page, ``/static/...`` the files shipped in
gazeexport/view/static (three.js r187 among them, with its license). ``/api/sample?ocean=HMLHL
&seed=0&duration=10&model=events`` samples a clip through the same library call as ``gazeexport
sample`` and answers JSON: its id, the condition, the track (time, x, y, pupil_mm, blink) and the
download names; ``/api/clip/<id>.<format>`` gives that clip's files, the same bytes ``gazeexport
sample --ocean CODE --seed N --duration Ds --format glb,usda,vrma,csv`` writes (for ``--rig``: the
character copy, its .vrma for a .vrm, and the track CSV). Requests are bounded: clips of at most
``MAX_VIEW_S`` seconds, one sampled at a time (another request meanwhile gets 429), the last
``KEPT_CLIPS`` kept; bad parameters get 400 and a one-line message the page shows.
"""

from __future__ import annotations

import json
import mimetypes
import threading
from collections import OrderedDict
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from importlib import resources
from pathlib import Path
from urllib.parse import parse_qs, urlparse

from gazeexport.core.errors import InputError
from gazeexport.core.parsing import parse_duration, parse_seed
from gazeexport.formats.suffixes import GLTF_CONTAINERS, suffix
from gazeexport.jobs import CharacterChoice, Motion, check_character, sample_files

MAX_VIEW_S = 60.0
KEPT_CLIPS = 8
MODELS = ("events", "paper")
DOWNLOADS = "glb,usda,vrma,csv"  # for a built-in rig; a character file: its copy (+ .vrma for a .vrm) and the CSV
STATIC = resources.files("gazeexport.view") / "static"


class Clips:
    """The sampled clips, newest last; one sampled at a time."""

    def __init__(self, character: CharacterChoice):
        self.character = character
        self.busy = threading.Lock()
        self.clips: OrderedDict[str, dict] = OrderedDict()
        self.count = 0

    def sample(self, query: dict[str, str]) -> dict:
        """A new clip from the query's ocean, seed, duration and model; InputError for bad ones."""
        code = query.get("ocean", "")
        seed = parse_seed(query.get("seed", "0"))
        duration = parse_duration(query.get("duration", "10"))
        if not 0 < duration <= MAX_VIEW_S:
            raise InputError(f"duration must be more than 0 s and at most {MAX_VIEW_S:g} s here, not {duration:g} s")
        model = query.get("model", "events")
        if model not in MODELS:
            raise InputError(f"model must be one of {', '.join(MODELS)}, not {model[:20]!r}")
        if not self.busy.acquire(blocking=False):
            raise Busy("one clip is being sampled; try again when it is done")
        try:  # the bookkeeping too: another request may start the moment the lock is free
            formats = "csv" if self.character.is_file else DOWNLOADS
            sampled, files = sample_files(code, duration, seed, model, False, self.character, Motion(), formats)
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
            "code": sampled.condition.code,
            "model": sampled.condition.model,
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


def make_server(character: CharacterChoice, port: int = 0) -> ThreadingHTTPServer:
    """The page's server on 127.0.0.1:``port`` (0: a free one), not yet serving."""
    clips = Clips(character)

    class Handler(BaseHTTPRequestHandler):
        clips = None  # set below: the server's clips, for tests

        def do_GET(self) -> None:  # noqa: N802 (the http.server name)
            url = urlparse(self.path)
            try:
                if url.path == "/":
                    self._send(HTTPStatus.OK, (STATIC / "index.html").read_bytes(), "text/html; charset=utf-8")
                elif url.path.startswith("/static/"):
                    self._static(url.path.removeprefix("/static/"))
                elif url.path == "/api/sample":
                    query = {key: values[0] for key, values in parse_qs(url.query).items()}
                    self._json(HTTPStatus.OK, clips.sample(query))
                elif url.path.startswith("/api/clip/"):
                    clip_id, _, fmt = url.path.removeprefix("/api/clip/").partition(".")
                    name, data = clips.file(clip_id, fmt)
                    disposition = {"Content-Disposition": f'attachment; filename="{name}"'}
                    self._send(HTTPStatus.OK, data, "application/octet-stream", disposition)
                else:
                    self._json(HTTPStatus.NOT_FOUND, {"error": f"nothing at {url.path[:60]}"})
            except Busy as error:
                self._json(HTTPStatus.TOO_MANY_REQUESTS, {"error": str(error)})
            except InputError as error:
                self._json(HTTPStatus.BAD_REQUEST, {"error": str(error)})

        def _static(self, name: str) -> None:
            root = Path(str(STATIC)).resolve()
            target = (root / name).resolve()
            if not target.is_relative_to(root) or not target.is_file():
                raise InputError(f"no file {name[:60]}")
            kind = "text/javascript" if target.suffix == ".js" else mimetypes.guess_type(target.name)[0]
            self._send(HTTPStatus.OK, target.read_bytes(), kind or "application/octet-stream")

        def _json(self, status: HTTPStatus, value: dict) -> None:
            self._send(status, json.dumps(value).encode("utf-8"), "application/json")

        def _send(self, status: HTTPStatus, body: bytes, kind: str, headers: dict | None = None) -> None:
            self.send_response(status)
            for key, value in {"Content-Type": kind, "Content-Length": str(len(body)), **(headers or {})}.items():
                self.send_header(key, value)
            self.end_headers()
            self.wfile.write(body)

        def log_message(self, format: str, *args) -> None:  # quiet: the CLI prints the URL only
            pass

    Handler.clips = clips
    server = ThreadingHTTPServer(("127.0.0.1", port), Handler)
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
