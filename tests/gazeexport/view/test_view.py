"""The audition page: its server's limits (always), and the page in a real browser (Chromium)."""

import json
import re
import socket
import subprocess
import urllib.error
import urllib.request
from pathlib import Path

import numpy as np
import pytest

from gazeexport.animation.animate import animate
from gazeexport.cli import main
from gazeexport.core.track import GazeTrack
from gazeexport.jobs import CharacterChoice
from gazeexport.view.server import MAX_VIEW_S
from helpers.avatars import angle_deg as angle_between
from helpers.tools import CLIENTS, REPO, chromium_available, require
from helpers.view_server import exchange, serving
from rigs import load_rig


@pytest.fixture(scope="module")
def server():
    with serving(CharacterChoice()) as running:
        yield running


def get(url: str, headers: dict | None = None, method: str = "GET") -> tuple[int, bytes]:
    try:
        request = urllib.request.Request(url, headers=headers or {}, method=method)
        with urllib.request.urlopen(request, timeout=60) as response:
            return response.status, response.read()
    except urllib.error.HTTPError as error:
        return error.code, error.read()


def page_token(url: str) -> str:
    """The per-run token the server wrote into the page it serves."""
    return re.search(r'name="gazeexport-token" content="([^"]+)"', get(url)[1].decode())[1]


def sample(url: str, query: str) -> tuple[int, bytes]:
    """POST /api/sample?``query`` as the page does, with its token."""
    return get(f"{url}api/sample?{query}", {"X-Gazeexport-Token": page_token(url)}, "POST")


def test_server_listens_on_loopback_only_and_bounds_requests(server):
    httpd, url = server
    assert httpd.server_address[0] == "127.0.0.1"
    for query, message in [
        ("ocean=HMLHL&duration=61", f"at most {MAX_VIEW_S:g} s"),
        ("ocean=HMLHL&duration=abc", "not a length of time"),
        ("ocean=XYZ", "must be five letters"),
        ("ocean=HMLHL&seed=-1", "not a whole number from 0 to"),
        ("ocean=HMLHL&model=../../etc", "model must be one of"),
    ]:
        status, body = sample(url, query)
        assert status == 400 and message in json.loads(body)["error"]
    for shipped in (
        "vendor/three/build/three.module.js",
        "vendor/three/build/three.core.js",
        "vendor/three/examples/jsm/loaders/GLTFLoader.js",
        "app.js",
        "vendor/three/LICENSE",
    ):
        assert get(f"{url}static/{shipped}")[0] == 200, shipped  # the page needs nothing from elsewhere
    assert get(f"{url}static/%2e%2e/server.py")[0] == 400
    assert get(f"{url}nothing")[0] == 404
    assert get(f"{url}api/clip/c999.glb")[0] == 400


def test_one_clip_is_sampled_at_a_time(server):
    httpd, url = server
    clips = httpd.RequestHandlerClass.clips
    with clips.busy:  # another request is sampling
        status, body = sample(url, "ocean=HMLHL&duration=2")
    assert status == 429 and "try again" in json.loads(body)["error"]


def test_downloads_are_the_bytes_sample_writes(server, tmp_path, monkeypatch):
    _, url = server
    status, body = sample(url, "ocean=H%3FL%3F%3F&seed=3&duration=4")
    result = json.loads(body)
    assert status == 200 and result["files"] == {f: f"HxLxx_s3.{f}" for f in ("glb", "usda", "vrma", "csv")}
    monkeypatch.chdir(tmp_path)
    assert main(["sample", "--ocean", "H?L??", "--seed", "3", "--duration", "4s", "--format", "glb,usda,vrma,csv"]) == 0
    for fmt, name in result["files"].items():
        assert get(f"{url}api/clip/{result['id']}.{fmt}") == (200, (tmp_path / name).read_bytes())


