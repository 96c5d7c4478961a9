"""Bad input, as a new user would try it, through the real command line (subprocesses).

Every case must give exit code 2 (usage and input mistakes), exactly one line on stderr
that names what is wrong and where, no traceback, nothing on stdout, and leave no file
behind (no output folder, no temporary file, the user's files untouched).

The cases run in one module fixture, each in its own process forked from one interpreter
that imported the CLI (``tests/cli_forks.py``: a fresh interpreter costs 0.25 s a case);
a few are checked to say the same in a fresh ``python -m sim`` process. Each test then
checks one case's result.
"""

from __future__ import annotations

import json
import os
import random
import subprocess
import sys
from collections.abc import Mapping
from pathlib import Path
from types import MappingProxyType
from typing import NamedTuple

import pytest

ROOT = Path(__file__).resolve().parent.parent

TINY = 'layout = """\nS . x\n# L D\n"""\n'


def _layout(*rows: str, extra: str = "") -> str:
    return 'layout = """\n' + "\n".join(rows) + '\n"""\n' + extra


def _square(size: int, blocked_row: bool = False, ragged: bool = False) -> str:
    """A size x size corridor map, start top-left, destination bottom-right."""
    rows = [["."] * size for _ in range(size)]
    rows[0][0], rows[-1][-1] = "S", "D"
    if blocked_row:
        rows[-2] = ["#"] * size
    if ragged:
        rows[-1].pop(0)
    return _layout(*(" ".join(row) for row in rows))


class Case(NamedTuple):
    """A command line that must fail: its arguments, the words of its one-line message, the
    files it needs, and whether it prints the dialogue played before the mistake."""

    name: str
    argv: tuple[str, ...]
    words: tuple[str, ...]
    files: Mapping[str, str | bytes] = MappingProxyType({})
    plays: bool = False


_SESSION_OK = '"map": "paper", "steps": [{"finish": true}]'
_BINARY = random.Random(6).randbytes(2000).replace(b"\x00", b"") + b"\x00\xff"

MAP_CASES = [
    Case("empty-file", ("plan", "m.toml"), ("m.toml:1:1", "no 'layout' key"), {"m.toml": ""}),
    Case("not-toml", ("plan", "m.toml"), ("m.toml:1:", "not valid TOML"),
         {"m.toml": "garbage [[["}),
    Case("binary", ("plan", "m.toml"), ("m.toml:", "not a text file", "NUL"),
         {"m.toml": _BINARY}),
    Case("latin-1", ("plan", "m.toml"), ("m.toml:2:5", "not UTF-8 text (byte 0xe9)"),
         {"m.toml": 'layout = """\nS . \xe9 D\n"""\n'.encode("latin-1")}),
    Case("ragged", ("plan", "m.toml"), ("m.toml:3:4", "row 2 has 2 cells but row 1 has 3"),
         {"m.toml": _layout("S . x", "# L")}),
    Case("no-destination", ("plan", "m.toml"), ("m.toml:", "no destination 'D'"),
         {"m.toml": _layout("S . x", "# L L")}),
    Case("two-starts", ("plan", "m.toml"), ("m.toml:2:3", "a second start 'S'"),
         {"m.toml": _layout("S S D")}),
    Case("glued-cells", ("plan", "m.toml"), ("m.toml:2:1", "single symbols", "'SD.'"),
         {"m.toml": _layout("SD.")}),
    Case("unknown-symbol", ("plan", "m.toml"), ("m.toml:2:3", "unknown cell symbol '?'"),
         {"m.toml": _layout("S ? D")}),
    Case("layout-not-string", ("plan", "m.toml"), ("m.toml:1:10", "'layout' must be a string"),
         {"m.toml": "layout = 5\n"}),
    Case("unknown-key", ("plan", "m.toml"), ("m.toml:4:1", "unknown key 'layuot'",
                                             "did you mean 'layout'"),
         {"m.toml": _layout("S . D", extra="layuot = 1\n")}),
    Case("region-off-map", ("plan", "m.toml"), ("m.toml:5:8", "region 'foo'", "cell 99 is not "
                                                "on this 1x3 map"),
         {"m.toml": _layout("S . D", extra="[regions]\nfoo = [99]\n")}),
    Case("region-obstacle", ("plan", "m.toml"), ("m.toml:5:8", "cell 1", "is an obstacle"),
         {"m.toml": _layout("S # D", extra="[regions]\nfoo = [1]\n")}),
    Case("names-bad-key", ("plan", "m.toml"), ("m.toml:5:1", "keys are cell ids", "'abc'"),
         {"m.toml": _layout("S . D", extra='[names]\nabc = "x"\n')}),
    Case("nested-too-deep", ("plan", "m.toml"), ("m.toml:1:5", "nested too deeply"),
         {"m.toml": "a = " + "[" * 5000 + "]" * 5000 + "\n"}),
    Case("number-too-long", ("plan", "m.toml"), ("m.toml:5:6", "more than 4300 digits"),
         {"m.toml": _layout("S . D", extra=f"[regions]\na = [{'9' * 5000}]\n")}),
    Case("line-break-in-name", ("plan", "m.toml"), ("m.toml:5:", r"region 'a\nb'"),
         {"m.toml": _layout("S . D", extra='[regions]\n"a\\nb" = [9]\n')}),
    Case("folder", ("plan", "d"), ("d: is a folder, not a map file",), {"d/keep": ""}),
    Case("missing", ("plan", "papr"), ("no map file or bundled map named 'papr'",
                                       "did you mean 'paper'")),
    Case("name-too-long", ("plan", "a" * 5000), ("cannot read the file: File name too long",)),
    Case("unreachable", ("plan", "m.toml"), ("cannot be reached from the start",),
         {"m.toml": _layout("S # D")}),
    Case("big-unreachable", ("plan", "m.toml"), ("destination (cell 3999999) cannot be "
                                                 "reached",),
         {"m.toml": _square(2000, blocked_row=True)}),
    Case("big-ragged", ("plan", "m.toml"), ("m.toml:2001:3998", "row 2000 has 1999 cells"),
         {"m.toml": _square(2000, ragged=True)}),
]

