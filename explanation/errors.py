"""Every exception of the explanation layer, the dialogue's included.

All subclass planning's ``NavexplainError``, so a caller catches a user's mistake with one
class.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable

from navexplain.planning.errors import NavexplainError, shortened

__all__ = ["NavexplainError", "PreferenceError", "QuestionError", "SessionError",
           "SessionFileError", "quoted", "shortened", "suggestion"]


class PreferenceError(NavexplainError):
    """A preference element is not one of the allowed values, or does not fit the map/route."""


class QuestionError(NavexplainError):
    """A question does not follow any template the system can answer."""


class SessionError(PreferenceError):
    """A reply was given to a dialogue session that is already finalized."""


class SessionFileError(NavexplainError):
    """A session file is unreadable or malformed; the message names the file and field."""


def suggestion(word: str, allowed: Iterable[str]) -> str:
    """A "; did you mean 'x'? (one of: ...)" hint for ``word`` among ``allowed``.

    Example:
        >>> suggestion("critcal", ["all", "critical"])
        "; did you mean 'critical'? (one of: all, critical)"
        >>> suggestion("zzz", ["all", "critical"])
        '; expected one of: all, critical'
    """
    allowed = list(allowed)
    if not allowed:
        return ""
    listed = ", ".join(allowed)
    close = difflib.get_close_matches(word, allowed, n=1, cutoff=0.6)
    if close:
        return f"; did you mean '{close[0]}'? (one of: {listed})"
    return f"; expected one of: {listed}"


def quoted(text: str, limit: int = 60) -> str:
    r"""``text`` quoted for a message, as ``repr`` does, its middle elided past ``limit``.

    Messages echo what the user wrote; this keeps them one short line whatever came
    (a pasted page, a newline, a control character).

    Example:
        >>> quoted("How are you?")
        "'How are you?'"
        >>> quoted("9" * 100, limit=20)
        "'9999999999...9999999999'"
        >>> quoted("a\nb")
        "'a\\nb'"
    """
    return repr(shortened(text, limit))