def test_the_pages_art_direction_is_samples(server, tmp_path, monkeypatch):
    """blink_rate, gaze_range and pupil_offset are sample's --blink-rate, --gaze-range and --pupil-offset: the
    downloads are the bytes sample writes with them; a bad value is the message sample would give."""
    _, url = server
    status, body = sample(url, "ocean=HMLHL&seed=2&duration=3&blink_rate=0.5x&gaze_range=0.6&pupil_offset=1.5")
    result = json.loads(body)
    assert status == 200
    monkeypatch.chdir(tmp_path)
    directed = ["--blink-rate", "0.5x", "--gaze-range", "0.6", "--pupil-offset", "1.5"]
    assert main(["sample", "--ocean", "HMLHL", "--seed", "2", "--duration", "3s", *directed, "--format", "glb"]) == 0
    assert get(f"{url}api/clip/{result['id']}.glb") == (200, (tmp_path / "HMLHL_s2.glb").read_bytes())
    _, plain = sample(url, "ocean=HMLHL&seed=2&duration=3&blink_rate=&gaze_range=1&pupil_offset=")
    assert get(f"{url}api/clip/{json.loads(plain)['id']}.glb")[1] != (tmp_path / "HMLHL_s2.glb").read_bytes()
    for query, said in (
        ("gaze_range=3", "--gaze-range is a factor from 0.1 to 1.5"),
        ("pupil_offset=wide", "pupil_offset 'wide' is not a number"),
        ("blink_rate=often", "is not a rate like 12"),
    ):
        status, body = sample(url, f"ocean=HMLHL&duration=2&{query}")
        assert status == 400 and said in json.loads(body)["error"], body


def test_the_server_answers_only_its_own_page(server):
    httpd, url = server
    port = httpd.server_address[1]
    assert get(url, {"Host": f"localhost:{port}"})[0] == 200
    for host in ("evil.example", f"evil.example:{port}", "127.0.0.1:1"):  # a DNS-rebinding page's request
        status, body = get(url, {"Host": host})
        assert status == 403 and f"only http://127.0.0.1:{port}/" in json.loads(body)["error"]
    token = {"X-Gazeexport-Token": page_token(url)}
    status, body = get(f"{url}api/sample?ocean=HMLHL&duration=1", {**token, "Origin": "http://evil.example"}, "POST")
    assert status == 403 and "its own page" in json.loads(body)["error"]
    status, body = get(f"{url}api/sample?ocean=HMLHL&duration=1", {**token, "Origin": url.rstrip("/")}, "POST")
    assert status == 200
    assert get(f"{url}api/sample?ocean=HMLHL&duration=1")[0] == 405  # a link or an <img> cannot sample
    status, body = get(f"{url}api/sample?ocean=HMLHL&duration=1", {"X-Gazeexport-Token": "guess"}, "POST")
    assert status == 403 and "token" in json.loads(body)["error"]
    assert get(f"{url}static/app.js", method="POST")[0] == 405


def test_a_download_name_cannot_add_a_header():
    from gazeexport.view.server import attachment

    value = attachment('héad"\r\nSet-Cookie: x=1.glb')
    assert "\r" not in value and "\n" not in value and value.isascii()
    assert value.startswith("attachment; filename=\"h_ad___Set-Cookie__x_1.glb\"; filename*=UTF-8''h%C3%A9ad%22%0D%0A")