PREFERENCE_CASES = [
    Case("locality-garbage", ("explain", "paper", "--locality", "garbage"),
         ("--locality: unknown locality 'garbage'", "global | segment:FROM-TO")),
    Case("segment-unknown-places", ("explain", "paper", "--locality", "segment:foo-bar"),
         ("--locality: unknown place 'foo'", "start")),
    Case("segment-reversed", ("explain", "paper", "--locality", "segment:4-20"),
         ("segment:4-20", "passes cell 20 before cell 4", "did you mean segment:20-4")),
    Case("segment-off-route", ("explain", "paper", "--locality", "segment:0-4"),
         ("cell 0 is not on the shortest route",)),
    Case("region-without-regions", ("explain", "paper", "--locality", "region:foo"),
         ("--locality: unknown region 'foo'", "this map has no regions")),
    Case("position-off-map", ("explain", "paper", "--locality", "position:999"),
         ("--locality: cell 999 is not on the map (cells 0 to 24)",)),
    Case("position-negative", ("explain", "paper", "--locality", "position:-1"),
         ("--locality: cell -1 is not on the map",)),
    Case("position-obstacle", ("explain", "paper", "--locality", "position:7"),
         ("cell 7 is an obstacle",)),
    Case("position-superscript", ("explain", "paper", "--locality", "position:\u00b2"),
         ("--locality: unknown place",)),
    Case("position-5000-digits", ("explain", "paper", "--locality", "position:" + "9" * 5000),
         ("--locality: cell 9999999999...9999999999 is not on the map",)),
    Case("objective-unknown", ("explain", "paper", "--objective", "fastest"),
         ("--objective: invalid choice: 'fastest'",)),
    Case("landmark-ambiguous", ("explain", "m.toml", "--locality", "segment:landmark-4"),
         ("this map has 2 landmarks; say which",), {"m.toml": _layout("S L . L D")}),
    Case("execute-negative-seed", ("execute", "paper", "--seed", "-1", "--no-gif"),
         ("--seed: expected a non-negative integer, got '-1'",)),
    Case("calibrate-negative-seed", ("calibrate", "--seed", "-5"),
         ("--seed: expected a non-negative integer, got '-5'",)),
    Case("calibrate-endless", ("calibrate", "--trials", "9" * 23),
         ("--trials must be at most 100,000",)),
]

