"""``navexplain chat``: driven through a pipe and through a pseudo-terminal."""

import json
import os
import pty
import select
import signal
import subprocess
import sys
import time

import pytest
from navexplain.sim.cli import main

from tests.cli.conftest import as_from_a_terminal

pytestmark = pytest.mark.skipif(sys.platform == "win32", reason="pseudo-terminals are POSIX")

NOT_FINALIZED = "nothing was finalized, executed or written\n"


def chat(stdin, *arguments, cwd=None):
    return subprocess.run([sys.executable, "-m", "navexplain", "chat", *arguments], input=stdin,
                          capture_output=True, text=True, timeout=60, cwd=cwd)


def test_a_whole_dialogue_through_a_pipe(tmp_path):
    replies = ["1",                    # shortest
               "3",                    # segment:landmark-destination
               "",                     # the default: all
               "concrete",
               "1",                    # the paper's question, from the list
               "",                     # no more questions
               "yes", "objective=safest", "yes",
               "done", "no"]
    completed = chat("\n".join(replies) + "\n", "paper", "--out", str(tmp_path),
                     "--no-execute")
    assert completed.returncode == 0, completed.stderr
    out = completed.stdout
    assert ("Explanation:\n"
            "  1. The robot moves east in grid 12.\n"
            "  2. The robot moves north in grid 13.\n"
            "  3. The robot moves east in grid 8.\n"
            "  4. The robot moves north in grid 9.\n"
            "  5. The robot stops in grid 4.\n") in out
    assert ("> 1\nThe robot moves east in grid 12, because it is part of the optimal robotic "
            "plan to achieve the shortest route, while taking a different action in grid 12 "
            "cannot guarantee the shortest route.") in out
    assert ("> objective=safest\nYou changed the objective from shortest to safest, which needs "
            "a new plan. Do you want to re-plan for the new objective? (yes/no)\n") in out
    assert out.endswith("The plan is final: the safest route, 20 -> 21 -> 22 -> 17 -> 12 -> 11 "
                        "-> 6 -> 1 -> 2 -> 3 -> 4. The robot will now execute it.\n\n"
                        f"Wrote {tmp_path / 'transcript.json'}\n")
    transcript = json.loads((tmp_path / "transcript.json").read_text())
    assert [message["text"] for message in transcript["messages"]
            if message["role"] == "user"] == replies
    assert [update["conflict"] for update in transcript["updates"]] == ["hard"]
    assert transcript["command"] == "chat"


def test_flags_fill_the_preference_and_skip_its_menus(tmp_path):
    completed = chat("no\n", "paper", "--objective", "safest", "--specificity", "critical",
                     "--corpus", "landmark", "--locality", "global", "--out", str(tmp_path),
                     "--no-execute")
    assert completed.returncode == 1  # "no" is not a question: no more questions; then EOF
    assert completed.stdout.startswith(
        "Hello. I plan the robot's route on the map 'paper' (5x5) from the start (grid 20) to "
        "the destination (grid 4) and explain it the way you prefer.\n\n"
        "Your preference: (safest, global, critical, landmark).\n\n")
    assert ("Explanation:\n"
            "  1. The robot moves along the corridor in the start.\n"
            "  2. The robot moves along the corridor in the landmark.\n"
            "  3. The robot stops in the destination.\n") in completed.stdout


def test_some_flags_leave_the_other_elements_to_the_menus(tmp_path):
    completed = chat("\n", "paper", "--objective", "safest", "--locality", "global",
                     "--corpus", "landmark", "--out", str(tmp_path), "--no-execute")
    assert "How much detail do you want?" in completed.stdout
    assert "What should the robot's route optimise?" not in completed.stdout


def test_end_of_input_finalizes_nothing(tmp_path):
    completed = chat("1\n", "paper", "--out", str(tmp_path / "run"), "--no-execute")
    assert completed.returncode == 1
    assert completed.stderr == ("navexplain: end of input before the plan was final; "
                                + NOT_FINALIZED)
    assert not (tmp_path / "run").exists()


def test_unknown_replies_are_asked_again(tmp_path):
    completed = chat("fastest\n", "paper", "--out", str(tmp_path), "--no-execute")
    assert ("> fastest\nSorry, I did not understand 'fastest'; reply with a number from 1 to 3 "
            "or one of: shortest, safest, balanced.\n\nWhat should the robot's route "
            "optimise?\n") in completed.stdout


def test_a_bad_flag_is_one_line_and_exit_2(tmp_path, capsys):
    assert main(["chat", "paper", "--locality", "region:highways", "--out", str(tmp_path)]) == 2
    assert capsys.readouterr().err.startswith("navexplain: error: --locality: unknown region "
                                              "'highways'; this map has no regions")


