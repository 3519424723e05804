"""gazeexport: personality-driven eye animation as engine-neutral glTF and USD assets.

Data flow (README, "What it does"; the layers in docs/architecture.md): GazeTrack --animate--> Curves
--writers--> files --validate--> report. The Python API (gazeexport.api): sample, read_track, write.
"""

__version__ = "0.1.0"

API = ("sample", "read_track", "write")


def __getattr__(name: str):
    """gazeexport.sample, read_track and write (gazeexport.api), imported on first use, so the command line
    loads none of what they need before it runs a command."""
    if name in API:
        from gazeexport import api

        return getattr(api, name)
    raise AttributeError(f"module 'gazeexport' has no attribute {name!r}")