QUESTION_CASES = [
    Case("question-empty", ("ask", "paper", ""), ("cannot answer ''", "e.g. 'Why")),
    Case("question-garbage", ("ask", "paper", "asdkjh qwe"),
         ("cannot answer 'asdkjh qwe': understood no question word", "e.g. 'Why")),
    Case("question-off-map", ("ask", "paper", "What does the robot do in grid 999?"),
         ("grid 999 is not on the map (cells 0 to 24)",)),
    Case("question-5000-digits", ("ask", "paper", f"What if grid {'9' * 5000} were blocked?"),
         ("is not on the map (cells 0 to 24)", "...")),
    Case("question-unknown-action", ("ask", "paper", "When does the robot move sideways?"),
         ("missing an action of the robot ('move sideways' is none)",)),
    Case("question-pasted-page", ("ask", "paper", "why " * 3000),
         ("cannot answer 'why why", "...")),
]


def _session(body: str) -> dict[str, str]:
    return {"s.json": "{" + body + "}"}


SESSION_CASES = [
    Case("session-not-json", ("run", "s.json"), ("s.json: not valid JSON", "line 1, column 1"),
         {"s.json": "hello"}),
    Case("session-empty", ("run", "s.json"), ("s.json: not valid JSON",), {"s.json": ""}),
    Case("session-not-utf8", ("run", "s.json"), ("s.json: not UTF-8 text",),
         {"s.json": b"\xff\xfe{"}),
    Case("session-list", ("run", "s.json"), ("s.json: expected a JSON object",),
         {"s.json": "[1, 2]"}),
    Case("session-missing-map", ("run", "s.json"), ("s.json: map: missing",),
         _session('"steps": []')),
    Case("session-missing-steps", ("run", "s.json"), ("s.json: steps: missing",),
         _session('"map": "paper"')),
    Case("session-unknown-key", ("run", "s.json"), ("s.json: unknown key 'sede'",
                                                    "did you mean 'seed'"),
         _session(_SESSION_OK + ', "sede": 3')),
    Case("session-duplicate-key", ("run", "s.json"), ("s.json: the key 'map' appears twice",),
         _session('"map": "paper", ' + _SESSION_OK)),
    Case("session-empty-steps", ("run", "s.json"), ("s.json: steps: the dialogue ends before "
                                                    "the plan is final",),
         _session('"map": "paper", "steps": []'), plays=True),
    Case("session-wrong-types", ("run", "s.json"), ("s.json: seed: expected a non-negative "
                                                    "integer, got a string",),
         _session(_SESSION_OK + ', "seed": "x"')),
    Case("session-steps-object", ("run", "s.json"), ("s.json: steps: expected a list",),
         _session('"map": "paper", "steps": {"finish": true}')),
    Case("session-bad-confirm", ("run", "s.json"), ("s.json: steps[0].confirm: expected "
                                                    '"yes" or "no", got "maybe"',),
         _session('"map": "paper", "steps": [{"update": {"locality": "global"}, '
                  '"confirm": "maybe"}, {"finish": true}]')),
    Case("session-confirm-missing", ("run", "s.json"), ("s.json: steps[0].confirm: missing",),
         _session('"map": "paper", "steps": [{"update": {"objective": "safest"}}]')),
    Case("session-bad-element", ("run", "s.json"), ("s.json: steps[0].update.objective: "
                                                    "unknown objective 'fast'",),
         _session('"map": "paper", "steps": [{"update": {"objective": "fast"}, '
                  '"confirm": "yes"}]')),
    Case("session-bad-question", ("run", "s.json"), ("s.json: steps[0].ask: cannot answer "
                                                     "'blah'",),
         _session('"map": "paper", "steps": [{"ask": "blah"}, {"finish": true}]'), plays=True),
    Case("session-missing-map-file", ("run", "s.json"), ("s.json: map: no map file or bundled "
                                                         "map named 'nowhere'",),
         _session('"map": "nowhere", "steps": [{"finish": true}]')),
    Case("session-empty-map", ("run", "s.json"), ("s.json: map: empty",),
         _session('"map": " ", "steps": [{"finish": true}]')),
    Case("session-unreachable-map", ("run", "s.json"), ("s.json: map: the destination",
                                                        "cannot be reached"),
         {**_session('"map": "m.toml", "steps": [{"finish": true}]'),
          "m.toml": _layout("S # D")}),
    Case("session-nested-too-deep", ("run", "s.json"), ("s.json: lists or objects nested too "
                                                        "deeply",),
         {"s.json": "[" * 100000 + "]" * 100000}),
    Case("session-lone-surrogate", ("run", "s.json"), ("s.json: a string holds an unpaired "
                                                       "surrogate escape ('\\ud800')",),
         _session('"map": "paper", "steps": [{"ask": "\\ud800 why"}, {"finish": true}]')),
    Case("session-missing", ("run", "nothing.json"), ("nothing.json: cannot read the file: No "
                                                      "such file or directory",)),
]

