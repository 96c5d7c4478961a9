"""Writing results safely: output folders and atomic file writes (temporary file, rename)."""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

from planning.errors import NavexplainError

__all__ = ["OutputError", "atomic_write_bytes", "atomic_write_json", "atomic_write_text",
           "prepare_output_folder"]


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
    if path.exists() and not path.is_dir():
        raise OutputError(f"--out {path}: is a file, not a folder")
    if not force and path.is_dir():
        existing = [name for name in RUN_FILES if (path / name).exists()]
        if existing:
            raise OutputError(f"--out {path}: already holds {', '.join(existing)}; choose "
                              "another folder or pass --force to overwrite")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise OutputError(f"--out {path}: cannot create the folder: {error.strerror}") from None
    if not os.access(path, os.W_OK | os.X_OK):
        raise OutputError(f"--out {path}: the folder is not writable")
    return path


def atomic_write_bytes(path: str | Path, data: bytes) -> None:
    """Write ``data`` to ``path`` via a temporary file in the same folder and a rename."""
    path = Path(path)
    handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(handle, "wb") as stream:
            stream.write(data)
        os.chmod(temporary, 0o666 & ~_umask())  # mkstemp makes 0600; give the usual mode
        os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise


def _umask() -> int:
    """The process's file-creation mask (reading it means setting it, so set it back)."""
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write UTF-8 ``text`` to ``path`` atomically."""
    atomic_write_bytes(path, text.encode("utf-8"))


def atomic_write_json(path: str | Path, document: object) -> None:
    """Write ``document`` as indented JSON to ``path`` atomically."""
    atomic_write_text(path, json.dumps(document, indent=2, ensure_ascii=False) + "\n")