@pytest.mark.parametrize(
    "line, status, allow",
    [
        ("GET /static/app.js\0 HTTP/1.1", 400, None),  # a NUL byte: not a name on disk
        ("GET /static/" + "a" * 5000 + " HTTP/1.1", 400, None),  # longer than a file name may be
        ("GET /static/" + "a/" * 3000 + " HTTP/1.1", 400, None),  # longer than a path may be
        ("GET /static/../server.py HTTP/1.1", 400, None),
        ("GET /static/./app.js HTTP/1.1", 400, None),  # only the shipped names, exactly
        ("HEAD / HTTP/1.1", 405, "GET"),
        ("BREW /static/app.js HTTP/1.1", 405, "GET"),
        ("PUT /api/sample HTTP/1.1", 405, "POST"),
        ("GET / HTTP/x.y", 400, None),  # a bad version: still answered with a status line
        ("GET /", 200, None),  # HTTP/0.9's form: answered as HTTP/1.0, with a status line
    ],
)
def test_a_hostile_request_line_gets_a_status_line_and_a_4xx(server, capfd, line, status, allow):
    httpd, _ = server
    port = httpd.server_address[1]
    answer = exchange(port, f"{line}\r\nHost: 127.0.0.1:{port}\r\n\r\n".encode())
    head, _, body = answer.partition(b"\r\n\r\n")
    assert head.startswith(f"HTTP/1.0 {status} ".encode()), answer[:200]
    if allow:
        assert f"\r\nAllow: {allow}\r\n".encode() in head + b"\r\n"
    if line.startswith("HEAD"):
        assert body == b""  # a HEAD answer has headers only
    assert "Traceback" not in capfd.readouterr().err


def test_a_client_that_leaves_mid_answer_ends_quietly(server, capfd):
    _, url = server
    port = int(url.rsplit(":", 1)[1].strip("/"))
    for _ in range(5):  # three.module.js is over a megabyte: the server is still writing when the client resets
        client = socket.create_connection(("127.0.0.1", port))
        client.sendall(
            f"GET /static/vendor/three/build/three.module.js HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\n\r\n".encode()
        )
        client.recv(1)
        client.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, b"\x01\x00\x00\x00\x00\x00\x00\x00")
        client.close()
    assert get(url)[0] == 200  # still serving
    assert "Traceback" not in capfd.readouterr().err


def drive_page(probe: str, url: str, plan: dict) -> dict:
    """What tests/clients/``probe`` reports after driving the page at ``url`` through ``plan`` in Chromium."""
    command = ["node", str(CLIENTS / probe), url, json.dumps(plan)]
    run = subprocess.run(command, capture_output=True, text=True, timeout=150, cwd=REPO)
    assert run.returncode == 0, run.stderr[-2000:]
    return json.loads(run.stdout)


def angle_deg(a, b) -> float:
    return float(np.degrees(2 * np.arccos(min(1.0, abs(float(np.dot(a, b)))))))


def test_the_page_plays_two_codes_as_the_server_sampled_them(server, tmp_path, monkeypatch):
    require(chromium_available(), "node, Debian's chromium and npm packages three + playwright-core")
    _, url = server
    times = [0.5, 1.0, 2.0, 3.5]
    plan = {
        "A": {"ocean": "HMLHL", "seed": "0", "duration": "5", "model": "events"},
        "B": {"ocean": "LHHLH", "seed": "1", "duration": "5", "model": "paper"},
        "times": times,
        "bad": {"ocean": "HMLHL", "seed": "0", "duration": "500", "model": "events"},
        "form": {"A": {"blink_rate": "0.5x", "gaze_range": "0.6"}},  # typed into A's controls
    }
    report = drive_page("view_probe.mjs", url, plan)
    assert report["errors"] == []
    assert report["results"]["A"]["code"] == "HMLHL" and report["results"]["B"]["code"] == "LHHLH"
    assert report["results"]["A"]["family"] == "event MDN" and report["results"]["B"]["family"] == "paper cGAN"
    assert "(paper cGAN), seed 1" in report["messages"]["B"]  # the page names the kind of network
    assert min(report["played"].values()) > 0.5  # both play on their own (the probe waits up to 20 s)
    rig = load_rig("reference")
    for name in ("A", "B"):
        track = GazeTrack(**report["results"][name]["track"])
        curves = animate(track, rig)  # what the clip should play: 60 fps, focus 1.5 m, filtered
        seen = report["rotations"][name]
        for time, rotations in zip(times, seen):
            frame = int(round(time * curves.fps))
            for eye in ("LeftEye", "RightEye"):
                assert angle_deg(rotations[eye], curves.rotations[eye][frame]) < 0.5
        assert max(angle_deg(seen[0]["LeftEye"], later["LeftEye"]) for later in seen[1:]) > 1.0  # the eyes move
    assert report["bad"]["error"] and f"at most {MAX_VIEW_S:g} s" in report["bad"]["text"]
    monkeypatch.chdir(tmp_path)
    directed = ["--blink-rate", "0.5x", "--gaze-range", "0.6", "--format", "glb"]
    assert main(["sample", "--ocean", "HMLHL", "--seed", "0", "--duration", "5s", *directed]) == 0
    played = get(f"{url}api/clip/{report['results']['A']['id']}.glb")
    assert played == (200, (tmp_path / "HMLHL_s0.glb").read_bytes())  # the controls reached the server as typed


