"""The scripts in examples/ run as the README says and make valid files."""

import subprocess
import sys

from conftest import REPO
from gazeexport.track import read_track_csv
from gazeexport.validate import validate_file


def test_procedural_track_and_api_export(tmp_path):
    for script, args in (("procedural_track.py", ["example.csv"]), ("export_api.py", ["example.csv", "example.glb"])):
        result = subprocess.run([sys.executable, str(REPO / "examples" / script), *args], cwd=tmp_path, capture_output=True, text=True)
        assert result.returncode == 0, result.stderr
    track = read_track_csv(tmp_path / "example.csv")
    assert track.duration > 19 and 2 <= track.blink.sum() / 7 <= 10  # blinks of ~7 frames every 2-5 s
    assert validate_file(tmp_path / "example.glb").count("error") == 0
