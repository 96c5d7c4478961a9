"""A run's output folder: checked, created, and all or nothing."""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from pathlib import Path

from navexplain.planning.errors import NavexplainError, shortened

__all__ = ["RUN_FILES", "OutputError", "prepare_output_folder", "run_output_folder"]


class OutputError(NavexplainError):
    """An output folder cannot be used: not writable, or holds results and no --force."""


#: The files a run writes; an existing folder holding any of them needs ``--force``.
RUN_FILES = ("transcript.json", "trace.json", "narration.txt", "run.gif")


def prepare_output_folder(folder: str | Path, force: bool = False) -> Path:
    """Create ``folder`` (and parents) for a run's files, refusing to clobber earlier results.

    Raises:
        OutputError: when it is a file, cannot be created or written, or already holds a
            run's files and ``force`` is False.
    """
    path = Path(folder)
    if not str(folder).strip():
        raise OutputError("--out: the folder name is empty; give a folder such as --out run1")
    shown = shortened(str(path), 200)
    try:
        if path.exists() and not path.is_dir():
            raise OutputError(f"--out {shown}: is a file, not a folder")
        if not force and path.is_dir():
            existing = [name for name in RUN_FILES if (path / name).exists()]
            if existing:
                raise OutputError(f"--out {shown}: already holds {', '.join(existing)}; "
                                  "choose another folder or pass --force to overwrite")
        path.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise OutputError(f"--out {shown}: cannot create the folder: {error.strerror}") from None
    if not os.access(path, os.W_OK | os.X_OK):
        raise OutputError(f"--out {shown}: the folder is not writable")
    return path


@contextlib.contextmanager
def run_output_folder(folder: str | Path, force: bool = False) -> Iterator[Path]:
    """A run's folder, all or nothing: a run that fails or is interrupted leaves no file.

    The folder is checked and created as ``prepare_output_folder`` does. When the block
    raises (an error, Ctrl-C) after writing any of the run's files, every run file in the
    folder is removed, so it never holds a mix of two runs (with ``--force`` an earlier
    run's files go too: they were to be overwritten); the user's other files stay. Then
    the folders it created are removed, if empty.

    Raises:
        OutputError: when the folder cannot be used (see ``prepare_output_folder``).
    """
    path = Path(folder)
    try:
        created = [part for part in (path, *path.parents) if not part.exists()]
    except OSError:
        created = []  # prepare_output_folder reports it
    path = prepare_output_folder(folder, force)
    before = {name: _stamp(path / name) for name in RUN_FILES}
    try:
        yield path
    except BaseException:
        if any(_stamp(path / name) != before[name] for name in RUN_FILES):
            for name in RUN_FILES:  # an earlier run's too (--force): never a mix of two runs
                (path / name).unlink(missing_ok=True)
        raise
    finally:
        for part in created:  # innermost first
            if not part.is_dir() or any(part.iterdir()):
                break
            part.rmdir()


def _stamp(path: Path) -> tuple[int, int] | None:
    """``(inode, modification time in ns)`` of ``path``, None when there is no such file."""
    try:
        status = path.stat()
    except OSError:
        return None
    return status.st_ino, status.st_mtime_ns