OUTPUT_CASES = [
    Case("out-is-a-file", ("execute", "paper", "--no-gif", "--out", "f"),
         ("--out f: is a file, not a folder",), {"f": "mine"}),
    Case("out-under-a-file", ("demo", "--no-gif", "--out", "f/run"),
         ("--out f/run: cannot create the folder: Not a directory",), {"f": "mine"}),
    Case("out-in-proc", ("execute", "paper", "--no-gif", "--out", "/proc/navexplain/run"),
         ("--out /proc/navexplain/run: cannot create the folder",)),
    Case("out-empty", ("execute", "paper", "--no-gif", "--out", ""),
         ("--out: the folder name is empty",)),
    Case("out-name-too-long", ("run", "s.json", "--out", "o" * 5000),
         ("cannot create the folder: File name too long",), _session(_SESSION_OK)),
    Case("out-holds-results", ("execute", "paper", "--no-gif", "--out", "d"),
         ("--out d: already holds trace.json", "pass --force"), {"d/trace.json": "mine"}),
    Case("out-holds-transcript", ("demo", "--no-execute", "--out", "d"),
         ("--out d: already holds transcript.json",), {"d/transcript.json": "mine"}),
    Case("chat-out-under-a-file", ("chat", "paper", "--out", "f/run"),
         ("--out f/run: cannot create the folder",), {"f": "mine"}),
]

CASES = MAP_CASES + PREFERENCE_CASES + QUESTION_CASES + SESSION_CASES + OUTPUT_CASES


class Outcome(NamedTuple):
    """What a case's process did, and the files of its folder before and after."""

    code: int
    stdout: str
    stderr: str
    before: dict[str, bytes]
    after: dict[str, bytes]


def _tree(folder: Path) -> dict[str, bytes]:
    return {str(path.relative_to(folder)): path.read_bytes() if path.is_file() else b"<dir>"
            for path in sorted(folder.rglob("*"))}


def _set_up(case: Case, folder: Path) -> dict[str, bytes]:
    """Write the case's files into its own folder; the folder's tree before the run."""
    folder.mkdir()
    for name, content in case.files.items():
        path = folder / name
        path.parent.mkdir(parents=True, exist_ok=True)
        if isinstance(content, bytes):
            path.write_bytes(content)
        else:
            path.write_text(content, encoding="utf-8")
    return _tree(folder)


def _fresh_process(case: Case, folder: Path) -> subprocess.CompletedProcess:
    """``python -m sim ARGS`` in a new interpreter, in the case's folder."""
    return subprocess.run([sys.executable, "-m", "navexplain", *case.argv], cwd=folder,
                          capture_output=True, text=True, errors="replace", timeout=120,
                          stdin=subprocess.DEVNULL, env={**os.environ, "PYTHONPATH": str(ROOT)})


@pytest.fixture(scope="module")
def outcomes(tmp_path_factory) -> dict[str, Outcome]:
    """Every case run once, each in its own process forked from one interpreter
    (``tests/cli_forks.py``)."""
    root = tmp_path_factory.mktemp("bad-input")
    before = {case.name: _set_up(case, root / case.name) for case in CASES}
    scratch = tmp_path_factory.mktemp("bad-input-outputs")
    commands = [{"argv": list(case.argv), "cwd": str(root / case.name)} for case in CASES]
    forks = Path(__file__).parent / "cli_forks.py"
    runner = subprocess.run([sys.executable, str(forks), str(scratch)], cwd=ROOT,
                            input=json.dumps(commands), capture_output=True, text=True,
                            timeout=300)
    assert runner.returncode == 0, runner.stderr
    results = json.loads(runner.stdout)
    return {case.name: Outcome(result["code"], result["stdout"], result["stderr"],
                               before[case.name], _tree(root / case.name))
            for case, result in zip(CASES, results, strict=True)}


@pytest.mark.parametrize("case", CASES, ids=[case.name for case in CASES])
def test_bad_input_is_one_line_exit_2_and_leaves_nothing(case, outcomes):
    result = outcomes[case.name]
    assert result.code == 2, result.stderr
    assert "Traceback" not in result.stderr
    assert result.stderr.count("\n") == 1 and result.stderr.endswith("\n"), result.stderr
    assert result.stderr.startswith("navexplain"), result.stderr
    assert len(result.stderr) < 600, result.stderr
    for word in case.words:
        assert word in result.stderr
    assert result.stdout.startswith("Hello.") if case.plays else result.stdout == ""
    assert result.after == result.before  # no output folder, no temporary file, files intact


