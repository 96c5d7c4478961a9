"""The exception hierarchy: one base class, one subclass per kind of user mistake."""

from __future__ import annotations

__all__ = [
    "ConvergenceError",
    "MapError",
    "NavexplainError",
    "PolicyError",
    "UnknownMapError",
    "UnreachableDestinationError",
    "shortened",
]


class NavexplainError(Exception):
    """Base class of every error navexplain raises for bad input."""


class MapError(NavexplainError):
    """A map file is malformed; the message names the file, line and column.

    Args:
        message: what is wrong and, where possible, how to fix it.
        source: the file (or ``"<string>"``) the map came from.
        line: 1-based line in ``source``, or None when unknown.
        column: 1-based column in ``source``, or None when unknown.
    """

    def __init__(
        self, message: str, source: str = "<string>", line: int | None = None,
        column: int | None = None,
    ) -> None:
        self.message = message
        self.source = source
        self.line = line
        self.column = column
        where = source
        if line is not None:
            where += f":{line}"
            if column is not None:
                where += f":{column}"
        super().__init__(f"{where}: {message}")


class UnknownMapError(NavexplainError):
    """A map was named that is neither a file nor a bundled map."""


class UnreachableDestinationError(NavexplainError):
    """The destination cannot be reached with probability 1 from the start."""


class ConvergenceError(NavexplainError):
    """The solver's sweeps stopped short of the fixed point; the message says what to try.

    Only on large maps (a direct solve finishes small ones) with slip models far from
    the paper's and large crowd weights, where the compiled sweeps cycle: raised rather
    than values whose error bound means nothing.
    """


class PolicyError(NavexplainError):
    """A policy given from outside does not fit the map (shape, action or blocked cell)."""


def shortened(text: str, limit: int = 60) -> str:
    """``text`` with its middle elided ("...") when longer than ``limit``, for messages.

    Example:
        >>> shortened("9" * 100, limit=20)
        '9999999999...9999999999'
    """
    if len(text) <= limit:
        return text
    half = limit // 2
    return f"{text[:half]}...{text[-half:]}"
