"""A fuzz pass over the map parser and the session-file reader.

Hypothesis feeds them arbitrary text, arbitrary bytes, and mutations of the bundled files
(flipped bytes, inserted and deleted bytes, dropped, duplicated and swapped lines, a key
given twice, deep nesting, long numbers). Whatever comes, only ``MapError`` (maps) or
another ``NavexplainError`` (session files, which name the map's error too) may escape:
never KeyError, IndexError, ValueError, UnicodeError, RecursionError, OverflowError...
A map that parses must survive a format round trip; a session file that loads must play
to its end or fail with a ``NavexplainError``.

Seeded (``derandomize``), with bounded example counts, so the file runs in seconds.
"""

from __future__ import annotations

import io
import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from navexplain.assets import asset_path
from navexplain.explanation.dialogue.session_file import load_session_file, play
from navexplain.planning import MapError, NavexplainError, format_map, parse_map
from navexplain.planning.maps import read_map_bytes
from navexplain.sim.cli.terminal import turn_printer

FUZZ = settings(derandomize=True, max_examples=300, deadline=None,
                suppress_health_check=[HealthCheck.too_slow])

MAP_FILES = sorted(path.name for path in asset_path("maps").iterdir()
                   if path.name.endswith(".toml"))
SESSION_FILES = sorted(path.name for path in asset_path("sessions").iterdir()
                       if path.name.endswith(".json"))


def _lines_mutated(data: bytes, draw) -> bytes:
    lines = data.split(b"\n")
    index = draw(st.integers(0, len(lines) - 1))
    other = draw(st.integers(0, len(lines) - 1))
    operation = draw(st.sampled_from(["drop", "duplicate", "swap", "key twice"]))
    if operation == "drop":
        del lines[index]
    elif operation == "duplicate":
        lines.insert(other, lines[index])
    elif operation == "swap":
        lines[index], lines[other] = lines[other], lines[index]
    else:  # the first line holding a key, given again right after itself
        keyed = [number for number, line in enumerate(lines) if b"=" in line or b'":' in line]
        if keyed:
            lines.insert(keyed[0] + 1, lines[keyed[0]])
    return b"\n".join(lines)


def _bytes_mutated(data: bytes, draw) -> bytes:
    if not data:
        return draw(st.binary(max_size=8))
    index = draw(st.integers(0, len(data) - 1))
    operation = draw(st.sampled_from(["flip", "insert", "delete", "nest", "digits"]))
    if operation == "flip":
        flip = draw(st.integers(1, 255 if draw(st.booleans()) else 127))  # 127: ASCII stays
        return data[:index] + bytes([data[index] ^ flip]) + data[index + 1:]
    if operation == "insert":
        return data[:index] + draw(st.binary(min_size=1, max_size=8)) + data[index:]
    if operation == "delete":
        return data[:index] + data[index + draw(st.integers(1, 16)):]
    if operation == "nest":
        depth = draw(st.integers(1, 3000))
        return data[:index] + b"[" * depth + b"]" * draw(st.integers(0, depth)) + data[index:]
    return data[:index] + b"9" * draw(st.integers(1, 5000)) + data[index:]


@st.composite
def mutated(draw, folder: str, names: list[str]) -> bytes:
    """A bundled file with one to four random mutations."""
    data = asset_path(folder, draw(st.sampled_from(names))).read_bytes()
    for _ in range(draw(st.integers(1, 4))):
        mutate = draw(st.sampled_from([_lines_mutated, _bytes_mutated, _bytes_mutated]))
        data = mutate(data, draw)
    return data


_TEXT = st.text(st.characters(blacklist_categories=("Cs",)), max_size=300)
_SYMBOLS = st.sampled_from([".", ".", "x", "#", "S", "D", "L", "?", "SD", "é", ""])
_EXTRA = st.sampled_from(['name = "n"', "name = 5", "[regions]", "a = [0, 1]", "b = [99]",
                          "c = [-1]", "d = [1.5]", 'e = "x"', "[names]", '"0" = "hall"',
                          '"1" = "7"', '"x" = "y"', '"2" = ""', "layout = 1", "[layout]",
                          "regions = []", "f = [0, 0]", "'g h' = [2]", "names.3 = 'a'"])