def test_a_chat_runs_the_execution(tmp_path):
    completed = chat("\n\n\n\n\nno\n", "paper", "--out", str(tmp_path), "--seed", "3",
                     "--no-gif")
    assert completed.returncode == 0, completed.stderr
    assert "Execution (seed 3): " in completed.stdout
    assert json.loads((tmp_path / "trace.json").read_text())["steps"][-1]["action"] == "stop"


# -- a pseudo-terminal: input() with prompts, Ctrl-D and Ctrl-C -----------------------------------
class Terminal:
    """``navexplain chat`` on a pseudo-terminal: read until a text appears, type replies."""

    def __init__(self, *arguments):
        self.pid, self.fd = pty.fork()
        if self.pid == 0:  # the child: the chat, with the pty as its terminal
            as_from_a_terminal()
            os.execv(sys.executable, [sys.executable, "-m", "navexplain", "chat", *arguments])
        self.seen = ""

    def expect(self, text, timeout=30.0):
        deadline = time.monotonic() + timeout
        while text not in self.seen:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                raise AssertionError(f"{text!r} did not appear; the screen:\n{self.seen}")
            ready, _, _ = select.select([self.fd], [], [], remaining)
            if ready:
                try:
                    chunk = os.read(self.fd, 4096)
                except OSError:  # the child closed the terminal
                    chunk = b""
                if not chunk:
                    raise AssertionError(f"{text!r} did not appear before the end:\n{self.seen}")
                self.seen += chunk.decode("utf-8", "replace").replace("\r\n", "\n")
        found = self.seen.index(text) + len(text)
        before, self.seen = self.seen[:found], self.seen[found:]
        return before

    def type(self, text):
        os.write(self.fd, text.encode())

    def exit_code(self):
        try:
            while os.read(self.fd, 4096):
                pass
        except OSError:
            pass
        _, status = os.waitpid(self.pid, 0)
        os.close(self.fd)
        return os.waitstatus_to_exitcode(status)


def test_a_dialogue_on_a_terminal(tmp_path):
    terminal = Terminal("paper", "--out", str(tmp_path), "--no-execute")
    screen = terminal.expect("\n> ")
    assert "What should the robot's route optimise?\n  1. shortest: the shortest route" in screen
    terminal.type("2\n")
    assert "Which part of the route do you want explained?" in terminal.expect("\n> ")
    terminal.type("\n")
    terminal.expect("\n> ")
    terminal.type("critical\n")
    terminal.expect("\n> ")
    terminal.type("landmark\n")
    screen = terminal.expect("\n> ")
    assert "  1. The robot moves along the corridor in the start.\n" in screen
    assert "legend: " in screen  # the route drawn on the map
    terminal.type("What does the robot do in grid 12?\n")
    assert "Another question?" in terminal.expect("\n> ")
    terminal.type("\n")
    assert "Would you like to update your preference? (yes/no)" in terminal.expect("\n> ")
    terminal.type("no\n")
    assert "The plan is final: the safest route" in terminal.expect("Wrote ")
    assert terminal.exit_code() == 0
    assert (tmp_path / "transcript.json").is_file()


def test_ctrl_d_on_a_terminal(tmp_path):
    terminal = Terminal("paper", "--out", str(tmp_path / "run"), "--no-execute")
    terminal.expect("\n> ")
    terminal.type("\x04")
    assert "end of input before the plan was final; " + NOT_FINALIZED in terminal.expect(
        "written\n")
    assert terminal.exit_code() == 1
    assert not (tmp_path / "run").exists()


def test_ctrl_c_on_a_terminal(tmp_path):
    terminal = Terminal("paper", "--out", str(tmp_path / "run"), "--no-execute")
    terminal.expect("\n> ")
    screen = ""
    # Ctrl-C sends SIGINT; one sent before input() waits may go unseen until a key is typed,
    # so send it until the chat reacts.
    for _ in range(20):
        os.kill(terminal.pid, signal.SIGINT)
        try:
            screen = terminal.expect("written\n", timeout=0.5)
            break
        except AssertionError:
            continue
    assert "interrupted; " + NOT_FINALIZED in screen
    assert terminal.exit_code() == 1


def test_a_negative_seed_is_a_usage_error():
    completed = chat("", "paper", "--seed", "-3")
    assert completed.returncode == 2
    assert completed.stderr == ("navexplain chat: error: argument --seed: expected a "
                                "non-negative integer, got '-3' (see navexplain chat --help)\n")


def _question_menu(out):
    """The entries of the first question menu printed."""
    menu = out.split("Do you have a question about the plan?")[1].split("\n\n")[0]
    return [line for line in menu.splitlines()[1:] if line.startswith("  ") and ". " in line]


