"""The study's SQLite file: a versioned schema, WAL mode, one transaction per answer.

Every write goes through ``StudyDatabase.answer`` (one form the server acknowledged: the
answer row and its typed rows in one transaction, committed before the response is sent)
or ``page_shown``. The connection runs in WAL mode with ``synchronous = FULL``, so an
acknowledged answer survives the server being killed (``kill -9``) or the machine losing
power. SQL is only ever run with parameters.

Tables (schema version 1):

* ``meta``: ``schema_version``, ``protocol`` and ``protocol_digest``.
* ``participants``: the external id (``participant`` or ``PROLIFIC_PID``), the hash of
  their secret token, the randomisation seed and order, the completion code.
* ``pages``: every page shown (participant, step, time).
* ``answers``: every acknowledged form, numbered per participant (``seq``), with its
  step, action, fields as JSON and whether it completed the step.
* ``preferences``: every preference in force, initial or updated, with its conflict kind
  (``soft``, ``hard``, ``none``) and whether the participant confirmed it.
* ``questions``: every question asked, with the answer shown.
* ``replies``: the text replies given to each instance's dialogue ``Session``, in order
  (replayed to rebuild the session after a restart).
* ``ratings``: per instance and explanation type, the two Likert items and the choice.
* ``attention``: every attention-check answer and whether it was right.
* ``closing``: the overall choice and the closing items.
"""

from __future__ import annotations

import json
import sqlite3
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from navexplain.planning import NavexplainError

__all__ = ["SCHEMA_VERSION", "DatabaseError", "StudyDatabase"]

SCHEMA_VERSION = 1

_SCHEMA = """
CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE participants (
    id INTEGER PRIMARY KEY,
    external_id TEXT NOT NULL UNIQUE,
    id_source TEXT NOT NULL,
    parameters TEXT NOT NULL,
    token_hash TEXT NOT NULL UNIQUE,
    seed INTEGER NOT NULL,
    instance_order TEXT NOT NULL,
    personalized_first TEXT NOT NULL,
    completion_code TEXT NOT NULL,
    created_at REAL NOT NULL,
    completed_at REAL
);
CREATE TABLE pages (
    id INTEGER PRIMARY KEY,
    participant_id INTEGER NOT NULL REFERENCES participants(id),
    step TEXT NOT NULL,
    shown_at REAL NOT NULL
);
CREATE TABLE answers (
    participant_id INTEGER NOT NULL REFERENCES participants(id),
    seq INTEGER NOT NULL,
    step TEXT NOT NULL,
    action TEXT NOT NULL,
    fields TEXT NOT NULL,
    completes_step INTEGER NOT NULL,
    answered_at REAL NOT NULL,
    PRIMARY KEY (participant_id, seq)
);
CREATE TABLE preferences (
    id INTEGER PRIMARY KEY,
    participant_id INTEGER NOT NULL REFERENCES participants(id),
    instance TEXT,
    objective TEXT NOT NULL,
    locality TEXT NOT NULL,
    specificity TEXT NOT NULL,
    corpus TEXT NOT NULL,
    source TEXT NOT NULL,
    conflict TEXT,
    accepted INTEGER NOT NULL,
    at REAL NOT NULL
);
CREATE TABLE questions (
    id INTEGER PRIMARY KEY,
    participant_id INTEGER NOT NULL REFERENCES participants(id),
    instance TEXT NOT NULL,
    question TEXT NOT NULL,
    answer TEXT NOT NULL,
    asked_at REAL NOT NULL
);
CREATE TABLE replies (
    participant_id INTEGER NOT NULL REFERENCES participants(id),
    instance TEXT NOT NULL,
    number INTEGER NOT NULL,
    reply TEXT NOT NULL,
    PRIMARY KEY (participant_id, instance, number)
);
CREATE TABLE ratings (
    participant_id INTEGER NOT NULL REFERENCES participants(id),
    instance TEXT NOT NULL,
    map TEXT NOT NULL,
    explanation TEXT NOT NULL CHECK (explanation IN ('personalized', 'basic')),
    position TEXT NOT NULL CHECK (position IN ('A', 'B')),
    understanding INTEGER NOT NULL CHECK (understanding BETWEEN 1 AND 5),
    satisfaction INTEGER NOT NULL CHECK (satisfaction BETWEEN 1 AND 5),
    preferred INTEGER NOT NULL CHECK (preferred IN (0, 1)),
    objective TEXT NOT NULL,
    locality TEXT NOT NULL,
    specificity TEXT NOT NULL,
    corpus TEXT NOT NULL,
    rated_at REAL NOT NULL,
    PRIMARY KEY (participant_id, instance, explanation)
);
CREATE TABLE attention (
    participant_id INTEGER NOT NULL REFERENCES participants(id),
    check_id TEXT NOT NULL,
    answer TEXT NOT NULL,
    correct INTEGER NOT NULL,
    answered_at REAL NOT NULL,
    PRIMARY KEY (participant_id, check_id)
);
CREATE TABLE closing (
    participant_id INTEGER NOT NULL REFERENCES participants(id),
    item TEXT NOT NULL,
    answer TEXT NOT NULL,
    answered_at REAL NOT NULL,
    PRIMARY KEY (participant_id, item)
);
"""


