"""Atomic file writes (temporary file in the same folder, then a rename), and their errors."""

from __future__ import annotations

import errno
import json
import os
import tempfile
from pathlib import Path

from navexplain.planning.errors import shortened
from navexplain.sim.errors import OutputError

__all__ = ["OutputError", "atomic_write_bytes", "atomic_write_json", "atomic_write_text",
           "write_error"]


#: What the user can do about a failed write, by ``errno``.
_REMEDIES = {
    errno.ENOSPC: "the disk is full; free some space",
    errno.EFBIG: "the file is larger than allowed (a file-size limit such as ulimit -f, or "
                 "the file system's)",
    errno.EDQUOT: "the disk quota is exceeded",
    errno.EACCES: "permission denied",
    errno.EISDIR: "it is a folder; move it away",
    errno.EROFS: "the file system is read-only",
}


def write_error(path: str | Path, error: OSError) -> OutputError:
    """``cannot write PATH: why`` (one line, the path shortened), for a failed write."""
    why = _REMEDIES.get(error.errno, error.strerror or type(error).__name__)
    return OutputError(f"cannot write {shortened(str(path), 200)}: {why}")


def atomic_write_bytes(path: str | Path, data: bytes) -> None:
    """Write ``data`` to ``path`` via a temporary file in the same folder and a rename.

    Raises:
        OutputError: naming ``path`` (never the temporary file) when it cannot be written;
            the temporary file is removed and ``path`` is left as it was.
    """
    path = Path(path)
    try:
        handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.",
                                             suffix=".tmp")
    except OSError as error:
        raise write_error(path, error) from None
    try:
        with os.fdopen(handle, "wb") as stream:
            stream.write(data)
        os.chmod(temporary, 0o666 & ~_umask())  # mkstemp makes 0600; give the usual mode
        os.replace(temporary, path)
    except BaseException as error:
        Path(temporary).unlink(missing_ok=True)
        if isinstance(error, OSError):
            raise write_error(path, error) from None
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