@st.composite
def toml_like(draw) -> str:
    """Map-shaped text: a layout of random symbols (rows of random lengths, tabs, blank
    lines) and random extra lines, some right, some wrong."""
    rows = draw(st.lists(st.lists(_SYMBOLS, max_size=5).map(" ".join), max_size=4))
    quote = draw(st.sampled_from(['"""', "'''", '"']))
    separator = draw(st.sampled_from(["\n", "\r\n", "\n\n", "\t\n"]))
    layout = f"layout = {quote}\n" + separator.join(rows) + f"\n{quote}\n"
    extra = "\n".join(draw(st.lists(_EXTRA, max_size=5)))
    return draw(st.sampled_from([layout + extra, extra + "\n" + layout]))


def _parse_or_map_error(data: bytes) -> None:
    try:
        grid_map = read_map_bytes(data, "fuzz.toml")
    except MapError as error:
        event(f"map error: {' '.join(error.message.split()[:3])}")
        assert str(error).startswith("fuzz.toml")
        assert "\n" not in error.message or "\\n" in repr(error.message)
        return
    event("map parsed")
    assert parse_map(format_map(grid_map)) == grid_map


@FUZZ
@given(st.one_of(mutated("maps", MAP_FILES), st.binary(max_size=400)))
def test_the_map_parser_raises_only_map_errors_on_bytes(data):
    _parse_or_map_error(data)


@FUZZ
@given(st.one_of(_TEXT, toml_like()))
def test_the_map_parser_raises_only_map_errors_on_text(text):
    _parse_or_map_error(text.encode("utf-8"))


@pytest.fixture(scope="module")
def scratch():
    with tempfile.TemporaryDirectory() as folder:
        yield Path(folder)


def _load_and_play_or_navexplain_error(data: bytes, scratch: Path) -> None:
    path = scratch / "fuzz.json"
    path.write_bytes(data)
    try:
        session_file = load_session_file(path)
        terminal = io.TextIOWrapper(io.BytesIO(), encoding="utf-8")  # strict, as a terminal
        play(session_file, turn_printer(terminal))
        event("session played")
    except NavexplainError as error:
        event(f"session error: {str(error).removeprefix(str(path) + ': ').split(':')[0][:30]}")
        assert str(error).startswith(str(path)) or "fuzz.json" in str(error)


@settings(FUZZ, max_examples=200)
@given(data=st.one_of(mutated("sessions", SESSION_FILES), st.binary(max_size=200),
                      _TEXT.map(str.encode)))
def test_the_session_reader_raises_only_navexplain_errors(data, scratch):
    _load_and_play_or_navexplain_error(data, scratch)


_JSON_VALUES = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=12),
    lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=8), inner,
                                                               max_size=3),
    max_leaves=8)


_STEP = st.fixed_dictionaries({}, optional={
    "ask": _JSON_VALUES | st.just("What does the robot do in grid 7?"),
    "update": _JSON_VALUES | st.just({"objective": "safest"}) | st.just({"corpus": "landmark"}),
    "confirm": _JSON_VALUES | st.sampled_from(["yes", "no"]),
    "finish": _JSON_VALUES | st.just(True)})


@settings(FUZZ, max_examples=200)
@given(document=st.fixed_dictionaries(
    {"map": st.sampled_from(["paper", "office"]) | _JSON_VALUES,
     "steps": st.lists(_STEP | _JSON_VALUES, max_size=4) | _JSON_VALUES},
    optional={"seed": st.integers(-3, 2**70) | _JSON_VALUES,
              "preference": st.just({"locality": "region:atrium"}) | _JSON_VALUES}))
def test_session_documents_of_any_shape_raise_only_navexplain_errors(document, scratch):
    import json

    _load_and_play_or_navexplain_error(json.dumps(document).encode(), scratch)
