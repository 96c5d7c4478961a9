"""A run's output folder: claimed by one run at a time, created, and all or nothing.

A run claims its folder with a lock file, ``.navexplain-run.lock``, that holds the owner's
process id and an exclusive ``flock`` for as long as the run lives. The check that the
folder holds no earlier results is made *after* the claim, so two runs can never both pass
it: the second is refused (even with ``--force``) while the first is alive. The kernel
drops the ``flock`` when its process dies, however it dies, so a lock file that is present
but not locked is the stale claim of a killed run; it is reported, and taken over.

Default folders (no ``--out``) are made with exclusive creation (``mkdir`` fails when the
name exists), with a suffix ``-2``, ``-3``, ... when runs start in the same second.
"""

from __future__ import annotations

import contextlib
import datetime
import fcntl
import os
import sys
from collections.abc import Iterator
from pathlib import Path

from navexplain.planning.errors import shortened
from navexplain.sim.output import OutputError

__all__ = ["LOCK_FILE", "RUN_FILES", "OutputError", "claim_default_folder",
           "prepare_output_folder", "run_output_folder"]

#: The files a run writes; an existing folder holding any of them needs ``--force``.
RUN_FILES = ("transcript.json", "trace.json", "narration.txt", "run.gif")

#: The claim of the run writing into a folder (removed when the run ends).
LOCK_FILE = ".navexplain-run.lock"

#: Where default folders go, under the current directory.
DEFAULT_PARENT = Path("navexplain-out")


def _label(path: Path, given: bool) -> str:
    """How messages name the folder: ``--out DIR`` when the user gave it, else its path."""
    shown = shortened(str(path), 200)
    return f"--out {shown}" if given else f"the output folder {shown}"


def prepare_output_folder(folder: str | Path, *, given: bool = True) -> Path:
    """Create ``folder`` (and parents) for a run's files and check it can be written.

    The check for earlier results is made under the run's claim (``run_output_folder``);
    ``given`` says whether the user gave the folder (``--out``), for the messages.

    Raises:
        OutputError: when it is a file, or cannot be created or written.
    """
    path = Path(folder)
    if not str(folder).strip():
        raise OutputError("--out: the folder name is empty; give a folder such as --out run1")
    label = _label(path, given)
    try:
        if path.exists() and not path.is_dir():
            raise OutputError(f"{label}: is a file, not a folder")
        path.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise OutputError(f"{label}: cannot create the folder: {error.strerror}") from None
    if not os.access(path, os.W_OK | os.X_OK):
        raise OutputError(f"{label}: the folder is not writable")
    return path


def claim_default_folder(command: str, now: datetime.datetime | None = None) -> Path:
    """A new folder ``navexplain-out/<command>-<YYYYmmdd-HHMMSS>[-N]`` (UTC), made exclusively.

    ``mkdir`` either creates the name or fails, so two runs starting in the same second get
    two folders (the second with ``-2``).

    Raises:
        OutputError: when ``navexplain-out`` cannot be created or written.
    """
    now = now or datetime.datetime.now(datetime.UTC)
    stem = f"{command}-{now:%Y%m%d-%H%M%S}"
    for number in range(1, 10_000):
        path = DEFAULT_PARENT / (stem if number == 1 else f"{stem}-{number}")
        try:
            DEFAULT_PARENT.mkdir(exist_ok=True)
            path.mkdir()
            return path
        except FileExistsError:
            if DEFAULT_PARENT.is_dir():
                continue
            raise OutputError(f"{DEFAULT_PARENT}: is a file, not a folder; remove it or give "
                              "--out DIR") from None
        except FileNotFoundError:  # another run removed its empty navexplain-out: again
            continue
        except OSError as error:
            raise OutputError(f"the output folder {shortened(str(path), 200)}: cannot create "
                              f"the folder: {error.strerror}; give --out DIR") from None
    raise OutputError(f"{DEFAULT_PARENT}: 10000 folders named {stem}-N already; give --out DIR")


