"""``navexplain run``: the bundled session files, malformed files, the output folder."""

import json
import subprocess
import sys
from pathlib import Path

import pytest
from navexplain.sim.cli import main

SESSIONS = Path(__file__).resolve().parents[2] / "assets" / "sessions"

#: Each bundled session file and the (conflict, answer) of its updates, in order.
EXPECTED_UPDATES = {
    "soft-yes": [("soft", True)],
    "soft-no": [("soft", False), ("soft", True)],
    "hard-yes": [("hard", True)],
    "hard-no": [("hard", False)],
    "none-yes": [("none", True)],
    "none-no": [("none", False), ("soft", True)],
    "paper-demo": [("soft", True), ("hard", False), ("hard", True)],
}


def run_session(path, out, *extra):
    return main(["run", str(path), "--out", str(out), "--no-execute", *extra])


@pytest.mark.parametrize("name", sorted(EXPECTED_UPDATES))
def test_bundled_session_files(name, tmp_path, capsys):
    assert run_session(SESSIONS / f"{name}.json", tmp_path) == 0
    transcript = json.loads((tmp_path / "transcript.json").read_text())
    assert [(update["conflict"], update["confirmed"]) for update in transcript["updates"]] == (
        EXPECTED_UPDATES[name])
    assert transcript["finalized"] is True
    assert transcript["messages"][-1]["text"].startswith("The plan is final:")
    assert capsys.readouterr().out.endswith(f"Wrote {tmp_path / 'transcript.json'}\n")


def test_the_soft_example_moves_from_highways_to_alleyways(tmp_path, capsys):
    run_session(SESSIONS / "soft-yes.json", tmp_path)
    (update,) = json.loads((tmp_path / "transcript.json").read_text())["updates"]
    assert (update["from"]["locality"], update["to"]["locality"]) == (
        "region:highways", "region:alleyways")
    out = capsys.readouterr().out
    assert ("You changed the locality from region:highways to region:alleyways; the objective is "
            "still the shortest route, so the plan stays the same. Do you want to view a "
            "different explanation of the same plan? (yes/no)\n\n> yes\nExplanation:\n"
            "  1. The robot moves north from grid 110 to grid 86.\n\n") in out


def test_the_paper_demo_transcript_holds_every_plan_and_reply(tmp_path, capsys):
    run_session(SESSIONS / "paper-demo.json", tmp_path)
    transcript = json.loads((tmp_path / "transcript.json").read_text())
    assert [plan["objective"] for plan in transcript["plans"]] == ["shortest", "safest"]
    assert [step["cell"] for step in transcript["plans"][0]["route"]] == [
        20, 21, 22, 17, 12, 13, 8, 9, 4]
    assert transcript["plan"]["expected_steps"] == pytest.approx(13.492, abs=1e-3)
    assert transcript["preference"] == {"objective": "safest", "locality": "global",
                                        "specificity": "all", "corpus": "concrete"}
    replies = [message["text"] for message in transcript["messages"]
               if message["role"] == "user"]
    assert replies == [
        "Why does the robot move east rather than take a different action in grid 12?",
        "done", "yes", "locality=global", "yes",
        "done", "yes", "objective=safest", "no",
        "objective=safest", "yes",
        "done", "no"]
    assert transcript["seed"] == 7 and transcript["map"] == "paper"


def test_a_run_executes_the_final_plan(tmp_path):
    completed = subprocess.run(
        [sys.executable, "-m", "navexplain", "run", str(SESSIONS / "hard-yes.json"), "--out",
         str(tmp_path), "--no-gif"], capture_output=True, text=True, timeout=120)
    assert completed.returncode == 0, completed.stderr
    assert {"transcript.json", "trace.json", "narration.txt"} <= {
        path.name for path in tmp_path.iterdir()}
    trace = json.loads((tmp_path / "trace.json").read_text())
    assert "Execution (seed 1): " in completed.stdout
    assert trace["steps"][-1]["action"] == "stop"


