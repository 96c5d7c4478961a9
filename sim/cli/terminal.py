"""The dialogue's front end: terminal input, the transcript file, and the hand-off to execution.

``explanation.dialogue.Session`` is the dialogue itself and does no I/O. This module feeds
it replies (typed at a terminal, or one line at a time from a pipe), prints its messages,
writes ``transcript.json`` and, once the plan is final, executes it
(``navexplain.sim.execution.execute_plan``) into the same folder.

Output folders: ``--out DIR`` when given; by default a new folder
``navexplain-out/<command>-<UTC time>[-N]`` in the current directory, made exclusively, so
runs never overwrite each other. A folder is claimed by one run at a time, and one that
already holds a run's files is refused unless ``--force`` (``navexplain.sim.cli.folders``).
"""

from __future__ import annotations

import argparse
import contextlib
import re
import shutil
import textwrap
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import TextIO

from navexplain.explanation.dialogue.session import Session, Turn
from navexplain.planning import SlipKind
from navexplain.sim.cli.commands.plan import draw_route, plan_document
from navexplain.sim.cli.folders import run_output_folder
from navexplain.sim.cli.progress import StderrProgress
from navexplain.sim.output import atomic_write_json

__all__ = ["BACK", "HELP", "EndOfInput", "add_run_arguments", "finish_run", "help_text",
           "output_folder", "print_turn", "read_replies", "talk", "transcript_document",
           "turn_printer"]


class EndOfInput(Exception):
    """The replies ran out (end of input) before the plan was finalized."""


def add_run_arguments(parser: argparse.ArgumentParser) -> None:
    """``--out DIR --force --no-gif --no-execute``, shared by ``chat``, ``run`` and ``demo``."""
    parser.add_argument("--out", metavar="DIR",
                        help="the folder for transcript.json, trace.json, narration.txt and "
                             "run.gif (default: a new folder navexplain-out/<command>-<time>)")
    parser.add_argument("--force", action="store_true",
                        help="overwrite the files of an earlier run in --out")
    parser.add_argument("--no-gif", action="store_true",
                        help="execute the plan but render no run.gif (much faster)")
    parser.add_argument("--no-execute", action="store_true",
                        help="stop after the dialogue: write transcript.json only")


@contextlib.contextmanager
def output_folder(args: argparse.Namespace, command: str) -> Iterator[Path]:
    """The run's folder (``--out`` or a new default one), claimed before the dialogue.

    All or nothing (``navexplain.sim.cli.folders.run_output_folder``): a run that fails or
    is interrupted removes the files it wrote and the folders it created.

    Raises:
        OutputError: when the folder cannot be used or another run is writing into it.
    """
    with run_output_folder(args.out, args.force, command=command) as path:
        yield path


def read_replies(stream: TextIO, echo: TextIO | None) -> Iterator[str]:
    """Replies from ``stream``: ``input()`` at a terminal, else one line at a time.

    At a terminal ``readline`` gives the line editing and history people expect (arrow
    keys move in the line instead of typing escape codes).

    Bytes that are not UTF-8 read as U+FFFD (the dialogue then says it did not understand).

    Args:
        stream: standard input.
        echo: where to echo each reply read from a pipe (so the output reads as a
            dialogue); None to echo nothing.

    Raises:
        EndOfInput: at the end of the input.
    """
    interactive = stream.isatty()
    if interactive:
        import readline  # noqa: F401  # input() gets line editing and history
    if hasattr(stream, "reconfigure"):  # bytes that are not UTF-8 become U+FFFD, not a crash
        stream.reconfigure(errors="replace")
    while True:
        if interactive:
            try:
                yield input("> ")
            except EOFError:
                raise EndOfInput from None
            continue
        line = stream.readline()
        if not line:
            raise EndOfInput
        reply = line.rstrip("\r\n")
        if echo is not None:
            echo.write(f"> {reply}\n")
        yield reply


#: The indentation and list number ("  2. ") that a wrapped line continues under.
_LIST_ITEM = re.compile(r"\s*(\d+\.\s+)?")


def _wrap(text: str, width: int | None) -> str:
    """Each line of ``text`` wrapped to ``width``, continuing under its own text.

    A numbered item ("  2. The robot ...") continues under the item's text.
    """
    if width is None:
        return text
    lines = []
    for line in text.splitlines():
        indent = " " * len(_LIST_ITEM.match(line).group(0))
        lines += textwrap.wrap(line, width, subsequent_indent=indent) or [""]
    return "\n".join(lines)


#: The narrowest wrapping width: a terminal narrower than this (``COLUMNS=1``) gets lines
#: this long, which it folds itself, rather than one word per line.
MIN_WIDTH = 20


def _width(out: TextIO) -> int | None:
    """The terminal's width less one (at least ``MIN_WIDTH``) on a terminal; None (no wrap) else."""
    return max(MIN_WIDTH, shutil.get_terminal_size().columns - 1) if out.isatty() else None


def print_turn(session: Session, turn: Turn, out: TextIO) -> None:
    """Print a turn's system messages, a blank line between them, each new plan drawn.

    The plan is drawn with row and column rulers, since the answers name cells by id.

    On a terminal the lines are wrapped to its width.
    """
    width = _width(out)
    for message in turn.messages:
        out.write(_wrap(message.text, width) + "\n\n")
        if message.plan is not None:
            out.write(f"{draw_route(session.plans[message.plan], numbered=True)}\n\n")
    out.flush()