class DatabaseError(NavexplainError):
    """The database file cannot be used: another schema version or another protocol."""


class StudyDatabase:
    """One study's SQLite file, shared by the server's threads (a lock serialises writes).

    Args:
        path: the file; created with the schema when missing.
        protocol: the protocol's name; a database made for another protocol is refused.
        digest: the protocol file's SHA-256, stored on creation (``digest_on_creation``
            is the one stored, for a warning when the file has changed since).

    Raises:
        DatabaseError: for a file of another schema version or protocol, or not SQLite.
    """

    def __init__(self, path: str | Path, protocol: str, digest: str = "") -> None:
        self.path = Path(path)
        self._lock = threading.RLock()
        self.digest_on_creation = digest
        try:
            self._connection = sqlite3.connect(self.path, check_same_thread=False,
                                               isolation_level=None, timeout=30)
            self._connection.execute("PRAGMA journal_mode = WAL")
            self._connection.execute("PRAGMA synchronous = FULL")
            self._connection.execute("PRAGMA foreign_keys = ON")
            self._check_schema(protocol, digest)
        except sqlite3.DatabaseError as error:
            raise DatabaseError(f"{self.path}: not a study database ({error})") from None

    def _check_schema(self, protocol: str, digest: str) -> None:
        tables = {row[0] for row in self._connection.execute(
            "SELECT name FROM sqlite_master WHERE type = 'table'")}
        if not tables:
            with self.transaction() as cursor:
                for statement in filter(str.strip, _SCHEMA.split(";")):
                    cursor.execute(statement)
                cursor.executemany("INSERT INTO meta VALUES (?, ?)", [
                    ("schema_version", str(SCHEMA_VERSION)), ("protocol", protocol),
                    ("protocol_digest", digest)])
            return
        meta = dict(self._connection.execute("SELECT key, value FROM meta")) if (
            "meta" in tables) else {}
        if meta.get("schema_version") != str(SCHEMA_VERSION):
            raise DatabaseError(f"{self.path}: schema version {meta.get('schema_version')}, "
                                f"this navexplain reads version {SCHEMA_VERSION}; use a new "
                                "--db file")
        self.digest_on_creation = meta.get("protocol_digest", "")
        if meta.get("protocol") != protocol:
            raise DatabaseError(f"{self.path} holds the protocol '{meta.get('protocol')}', not "
                                f"'{protocol}'; use a new --db file for this protocol")

    def close(self) -> None:
        """Close the connection."""
        with self._lock:
            self._connection.close()

    @contextmanager
    def transaction(self) -> Iterator[sqlite3.Cursor]:
        """One write transaction (``BEGIN IMMEDIATE`` ... ``COMMIT``; rolled back on error)."""
        with self._lock:
            cursor = self._connection.cursor()
            cursor.execute("BEGIN IMMEDIATE")
            try:
                yield cursor
            except BaseException:
                cursor.execute("ROLLBACK")
                raise
            cursor.execute("COMMIT")

    def rows(self, sql: str, parameters: tuple = ()) -> list[sqlite3.Row]:
        """The rows of a read-only query, as ``sqlite3.Row`` (by name and index)."""
        with self._lock:
            cursor = self._connection.cursor()
            cursor.row_factory = sqlite3.Row
            return cursor.execute(sql, parameters).fetchall()

    # -- participants -------------------------------------------------------------------------
    def participant_by_external_id(self, external_id: str) -> sqlite3.Row | None:
        """The participant row of an external id, or None."""
        found = self.rows("SELECT * FROM participants WHERE external_id = ?", (external_id,))
        return found[0] if found else None

    def participant_by_token_hash(self, token_hash: str) -> sqlite3.Row | None:
        """The participant row whose token hashes to ``token_hash``, or None."""
        found = self.rows("SELECT * FROM participants WHERE token_hash = ?", (token_hash,))
        return found[0] if found else None

    def add_participant(self, *, external_id: str, id_source: str, parameters: dict,
                        token_hash: str, seed: int, order: list[str],
                        personalized_first: dict[str, bool], completion_code: str) -> int:
        """Insert a participant; returns their row id."""
        with self.transaction() as cursor:
            cursor.execute(
                "INSERT INTO participants (external_id, id_source, parameters, token_hash, seed, "
                "instance_order, personalized_first, completion_code, created_at) "
                "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)",
                (external_id, id_source, json.dumps(parameters, sort_keys=True), token_hash,
                 seed, json.dumps(order), json.dumps(personalized_first), completion_code,
                 time.time()))
            return int(cursor.lastrowid)

    def page_shown(self, participant_id: int, step: str) -> None:
        """Record that a page was shown."""
        with self.transaction() as cursor:
            cursor.execute("INSERT INTO pages (participant_id, step, shown_at) VALUES (?, ?, ?)",
                           (participant_id, step, time.time()))

    def answer_count(self, participant_id: int) -> int:
        """How many answers the participant has given (the next answer's ``seq``)."""
        return int(self.rows("SELECT COUNT(*) FROM answers WHERE participant_id = ?",
                             (participant_id,))[0][0])

    def completed_steps(self, participant_id: int) -> set[str]:
        """The steps the participant has completed."""
        return {row[0] for row in self.rows(
            "SELECT step FROM answers WHERE participant_id = ? AND completes_step = 1",
            (participant_id,))}

    @contextmanager
    def answer(self, participant_id: int, seq: int, step: str, action: str, fields: dict,
               completes_step: bool) -> Iterator[sqlite3.Cursor]:
        """One acknowledged answer: its row, and the typed rows the caller adds, atomically.

        Raises:
            sqlite3.IntegrityError: when ``seq`` is taken (a concurrent replay of the form).
        """
        with self.transaction() as cursor:
            cursor.execute(
                "INSERT INTO answers (participant_id, seq, step, action, fields, completes_step, "
                "answered_at) VALUES (?, ?, ?, ?, ?, ?, ?)",
                (participant_id, seq, step, action, json.dumps(fields, sort_keys=True),
                 int(completes_step), time.time()))
            yield cursor

    def replies(self, participant_id: int, instance: str) -> list[str]:
        """The replies given to an instance's dialogue, in order."""
        return [row[0] for row in self.rows(
            "SELECT reply FROM replies WHERE participant_id = ? AND instance = ? ORDER BY number",
            (participant_id, instance))]


    def preference_before(self, participant_id: int, instance: str) -> dict[str, str] | None:
        """The preference in force when ``instance`` began: the last one accepted before it."""
        found = self.rows(
            "SELECT objective, locality, specificity, corpus FROM preferences "
            "WHERE participant_id = ? AND accepted = 1 AND instance IS NOT ? AND id < "
            "COALESCE((SELECT MIN(id) FROM preferences WHERE participant_id = ? AND "
            "instance = ?), 9223372036854775807) ORDER BY id DESC LIMIT 1",
            (participant_id, instance, participant_id, instance))
        return dict(found[0]) if found else None