def test_an_earlier_run_is_not_overwritten_without_force(tmp_path, capsys):
    assert run_session(SESSIONS / "none-yes.json", tmp_path) == 0
    capsys.readouterr()
    assert run_session(SESSIONS / "none-yes.json", tmp_path) == 2
    assert capsys.readouterr().err == (
        f"navexplain: error: --out {tmp_path}: already holds transcript.json; choose another "
        "folder or pass --force to overwrite\n")
    assert run_session(SESSIONS / "none-yes.json", tmp_path, "--force") == 0


def test_the_default_folder_is_new_for_each_run(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["run", str(SESSIONS / "none-yes.json"), "--no-execute"]) == 0
    (folder,) = (tmp_path / "navexplain-out").iterdir()
    assert folder.name.startswith("run-") and (folder / "transcript.json").is_file()


def test_a_failed_run_leaves_no_folders_behind(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "session.json").write_text('{"map": "paper", "steps": []}')
    assert main(["run", "session.json", "--no-execute"]) == 2
    assert list(tmp_path.iterdir()) == [tmp_path / "session.json"]


# -- malformed files: one line naming the file and the field, exit code 2 -----------------------
STEPS_OK = '"steps": [{"finish": true}]'
MALFORMED = {
    "not-json": ("{ map: paper }", "not valid JSON: Expecting property name enclosed in double "
                                   "quotes (line 1, column 3)"),
    "a-list": ("[1, 2]", "expected a JSON object with 'map' and 'steps', got a list [1, 2]"),
    "no-steps": ('{"map": "paper"}', "steps: missing; a session file needs 'map' and 'steps'"),
    "unknown-top-key": ('{"map": "paper", "stpes": []}',
                        "unknown key 'stpes'; did you mean 'steps'? (one of: map, seed, "
                        "preference, steps)"),
    "map-not-string": ('{"map": 5, ' + STEPS_OK + "}",
                       "map: expected a bundled map's name or a map file's path, got a number 5"),
    "unknown-map": ('{"map": "papr", ' + STEPS_OK + "}",
                    "map: no map file or bundled map named 'papr'; did you mean 'paper'?"),
    "negative-seed": ('{"map": "paper", "seed": -1, ' + STEPS_OK + "}",
                      "seed: expected a non-negative integer, got -1"),
    "seed-string": ('{"map": "paper", "seed": "7", ' + STEPS_OK + "}",
                    'seed: expected a non-negative integer, got a string "7"'),
    "steps-object": ('{"map": "paper", "steps": {}}', "steps: expected a list of steps, got an "
                                                      "object {}"),
    "bad-preference": ('{"map": "paper", "preference": {"locality": "region:highways"}, '
                       + STEPS_OK + "}",
                       "preference.locality: unknown region 'highways'; this map has no regions"),
    "unknown-element": ('{"map": "paper", "preference": {"speed": "fast"}, ' + STEPS_OK + "}",
                        "preference: unknown key 'speed'; expected one of: objective, "
                        "locality, specificity, corpus"),
    "step-not-object": ('{"map": "paper", "steps": ["finish"]}',
                        "steps[0]: expected an object such as {\"ask\": ...}, {\"update\": ..., "
                        "\"confirm\": ...} or {\"finish\": true}, got a string \"finish\""),
    "unknown-step-key": ('{"map": "paper", "steps": [{"finish": true, "confrim": "yes"}]}',
                         "steps[0]: unknown key 'confrim'; did you mean 'confirm'? (one of: "
                         "ask, update, confirm, finish)"),
    "two-actions": ('{"map": "paper", "steps": [{"ask": "Why?", "finish": true}]}',
                    "steps[0]: expected exactly one of ask, update or finish, got ask and "
                    "finish"),
    "bad-objective": ('{"map": "paper", "steps": [{"finish": true}, {"finish": true}, '
                      '{"update": {"objective": "fastest"}, "confirm": "yes"}]}',
                      "steps[2].update.objective: unknown objective 'fastest'; did you mean "
                      "'shortest'?"),
    "no-confirm": ('{"map": "paper", "steps": [{"update": {"corpus": "landmark"}}]}',
                   'steps[0].confirm: missing; an update needs "confirm": "yes" or "no"'),
    "bad-confirm": ('{"map": "paper", "steps": [{"update": {}, "confirm": true}]}',
                    'steps[0].confirm: expected "yes" or "no", got true'),
    "confirm-on-ask": ('{"map": "paper", "steps": [{"ask": "Why?", "confirm": "yes"}]}',
                       "steps[0].confirm: only an update takes a confirm"),
    "finish-false": ('{"map": "paper", "steps": [{"finish": false}]}',
                     "steps[0].finish: expected true, got false"),
    "empty-question": ('{"map": "paper", "steps": [{"ask": " "}]}',
                       "steps[0].ask: the question is empty"),
    "question-not-understood": ('{"map": "paper", "steps": [{"ask": "How fast is it?"}]}',
                                "steps[0].ask: "),
    "no-finish": ('{"map": "paper", "steps": []}',
                  'steps: the dialogue ends before the plan is final; end it with '
                  '{"finish": true}'),
    "after-final": ('{"map": "paper", "steps": [{"finish": true}, {"ask": "Why?"}]}',
                    "steps[1]: the plan is already final here; remove the steps after the "
                    "last finish (or the update confirmed at no change)"),
    "ask-instead-of-revision": ('{"map": "paper", "steps": [{"update": {"corpus": "landmark"}, '
                                '"confirm": "no"}, {"ask": "What does the robot do in grid 12?"}'
                                "]}",
                                'steps[1].ask: a question must follow an explanation, but the '
                                'update before was answered "no", so a revised update (or '
                                "finish) must come here"),
    "same-after-not-finished": ('{"map": "paper", "steps": [{"update": {}, "confirm": "no"}, '
                                '{"update": {}, "confirm": "yes"}]}',
                                "steps[1].update: That is still your current preference"),
}