@pytest.mark.parametrize("name", ["paper", "station", "hospital"])
def test_the_question_menu_has_at_most_eight_entries_and_is_not_reprinted(tmp_path, name):
    replies = ["", "", "", "", "How long will it take?", "3", "", "no"]
    completed = chat("\n".join(replies) + "\n", name, "--out", str(tmp_path), "--no-execute")
    assert completed.returncode == 0, completed.stderr
    entries = _question_menu(completed.stdout)
    assert 5 <= len(entries) <= 8
    assert entries[-1].strip().startswith(f"{len(entries)}. done")
    assert completed.stdout.count("Do you have a question about the plan?") == 1
    assert completed.stdout.count("Another question? Pick 1 to ") == 2  # referred to, not shown
    assert "> How long will it take?\nWithout slips the robot takes " in completed.stdout


def test_unique_prefixes_help_and_back(tmp_path):
    replies = ["safe",          # safest
               "help",          # what this prompt takes; the prompt again
               "back",          # undo "safe": the objective menu again
               "short",         # shortest
               "glob", "crit", "land", "", "no"]
    completed = chat("\n".join(replies) + "\n", "paper", "--out", str(tmp_path), "--no-execute")
    assert completed.returncode == 0, completed.stderr
    out = completed.stdout
    assert "> help\nAt this prompt, reply with a number from 1 to 3 or one of: global, " in out
    assert "Type 'back' to undo your last answer" in out
    assert ("> back\nBack to the previous question.\n\nWhat should the robot's route "
            "optimise?") in out
    assert "Your preference: (shortest, global, critical, landmark)." in out
    transcript = json.loads((tmp_path / "transcript.json").read_text())
    assert transcript["preference"] == {"objective": "shortest", "locality": "global",
                                        "specificity": "critical", "corpus": "landmark"}
    # an ambiguous beginning is not a choice: "s" is shortest or safest
    ambiguous = chat("s\n", "paper", "--out", str(tmp_path / "a"), "--no-execute")
    assert "Sorry, I did not understand 's'" in ambiguous.stdout


def test_back_at_the_first_prompt_says_so(tmp_path):
    completed = chat("back\n", "paper", "--out", str(tmp_path), "--no-execute")
    assert "> back\nThere is nothing to go back to.\n" in completed.stdout


def test_the_terminal_map_numbers_its_cells(tmp_path):
    completed = chat("\n\n\n\n\nno\n", "paper", "--out", str(tmp_path), "--no-execute")
    assert ("  cell id = the row's number + the column's\n"
            "      +0 +1 +2 +3 +4\n"
            "   0   .  .  .  .  D\n"
            "   5   .  .  #  >  ^\n"
            "  10   #  .  >  ^  #\n"
            "  15   .  #  ^  x  .\n"
            "  20   S  >  ^  .  .\n") in completed.stdout


def test_readline_edits_the_line_on_a_terminal(tmp_path):
    # "afest", five times the left arrow, "s": with line editing the reply is "safest";
    # without it the escape codes would be part of the reply and it would be refused.
    terminal = Terminal("paper", "--out", str(tmp_path), "--no-execute")
    terminal.expect("\n> ")
    terminal.type("afest" + "\x1b[D" * 5 + "s\n")
    screen = terminal.expect("\n> ")
    assert "Which part of the route do you want explained?" in screen
    assert "did not understand" not in screen
    for reply in ("global", "all", "concrete"):
        terminal.type(reply + "\n")
        screen = terminal.expect("\n> ")
    assert "I planned the safest route" in screen
    terminal.type("\x04")
    assert terminal.exit_code() == 1


def test_the_slip_count_says_how_many_slips_the_narration_tells(tmp_path):
    # segment:landmark-destination tells only the steps from grid 12 on; seed 1 slips
    # before the segment too, and the header says so instead of a silent disagreement.
    completed = chat("\n3\n\n\n\nno\n", "paper", "--out", str(tmp_path), "--seed", "1",
                     "--no-gif")
    assert completed.returncode == 0, completed.stderr
    steps = json.loads((tmp_path / "trace.json").read_text())["steps"]
    slips = [step for step in steps if step["slip"] != "intended"]
    told = [step for step in slips if step["cell"] in (12, 13, 8, 9, 4)]
    assert len(told) < len(slips)
    assert (f"{len(steps)} steps, {len(slips)} slipped ({len(told)} of them in the part of "
            "the route you chose)") in completed.stdout
    narration = (tmp_path / "narration.txt").read_text()
    assert narration.count("slipped") == len(told)
