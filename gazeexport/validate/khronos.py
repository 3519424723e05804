"""Run the Khronos glTF-Validator (npm package ``gltf-validator``) with the machine's node.

The package is looked for in ``$GAZEEXPORT_NODE_MODULES``, in ``node_modules`` of the
current folder and of this source tree (a development checkout), and in npm's global root.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
from functools import cache
from pathlib import Path

from gazeexport.core.errors import InputError, OverLimit
from gazeexport.core.files import shown
from gazeexport.formats import uris
from gazeexport.formats.gltf_files import read_gltf

from .report import FileReport

SCRIPT = Path(__file__).with_name("khronos_validator.cjs")
_SEVERITY = {0: "error", 1: "warning", 2: "info", 3: "info"}


@cache
def node_modules() -> Path | None:
    """The first node_modules folder that holds gltf-validator, or None (looked up once per process)."""
    candidates = [
        os.environ.get("GAZEEXPORT_NODE_MODULES"),
        Path.cwd() / "node_modules",
        Path(__file__).parents[2] / "node_modules",
    ]
    npm = shutil.which("npm")
    if npm:
        result = subprocess.run([npm, "root", "-g"], capture_output=True, text=True, timeout=60)
        candidates.append(result.stdout.strip())
    for candidate in candidates:
        if candidate and (Path(candidate) / "gltf-validator" / "package.json").is_file():
            return Path(candidate)
    return None


def unavailable_reason() -> str | None:
    """Why the validator cannot run here, or None when it can."""
    if shutil.which("node") is None:
        return "node is not on the PATH"
    if node_modules() is None:
        return "the npm package gltf-validator is not installed (npm install gltf-validator)"
    return None


def _unsafe_links(path: Path) -> str | None:
    """Why the validator must not open the file or the files the glTF names (it reads any path it is given):
    the file is past our limits, a URI export would refuse, or one naming a pipe or device; None when they
    are safe."""
    try:
        document, _ = read_gltf(path)
    except OverLimit as error:
        return str(error)  # past the limits for the validator too: its time and memory grow with the file's claims
    except InputError:
        return None  # the validator reads no links of a file it cannot parse
    for key in ("buffers", "images"):
        items = document.get(key)
        for index, item in enumerate(items if isinstance(items, list) else []):
            uri = item.get("uri") if isinstance(item, dict) else None
            try:
                local = uris.local_path(path, uri, f"{key[:-1]} {index}") if uri is not None else None
            except InputError as error:
                return str(error)
            if local is not None and local.exists() and not local.is_file():
                return f"{key[:-1]} {index} names {shown(local)}, which is not a regular file"
    return None


def run(path: Path) -> dict:
    """The validator's JSON report ({"version", "issues": {..., "messages": [{"code", "severity", ...}]}});
    RuntimeError with its last line of stderr when it fails."""
    environment = dict(os.environ, NODE_PATH=str(node_modules()))
    result = subprocess.run(
        ["node", str(SCRIPT), str(path)], capture_output=True, text=True, env=environment, timeout=600
    )
    if result.returncode != 0:
        raise RuntimeError((result.stderr.strip().splitlines() or ["no message"])[-1])
    return json.loads(result.stdout)


def check(path: Path, report: FileReport) -> bool:
    """Add the validator's messages to the report; False (and a note) when it could not run."""
    reason = unavailable_reason() or _unsafe_links(path)
    if reason:
        report.add("info", "Khronos glTF-Validator", f"not run: {reason}")
        return False
    try:
        output = run(path)
        source = f"Khronos glTF-Validator {output['version']}"
        issues = output["issues"]
        summary = (
            f"{source}: {issues['numErrors']} errors, {issues['numWarnings']} warnings, {issues['numInfos']} infos, "
            f"{issues['numHints']} hints"
        )
        findings = [
            (
                _SEVERITY.get(message["severity"], "error"),
                f"{message['code']}: {message['message']}"
                + (f" at {message['pointer']}" if message.get("pointer") else ""),
            )
            for message in issues["messages"]
        ]
    except (RuntimeError, OSError, subprocess.TimeoutExpired, ValueError, LookupError, TypeError) as error:
        report.add("error", "Khronos glTF-Validator", f"failed to run: {' '.join(str(error).split())}")
        return True
    report.checkers.append(summary)
    for severity, text in findings:
        report.add(severity, source, " ".join(text.split()))
    return True