def turn_printer(out: TextIO) -> Callable[[Session, str | None, Turn], None]:
    """A ``play`` callback that prints each reply (``> reply``) and the turn as ``chat`` would."""
    def print_played_turn(session: Session, reply: str | None, turn: Turn) -> None:
        if reply is not None:
            out.write(f"> {reply}\n")
        print_turn(session, turn, out)
    return print_played_turn


#: Replies the terminal answers itself, at every prompt.
HELP, BACK = "help", "back"


def help_text(session: Session) -> str:
    """What can be typed at the current prompt, and the two words that work at every one."""
    prompt = session.prompt
    replies = prompt.valid_replies() if prompt is not None else ""
    return (f"At this prompt, {replies}. A unique beginning of a choice is enough ('safe' for "
            f"safest, 'land' for landmark). Type '{BACK}' to undo your last answer, or "
            f"'{HELP}' for this message. Ctrl-D or Ctrl-C leaves without finalizing.")


def talk(new_session: Callable[[], Session], replies: Iterator[str], out: TextIO) -> Session:
    """Run the dialogue until the plan is final, printing every turn; return the session.

    ``help`` prints what the prompt takes (``help_text``); ``back`` undoes the last
    accepted reply: the dialogue is deterministic, so a fresh session (``new_session()``)
    replays the replies before it, and its current prompt is shown again.

    Raises:
        EndOfInput: when ``replies`` end first.
    """
    session = new_session()
    print_turn(session, session.start(), out)
    accepted: list[str] = []
    while not session.is_finalized:
        reply = next(replies)
        word = " ".join(reply.split()).lower()
        if word == HELP:
            out.write(_wrap(help_text(session), _width(out)) + "\n\n")
            out.write(_wrap(session.prompt.render(), _width(out)) + "\n\n")
            continue
        if word == BACK:
            if not accepted:
                out.write("There is nothing to go back to.\n\n")
                continue
            accepted.pop()
            session = new_session()
            session.start()
            for earlier in accepted:
                session.reply(earlier)
            out.write(_wrap("Back to the previous question.\n\n" + session.prompt.render(),
                            _width(out)) + "\n\n")
            continue
        turn = session.reply(reply)
        if not turn.rejected:
            accepted.append(reply)
        print_turn(session, turn, out)
    return session


def transcript_document(session: Session, command: str, seed: int,
                        source: str | None = None) -> dict:
    """``transcript.json``: every message, every update with its conflict kind, every plan."""
    plans = session.plans
    return {
        "command": command,
        "source": source,
        "map": session.grid_map.name,
        "seed": seed,
        "finalized": session.is_finalized,
        "preference": session.preference.to_dict(),
        "plan": plan_document(session.plan),
        "messages": [{"role": message.role.value, "state": message.state.value,
                      "text": message.text,
                      **({} if message.plan is None else {"plan": message.plan})}
                     for message in session.messages],
        "updates": [{
            "from": record.conflict.current.to_dict(),
            "to": record.conflict.updated.to_dict(),
            "changed": list(record.conflict.changed),
            "conflict": record.conflict.kind.value,
            "confirmed": record.confirmed,
            "plan_conflicts": [{"kind": clash.kind.value, "message": clash.message,
                                "suggestions": [suggestion.reply
                                                for suggestion in clash.suggestions]}
                               for clash in record.plan_conflicts],
            "plan": record.plan_index,
            "message": record.message_index,
        } for record in session.updates],
        "plans": [plan_document(plan) for plan in plans],
    }


def finish_run(session: Session, folder: Path, args: argparse.Namespace, command: str,
               seed: int, out: TextIO, source: str | None = None) -> None:
    """Write ``transcript.json``, execute the final plan (unless ``--no-execute``), report."""
    atomic_write_json(folder / "transcript.json",
                      transcript_document(session, command, seed, source))
    files = [folder / "transcript.json"]
    out.flush()  # PyBullet writes to the same file descriptor when it loads
    if not args.no_execute:
        from navexplain.sim.execution import execute_plan  # PyBullet loads only when executing

        progress = StderrProgress(events="overwrite")  # the narration follows: steps once
        result = execute_plan(session.plan, session.preference, folder, seed,
                              gif=not args.no_gif, progress=progress)
        progress.finish()
        slipped = [step.outcome.slip is not SlipKind.INTENDED for step in result.steps]
        told = sum(slip and line is not None
                   for slip, line in zip(slipped, result.narration, strict=True))
        slips = f"{sum(slipped)} slipped"
        if told != sum(slipped):  # the locality leaves some out: say so, not a silent gap
            slips += f" ({told} of them in the part of the route you chose)"
        arrival = ("reached the destination" if result.reached_destination
                   else "did not reach the destination")
        narration = [line for line in result.narration if line is not None] or [
            "(nothing: your preference's locality selects none of the executed steps)"]
        report = (f"Execution (seed {seed}): {len(result.steps)} steps, {slips}; the "
                  f"robot {arrival} after {result.simulated_time:.1f} simulated seconds. "
                  "Narration:\n" + "\n".join(f"  {line}" for line in narration))
        out.write(_wrap(report, _width(out)) + "\n\n")
        files += [path for name, path in sorted(result.files.items())
                  if name != "transcript.json"]
    out.write(_wrap("Wrote " + ", ".join(str(path) for path in files), _width(out)) + "\n")