def test_a_character_that_cannot_be_animated_is_refused_when_view_starts(tmp_path, capsys):
    from gazeexport.formats import glb

    no_eyes = tmp_path / "no_eyes.glb"
    no_eyes.write_bytes(glb.join(json.dumps({"asset": {"version": "2.0"}, "nodes": [{"name": "Head"}]}).encode(), b""))
    sample = ["sample", "--ocean", "HMLHL", "--duration", "1s", "--rig", str(no_eyes), "-o", str(tmp_path / "x.glb")]
    assert main(sample) == 2
    refusal = capsys.readouterr().err
    import sys

    view = [sys.executable, "-m", "gazeexport", "view", "--rig", str(no_eyes), "--no-browser"]
    done = subprocess.run(view, capture_output=True, text=True, timeout=60, cwd=tmp_path)  # nothing is served
    assert done.returncode == 2 and done.stderr == refusal and refusal.count("\n") == 1  # the line sample prints
    assert "gazeexport view:" not in done.stdout


PAGE_FAMILIES = ("readyplayerme", "vrm0", "vrm1", "draco", "meshopt", "arkit")
JOINT_FAMILIES = PAGE_FAMILIES[:-1]  # whose eyes turn by joints; the ARKit head's by its eyeLook* morph targets
LOOK_TARGETS = [f"eyeLook{d}{s}" for d in ("Up", "Down", "In", "Out") for s in ("Left", "Right")]
PAGE_TIMES = [0.5, 1.0, 2.0, 3.5]  # on key frames (60 fps), where the page's pose is the file's key


@pytest.fixture(scope="module")
def page_characters(avatar_files, tmp_path_factory) -> dict[str, Path]:
    """family -> a character file: the Blender-built Ready Player Me, VRM 0.x (facing -Z), VRM 1.0 and ARKit
    (no eye joints: eyeLook* morph targets turn its eyeballs) avatars, and the Ready Player Me avatar
    Draco-compressed by Blender and meshopt-compressed by gltfpack."""
    from helpers.avatars import draco_compressed, gltfpacked

    folder = tmp_path_factory.mktemp("page_characters")
    made = {family: avatar_files[family] for family in ("readyplayerme", "vrm0", "vrm1", "arkit")}
    made["draco"], made["meshopt"] = folder / "draco.glb", folder / "meshopt.glb"
    draco_compressed(avatar_files["readyplayerme"], made["draco"])
    gltfpacked(avatar_files["readyplayerme"], made["meshopt"])
    return made


def gaze_keys(data: bytes) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """The gaze animation (the last one) of a GLB's bytes: node name -> (keys,) x 4 rotations, and morph
    target name -> (keys,) weights."""
    from gazeexport.formats import glb
    from gazeexport.formats.accessors import AccessorReader

    json_text, blob, _ = glb.split(data)
    document = json.loads(json_text)
    reader = AccessorReader(document, [blob or b""])
    animation = document["animations"][-1]
    rotations, weights = {}, {}
    for channel in animation["channels"]:
        node = document["nodes"][channel["target"]["node"]]
        values = reader.read(animation["samplers"][channel["sampler"]]["output"]).astype(float)
        if channel["target"]["path"] == "rotation":
            rotations[node["name"]] = values
        elif channel["target"]["path"] == "weights":
            names = document["meshes"][node["mesh"]]["extras"]["targetNames"]
            weights.update(zip(names, np.reshape(values, (-1, len(names))).T))
    return rotations, weights


