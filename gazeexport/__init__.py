"""gazeexport: personality-driven eye animation as engine-neutral glTF and USD assets.

Data flow (README, "What it does"; the layers in docs/architecture.md): GazeTrack --animate--> Curves
--writers--> files --validate--> report.
"""

__version__ = "0.1.0"