class _Claim:
    """The lock file of a folder, held (``flock``) by this process for the run."""

    def __init__(self, folder: Path, label: str) -> None:
        self.path = folder / LOCK_FILE
        self.label = label
        self.descriptor = -1
        self.stale_owner = ""  # the process id in a stale claim taken over, if any

    def acquire(self) -> None:
        """Take the claim, or raise naming the live run that holds it."""
        while True:
            try:
                descriptor = os.open(self.path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
            except OSError as error:
                raise OutputError(f"{self.label}: cannot create {LOCK_FILE}: "
                                  f"{error.strerror}") from None
            try:
                fcntl.flock(descriptor, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                owner = _read_owner(descriptor)
                os.close(descriptor)
                raise OutputError(f"{self.label}: another navexplain run (process {owner}) is "
                                  "writing into it; wait for it to finish or choose another "
                                  "folder (--force does not override this)") from None
            if _same_file(descriptor, self.path):  # not unlinked by its last owner meanwhile
                break
            os.close(descriptor)
        self.stale_owner = _read_owner(descriptor) if os.fstat(descriptor).st_size else ""
        os.ftruncate(descriptor, 0)
        os.write(descriptor, f"{os.getpid()}\n".encode("ascii"))
        self.descriptor = descriptor

    def release(self) -> None:
        """Remove the lock file, then drop the lock (in that order: no one sees it unlocked)."""
        if self.descriptor < 0:
            return
        with contextlib.suppress(OSError):
            self.path.unlink()
        os.close(self.descriptor)
        self.descriptor = -1


def _read_owner(descriptor: int) -> str:
    """The process id written in a lock file ("unknown" when unreadable)."""
    try:
        text = os.pread(descriptor, 32, 0).decode("ascii", "replace").strip()
    except OSError:
        text = ""
    return text if text.isdigit() else "unknown"


def _same_file(descriptor: int, path: Path) -> bool:
    try:
        status = path.stat()
    except OSError:
        return False
    opened = os.fstat(descriptor)
    return (status.st_dev, status.st_ino) == (opened.st_dev, opened.st_ino)


def _check_run_files(path: Path, label: str, force: bool, stale_owner: str) -> None:
    """Refuse a folder holding a run's files without ``force``, or one where they are not files."""
    for name in RUN_FILES:
        target = path / name
        if target.is_symlink() or (target.exists() and not target.is_file()):
            raise OutputError(f"{label}: {shortened(str(target), 200)} is not a regular file "
                              "(a folder or a link); move it away, a run writes a file there")
    existing = [name for name in RUN_FILES if (path / name).exists()]
    if existing and not force:
        killed = (f" (left by a run, process {stale_owner}, that was killed before it "
                  "finished)" if stale_owner else "")
        raise OutputError(f"{label}: already holds {', '.join(existing)}{killed}; choose "
                          "another folder or pass --force to overwrite")


@contextlib.contextmanager
def run_output_folder(folder: str | Path | None, force: bool = False, *,
                      command: str = "run") -> Iterator[Path]:
    """A run's folder, claimed for this run alone and all or nothing.

    ``folder`` None makes a new default folder (``claim_default_folder(command)``). The
    folder is created (``prepare_output_folder``) and claimed (the module's lock file);
    then, under the claim, a folder holding a run's files is refused unless ``force``.
    When the block raises (an error, Ctrl-C, SIGTERM) after writing any of the run's
    files, every run file in the folder is removed, so it never holds a mix of two runs
    (with ``--force`` an earlier run's files go too: they were to be overwritten); the
    user's other files stay. Then the claim is released and the folders it created are
    removed, if empty.

    Raises:
        OutputError: when the folder cannot be used, or another live run has claimed it.
    """
    given = folder is not None
    path = Path(folder) if given else claim_default_folder(command)
    try:
        created = [part for part in (path, *path.parents) if not part.exists()]
    except OSError:
        created = []  # prepare_output_folder reports it
    if not given:
        created = [path, *([DEFAULT_PARENT] if _only_child(DEFAULT_PARENT, path) else [])]
    claim = _Claim(path, _label(path, given))
    try:
        path = prepare_output_folder(folder if given else path, given=given)
        claim.acquire()
        if claim.stale_owner:
            print(f"navexplain: note: {claim.label}: a run (process {claim.stale_owner}) was "
                  "killed while writing into it; its claim is taken over", file=sys.stderr)
        _check_run_files(path, claim.label, force, claim.stale_owner)
        before = {name: _stamp(path / name) for name in RUN_FILES}
        try:
            yield path
        except BaseException:
            if any(_stamp(path / name) != before[name] for name in RUN_FILES):
                for name in RUN_FILES:  # an earlier run's too (--force): never a mix of two
                    (path / name).unlink(missing_ok=True)
            raise
    finally:
        claim.release()
        for part in created:  # innermost first
            with contextlib.suppress(OSError):  # not empty, or removed by another run
                part.rmdir()


def _only_child(parent: Path, child: Path) -> bool:
    """Whether ``child`` is the only entry of ``parent`` (so this run created ``parent``)."""
    try:
        return [entry.name for entry in parent.iterdir()] == [child.name]
    except OSError:
        return False


def _stamp(path: Path) -> tuple[int, int] | None:
    """``(inode, modification time in ns)`` of ``path``, None when there is no such file."""
    try:
        status = path.stat()
    except OSError:
        return None
    return status.st_ino, status.st_mtime_ns