PAGE_PLAN = {
    "query": {"ocean": "HMLHL", "seed": "2", "duration": "4", "model": "events"},
    "times": PAGE_TIMES,
    "moveHead": [30, [0.05, 0.02, -0.03]],  # then the head turns 30 deg about up and moves 6 cm
    "toggleAt": 1.0,  # and "Eyes" is unticked and ticked again, paused there
}


@pytest.fixture(scope="module")
def page_report():
    """rig file (None: the reference head) -> (what view_character_probe.mjs reports after driving the page
    through PAGE_PLAN, the bytes of the clip the page loaded); each page is driven once per module."""
    done = {}

    def report(rig: Path | None) -> tuple[dict, bytes]:
        require(chromium_available(), "node, Debian's chromium and npm packages three + playwright-core")
        if rig not in done:
            with serving(CharacterChoice(rig=str(rig)) if rig else CharacterChoice()) as (_, url):
                seen = drive_page("view_character_probe.mjs", url, PAGE_PLAN)
                assert seen["errors"] == [] and seen["result"], seen["message"]
                status, data = get(f"{url}api/clip/{seen['result']['id']}.{seen['result']['play']}")
            assert status == 200
            done[rig] = seen, data
        return done[rig]

    return report


@pytest.mark.parametrize("family", PAGE_FAMILIES)
def test_the_page_frames_and_plays_each_familys_eyes(family, page_characters, page_report):
    report, data = page_report(page_characters[family])
    keys, weights = gaze_keys(data)
    frames = [int(round(time * 60)) for time in PAGE_TIMES]
    if family in JOINT_FAMILIES:
        assert len(keys) == 2  # both eyes turn, as the file says at each key
        for frame, seen in zip(frames, report["rotations"]):
            for name, rotations in keys.items():
                assert angle_deg(seen[name], rotations[frame]) < 0.5, (family, name, frame)
    else:  # no eye joint: the look targets' weights are the file's at each key, and they move
        assert not keys and set(LOOK_TARGETS) <= set(weights)
        for frame, seen in zip(frames, report["weights"]):
            for name in LOOK_TARGETS:
                assert abs(seen[name] - weights[name][frame]) < 1e-4, (family, name, frame)
        assert max(np.ptp([seen[name] for seen in report["weights"]]) for name in LOOK_TARGETS) > 0.05
    pixels = np.array(report["pixels"], float)
    changed = [int(np.sum(np.abs(later - pixels[0]) > 8)) for later in pixels[1:]]
    # the face fills the view, so the turning eyes change pixels (seen from behind, or as specks, they did not)
    assert min(changed) >= 20, (family, changed)


def eyeball_centres(family: str, avatar_files) -> tuple[np.ndarray, float, np.ndarray]:
    """(2, 3) rest world centres of the eyeballs, their radius and the character's forward, from the rig or
    the avatar builder's truth (Draco and meshopt: the Ready Player Me avatar they compress)."""
    if family == "reference":
        from rigs.reference_head import EYE_RADIUS

        rig = load_rig("reference")
        centres = np.array([rig.joint_position(eye) for eye in ("LeftEye", "RightEye")])
        return centres, EYE_RADIUS, np.array([0.0, 0.0, 1.0])  # the reference head faces +Z
    from helpers.avatars import truth_of

    truth = truth_of(avatar_files["readyplayerme" if family in ("draco", "meshopt") else family])
    centres = np.array([truth["eyes"][side]["centre"] for side in ("left", "right")])
    return centres, truth["eyes"]["left"]["radius"], np.array(truth["forward"])