@pytest.mark.parametrize("name", sorted(MALFORMED))
def test_malformed_session_files(name, tmp_path, capsys):
    text, message = MALFORMED[name]
    path = tmp_path / "session.json"
    path.write_text(text)
    assert run_session(path, tmp_path / "out") == 2
    err = capsys.readouterr().err
    assert err.startswith(f"navexplain: error: {path}: {message}")
    assert err.count("\n") == 1
    assert not (tmp_path / "out").exists()  # nothing written, the folder removed again


def test_a_missing_file_and_a_binary_file(tmp_path, capsys):
    assert run_session(tmp_path / "nothing.json", tmp_path / "out") == 2
    assert capsys.readouterr().err == (f"navexplain: error: {tmp_path / 'nothing.json'}: cannot "
                                       "read the file: No such file or directory\n")
    (tmp_path / "binary.json").write_bytes(b"\xff\xfe{}")
    assert run_session(tmp_path / "binary.json", tmp_path / "out") == 2
    assert capsys.readouterr().err.endswith("binary.json: not UTF-8 text; a session file is "
                                            "JSON\n")


def test_a_map_path_is_read_beside_the_session_file(tmp_path, capsys):
    (tmp_path / "tiny.toml").write_text('layout = """\nS . D\n"""\n')
    (tmp_path / "session.json").write_text('{"map": "tiny.toml", "steps": [{"finish": true}]}')
    assert run_session(tmp_path / "session.json", tmp_path / "out") == 0
    assert "I planned the shortest route: 0 -> 1 -> 2" in capsys.readouterr().out


def test_a_malformed_file_through_the_console_script(tmp_path):
    path = tmp_path / "session.json"
    path.write_text('{"map": "paper", "steps": [{"update": {"objective": "fastest"}, '
                    '"confirm": "yes"}]}')
    completed = subprocess.run([sys.executable, "-m", "navexplain", "run", str(path)],
                               capture_output=True, text=True, timeout=60, cwd=tmp_path)
    assert completed.returncode == 2
    assert completed.stderr.startswith(f"navexplain: error: {path}: steps[0].update.objective: "
                                       "unknown objective 'fastest'")
    assert "Traceback" not in completed.stderr and completed.stdout == ""
    assert not (tmp_path / "navexplain-out").exists()
