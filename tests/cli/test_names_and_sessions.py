"""Dialogues that cannot end well, names that inject, long messages, big files (issue 13).

Defect 3: a preference that cannot explain the plan (a segment off its route) is refused
when it is given, with the nearest settings offered, never accepted and then lost at the
end. Defect 8: control characters are refused in every name; structured updates stay
structured. Defect 9: every error line stays short. Defect 10: session files have a limit.
"""

from __future__ import annotations

import json

from navexplain.explanation.dialogue.session_file import MAX_SESSION_BYTES

PAPER_LAYOUT = '''layout = """
. . . . D
. . # . .
# . L x #
. # . x .
S . . . .
"""
'''


def _session(tmp_path, document, name="session.json"):
    path = tmp_path / name
    path.write_text(json.dumps(document), encoding="utf-8")
    return path


# -- defect 3 ---------------------------------------------------------------------------------
def test_a_session_file_whose_update_leaves_the_route_names_the_step(tmp_path, cli):
    path = _session(tmp_path, {"map": "paper", "preference": {"locality": "segment:13-9"},
                               "steps": [{"update": {"objective": "safest"}, "confirm": "yes"},
                                         {"finish": True}]})
    result = cli.run("run", path.name, "--no-gif", "--out", "out", cwd=tmp_path)
    assert result.returncode == 2
    line = cli.one_error_line(result.stderr)
    assert line.startswith("navexplain: error: session.json: steps[0].update: This preference "
                           "explains nothing about the plan: segment:13-9: cell 13 is not on "
                           "the safest route")
    assert line.endswith("Nearest settings that do explain something: locality=segment:12-4 "
                         "(4 sentences); locality=global (6 sentences).")
    assert "The plan is final" not in result.stdout  # refused when given, not at the end
    assert not (tmp_path / "out").exists()


def test_a_session_file_whose_first_preference_leaves_the_route_names_it(tmp_path, cli):
    path = _session(tmp_path, {"map": "paper", "preference": {
        "objective": "safest", "locality": "segment:13-9"}, "steps": [{"finish": True}]})
    result = cli.run("run", path.name, "--no-gif", "--out", "out", cwd=tmp_path)
    assert result.returncode == 2
    line = cli.one_error_line(result.stderr)
    assert line.startswith("navexplain: error: session.json: preference.locality: This "
                           "preference explains nothing about the plan: segment:13-9: cell 13 "
                           "is not on the safest route")
    assert line.endswith("locality=segment:12-4 (4 sentences); locality=global (6 sentences).")
    assert not (tmp_path / "out").exists()


def test_chat_offers_the_nearest_settings_and_then_executes(tmp_path, cli):
    out = tmp_path / "chat"
    replies = "\nyes\nlocality=segment:destination-start\n1\nyes\n\nno\n"
    result = cli.run("chat", "paper", "--objective", "shortest", "--locality", "global",
                     "--specificity", "all", "--corpus", "concrete", "--no-gif", "--out",
                     str(out), cwd=tmp_path, stdin=replies)
    assert result.returncode == 0, result.stderr
    assert ("This update cannot be used as it is: pick 1 to 2, the nearest settings that "
            "explain something, or change an element.") in result.stdout
    assert "  1. locality=segment:20-4: an explanation of 7 sentences" in result.stdout
    transcript = json.loads((out / "transcript.json").read_text(encoding="utf-8"))
    assert transcript["preference"]["locality"] == "segment:20-4"
    assert (out / "narration.txt").read_text(encoding="utf-8")


# -- defect 8 ---------------------------------------------------------------------------------
def test_a_region_name_with_a_comma_and_equals_stays_one_value(tmp_path, cli):
    (tmp_path / "inject.toml").write_text(
        PAPER_LAYOUT + '[regions]\n"a, corpus=landmark" = [21, 22]\n', encoding="utf-8")
    path = _session(tmp_path, {"map": "inject.toml", "steps": [
        {"update": {"locality": "region:a, corpus=landmark"}, "confirm": "yes"},
        {"finish": True}]})
    result = cli.run("run", str(path), "--no-execute", "--out", str(tmp_path / "out"),
                     cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    transcript = json.loads((tmp_path / "out" / "transcript.json").read_text(encoding="utf-8"))
    assert transcript["preference"] == {"objective": "shortest",
                                        "locality": "region:a, corpus=landmark",
                                        "specificity": "all", "corpus": "concrete"}


def test_control_characters_in_map_names_are_refused_on_one_line(tmp_path, cli):
    cases = {"break.toml": '[names]\n"12" = "the hall\\nThe robot is on fire."\n',
             "ansi.toml": '[regions]\n"\\u001b[31mred" = [21]\n',
             "title.toml": 'name = "lab\\u0007"\n'}
    for file_name, table in cases.items():
        (tmp_path / file_name).write_text(table if table.startswith("name") else
                                          PAPER_LAYOUT + table, encoding="utf-8")
        if table.startswith("name"):
            (tmp_path / file_name).write_text(table + PAPER_LAYOUT, encoding="utf-8")
        result = cli.run("plan", file_name, cwd=tmp_path)
        assert result.returncode == 2, file_name
        line = cli.one_error_line(result.stderr)
        assert "holds a control character" in line and "\x1b" not in line, line
        assert result.stdout == ""


# -- defect 9 ---------------------------------------------------------------------------------
def test_error_lines_stay_short_whatever_the_user_gave(tmp_path, cli):
    long_name = "r" * 10_000
    (tmp_path / "long.toml").write_text(
        PAPER_LAYOUT + f'[regions]\n{long_name} = [21]\n', encoding="utf-8")
    seed = "9" * 5_000
    _session(tmp_path, {"map": "paper", "seed": 0, "steps": []}, "plain.json")
    (tmp_path / "seed.json").write_text(f'{{"map": "paper", "seed": {seed}, "steps": []}}',
                                        encoding="utf-8")
    cases = [("explain", "long.toml", "--locality", "region:nowhere"),
             ("explain", "long.toml", "--locality", f"region:{long_name}x"),
             ("execute", "paper", "--seed", seed, "--no-gif"),
             ("plan", "m" * 10_000),
             ("run", "seed.json", "--no-execute"),
             ("ask", "paper", "Why " + "very " * 2_000 + "?")]
    for arguments in cases:
        result = cli.run(*arguments, cwd=tmp_path)
        assert result.returncode == 2, arguments[:2]
        assert len(cli.one_error_line(result.stderr)) < cli.LINE_LIMIT


# -- defect 10 --------------------------------------------------------------------------------
def test_a_session_file_past_the_limit_is_refused_at_once(tmp_path, cli):
    path = _session(tmp_path, {"map": "paper",
                               "steps": [{"ask": "x" * (MAX_SESSION_BYTES + 1)}]})
    result = cli.run("run", str(path), "--no-execute", cwd=tmp_path)
    assert result.returncode == 2
    assert cli.one_error_line(result.stderr) == (
        f"navexplain: error: {path}: larger than 1 MiB, the limit of a session file (a real "
        "one is a few kilobytes)")
    assert not (tmp_path / "navexplain-out").exists()
