"""Bundled data: maps, session files, the robot's URDF and a font."""

from importlib.resources import files

__all__ = ["asset_path"]


def asset_path(*parts: str):
    """Return a traversable path to a bundled asset, e.g. ``asset_path("maps", "paper.toml")``."""
    return files(__name__).joinpath(*parts)
