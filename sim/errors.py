"""Every exception of the simulator, in one place.

All subclass ``NavexplainError`` (``navexplain.planning.errors``), so the command line
reports any of them as one line with exit code 2, and a caller catches them with one
class. The modules that raise them import them from here (``navexplain.sim.robot``'s
``ControlError`` is this module's).
"""

from __future__ import annotations

from navexplain.planning.errors import NavexplainError

__all__ = ["CalibrationFileError", "ControlError", "ModelFileError", "NavexplainError",
           "OutputError", "SettleError", "TrialError"]


class OutputError(NavexplainError):
    """An output folder or file cannot be used: not writable, full, or holds earlier results."""


class ControlError(NavexplainError, RuntimeError):
    """A controller did not converge within its time limit.

    With the shipped calibration this does not happen; disturbances scaled far up
    (``--noise-scale``) can cause it, so the command line reports it in one line.
    """


class ModelFileError(NavexplainError):
    """A model file is missing, not TOML, or not a valid transition model."""


class SettleError(NavexplainError, RuntimeError):
    """The robot could not settle into any cell (never resolved by a teleport).

    Disturbances scaled far up (``--noise-scale``) can cause it; the command line reports
    it in one line.
    """


class CalibrationFileError(NavexplainError):
    """A calibration file is missing, not TOML, or lacks a parameter."""


class TrialError(NavexplainError):
    """Trials cannot run as asked: a bad count or seed, or no start cell on the map."""