@pytest.mark.parametrize("name", ["binary", "position-negative", "session-duplicate-key",
                                  "out-under-a-file"])
def test_a_fresh_interpreter_says_the_same(name, outcomes, tmp_path):
    case = next(case for case in CASES if case.name == name)
    before = _set_up(case, tmp_path / name)
    result = _fresh_process(case, tmp_path / name)
    assert (result.returncode, result.stdout, result.stderr) == (
        outcomes[name].code, outcomes[name].stdout, outcomes[name].stderr)
    assert _tree(tmp_path / name) == before


def test_a_huge_map_file_is_refused_before_reading(tmp_path):
    huge = tmp_path / "huge.toml"
    with huge.open("wb") as stream:  # sparse: 65 MB on paper, no disk used
        stream.truncate(65 * 2**20)
    result = subprocess.run([sys.executable, "-m", "navexplain", "plan", str(huge)],
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 2
    assert result.stderr == (f"navexplain: error: {huge}: the file is 65 MB; maps are limited "
                             "to 64 MB\n")


def test_chat_input_that_is_not_utf8_is_not_understood_rather_than_a_crash(tmp_path):
    result = subprocess.run([sys.executable, "-m", "navexplain", "chat", "paper", "--out",
                             str(tmp_path / "run")], input=b"\xff\xfe safest\n",
                            capture_output=True, timeout=60,
                            env={**os.environ, "PYTHONIOENCODING": "utf-8:strict"})
    assert result.returncode == 1
    assert result.stderr.decode() == ("navexplain: end of input before the plan was final; "
                                      "nothing was finalized, executed or written\n")
    assert "Sorry, I did not understand '\ufffd\ufffd safest'" in result.stdout.decode()
    assert not (tmp_path / "run").exists()


@pytest.mark.parametrize("command", ["plan", "run"])
def test_a_pipe_is_refused_not_read_for_ever(tmp_path, command):
    pipe = tmp_path / "pipe"
    os.mkfifo(pipe)
    result = subprocess.run([sys.executable, "-m", "navexplain", command, str(pipe)],
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 2
    assert result.stderr.startswith(f"navexplain: error: {pipe}: ")
    assert "not a regular file (a device or a pipe)" in result.stderr
    assert result.stderr.count("\n") == 1


def test_an_unreadable_map_file_is_one_line():
    result = subprocess.run([sys.executable, "-m", "navexplain", "plan", "/proc/self/mem"],
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 2
    assert result.stderr == ("navexplain: error: /proc/self/mem: cannot read the file: "
                             "Input/output error\n")


@pytest.mark.parametrize(("layout", "arguments", "expected"), [
    (("S . . . D",), ("explain", "--corpus", "egocentric"),
     "1. The robot sets off east from grid 0 to grid 4.\n2. The robot stops in grid 4.\n"),
    (("S", ".", "D"), ("plan",), "route: 0S 1S 2stop\n"),
    (("S . x . D",), ("explain", "--specificity", "critical", "--corpus", "landmark"),
     "1. The robot moves along the corridor in the start.\n"),
    (("S L . L D",), ("explain", "--locality", "segment:landmark 2-destination"),
     "1. The robot moves east in grid 3.\n2. The robot stops in grid 4.\n"),
    (("S . D # .",), ("ask", "What does the robot do in grid 4?"),
     "Grid 4 is cut off from the destination: the robot cannot reach the destination from "
     "there, so the plan has no action in it.\n"),
    (("S . D # .",), ("ask", "What does the robot do in grid 3?"),
     "Grid 3 is an obstacle: the robot never stands there.\n"),
], ids=["1xN", "Nx1", "no-landmark", "two-landmarks", "unreachable-free-cell", "blocked-cell"])
def test_odd_but_valid_maps_work(tmp_path, layout, arguments, expected):
    (tmp_path / "m.toml").write_text(_layout(*layout), encoding="utf-8")
    command, *flags = arguments
    result = subprocess.run([sys.executable, "-m", "navexplain", command, "m.toml", *flags],
                            cwd=tmp_path, capture_output=True, text=True, timeout=60,
                            env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert result.returncode == 0, result.stderr
    assert result.stderr == ""
    assert expected in result.stdout