def to_ndc(view: dict, points: np.ndarray) -> np.ndarray:
    """``points`` (n, 3, world) through the inset camera's matrices (column-major) to NDC (n, 3)."""
    matrix = np.reshape(view["projection"], (4, 4), order="F") @ np.reshape(view["view"], (4, 4), order="F")
    clip = np.c_[points, np.ones(len(points))] @ matrix.T
    return clip[:, :3] / clip[:, 3:]


@pytest.mark.parametrize("family", ("reference", *PAGE_FAMILIES))
def test_the_inset_shows_each_familys_eyes_close_up(family, page_report, request):
    rig = None if family == "reference" else request.getfixturevalue("page_characters")[family]
    report, _ = page_report(rig)
    inset = report["inset"]
    left, top, width, height = inset["rect"]
    assert inset["shown"] and 0 <= left and left + width <= 440 and 0 <= top and top + height <= 380  # in the canvas
    assert 0.2 <= width / 440 <= 0.35  # about a quarter of the panel
    centres, radius, forward = eyeball_centres(family, request.getfixturevalue("avatar_files") if rig else None)
    assert np.abs(np.array(inset["eyes"]) - centres).max() < 1e-3  # the page's eyes are the eyeballs' centres
    view = np.reshape(inset["view"], (4, 4), order="F")
    looking = -view[2, :3]  # the camera's -Z, in world axes
    assert angle_between(looking, -forward) < 5  # it looks at the face from the front
    assert np.dot(np.array(inset["position"]) - centres.mean(axis=0), forward) > 0
    ndc = to_ndc(inset, centres)
    assert np.all(np.abs(ndc) < 1), (family, ndc)  # both eyes in view, between near and far
    right, up = view[0, :3], view[1, :3]  # the camera's axes: each eyeball whole inside the inset too
    rims = np.concatenate([to_ndc(inset, centres + radius * d) for d in (right, -right, up, -up)])
    assert np.all(np.abs(rims[:, :2]) < 1), (family, rims)
    span = abs(ndc[0, 0] - ndc[1, 0]) / 2  # of the inset's width (NDC -1 to 1)
    assert span >= 0.3, (family, span)
    moved = report["movedInset"]  # the head turned 30 deg and moved: the inset follows it, not the world
    assert np.linalg.norm(np.array(moved["eyes"]) - inset["eyes"], axis=1).min() > 0.02
    assert np.abs(np.array(moved["ndc"]) - ndc).max() < 1e-3, (family, moved["ndc"], ndc)
    pixels = np.array(report["insetPixels"], float)
    assert pixels.shape == (len(PAGE_TIMES), width * height)
    changed = [int(np.sum(np.abs(later - pixels[0]) > 8)) for later in pixels[1:]]
    assert min(changed) >= 80, (family, changed)  # the eyes turn (and blink) at readable size


@pytest.mark.parametrize("family", ("reference", *PAGE_FAMILIES))
def test_the_eyes_checkbox_hides_and_shows_the_inset(family, page_report, request):
    rig = None if family == "reference" else request.getfixturevalue("page_characters")[family]
    report, _ = page_report(rig)
    toggle = report["toggle"]
    assert report["insetDisabledBeforeClip"] and toggle["enabled"]  # "Eyes" works once a clip shows
    main, inset = (np.array(toggle["redrawn"][drawn], float) for drawn in ("main", "inset"))
    width, height = report["inset"]["rect"][2:]
    border = np.ones((height + 4, width + 4), bool)  # the inset's rectangle and its 2 px border, row by row
    border[2:-2, 2:-2] = False
    assert np.all(inset[border.ravel()] == 255)  # a white frame round the close-up
    assert np.sum(np.abs(inset - main) > 8) > 0.5 * main.size  # the close-up is not the main view's corner
    states = toggle["states"]  # as the page opens, unticked by a click, ticked again by another
    assert [(state["checked"], state["shown"]) for state in states] == [(True, True), (False, False), (True, True)]
    for state, drawn in zip(states, (inset, main, inset)):  # unticked: the main view alone, frame and close-up gone
        assert np.abs(np.array(state["pixels"], float) - drawn).max() <= 2, family
