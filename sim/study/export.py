"""``study export``: the database as one CSV row per participant, instance and explanation type.

Columns (``COLUMNS``):

* ``participant``: the external id; ``instance``, ``map``; ``explanation``:
  ``personalized`` or ``basic``;
* ``understanding``, ``satisfaction``: the 5-point Likert items (1-5);
* ``preferred``: 1 when this type was chosen as the more favourable for this instance;
* ``updates``: preference updates made on this instance: soft or hard updates the
  participant confirmed (a "none" conflict confirmed means "finished", not an update);
* ``overall_preferred``: ``personalized`` or ``basic``, the final choice ("" before it);
* ``attention_ok``: 1 when every attention check answered so far was answered right;
* ``objective, locality, specificity, corpus``: the preference in force when rated;
* ``position``: ``A`` or ``B``, where the type was shown; ``order``: the instance's place
  in the participant's order (from 1); ``completed``: 1 once the participant finished.

``table_one`` counts the initial preference choices per element and option, as the paper's
Table I does.
"""

from __future__ import annotations

import csv
import io
import json
import sqlite3
from pathlib import Path

from navexplain.explanation.preference import ELEMENTS
from navexplain.planning import NavexplainError

__all__ = ["COLUMNS", "export_csv_text", "export_rows", "table_one"]

COLUMNS = ("participant", "instance", "map", "explanation", "understanding", "satisfaction",
           "preferred", "updates", "overall_preferred", "attention_ok", *ELEMENTS,
           "position", "order", "completed")


def _connect(path: str | Path) -> sqlite3.Connection:
    """A read-only connection to a study database.

    Raises:
        NavexplainError: when the file is missing or is not a study database.
    """
    path = Path(path)
    if not path.is_file():
        raise NavexplainError(f"no database file '{path}'")
    connection = sqlite3.connect(f"{path.resolve().as_uri()}?mode=ro", uri=True)
    connection.row_factory = sqlite3.Row
    try:
        connection.execute("SELECT value FROM meta WHERE key = 'schema_version'").fetchone()
    except sqlite3.DatabaseError as error:
        connection.close()
        raise NavexplainError(f"{path} is not a study database ({error})") from None
    return connection


def export_rows(path: str | Path) -> list[dict]:
    """The export's rows, ordered by participant, then instance order, personalized first."""
    with _connect(path) as connection:
        participants = {row["id"]: row for row in connection.execute(
            "SELECT * FROM participants ORDER BY id")}
        updates = {(row[0], row[1]): row[2] for row in connection.execute(
            "SELECT participant_id, instance, COUNT(*) FROM preferences WHERE source = 'update' "
            "AND accepted = 1 AND conflict IN ('soft', 'hard') GROUP BY participant_id, instance")}
        overall = {row[0]: row[1] for row in connection.execute(
            "SELECT participant_id, answer FROM closing WHERE item = 'overall'")}
        attention = {row[0]: row[1] for row in connection.execute(
            "SELECT participant_id, MIN(correct) FROM attention GROUP BY participant_id")}
        ratings = connection.execute("SELECT * FROM ratings").fetchall()
    rows = []
    for rating in ratings:
        participant = participants[rating["participant_id"]]
        order = json.loads(participant["instance_order"])
        key = (rating["participant_id"], rating["instance"])
        rows.append({
            "participant": participant["external_id"], "instance": rating["instance"],
            "map": rating["map"], "explanation": rating["explanation"],
            "understanding": rating["understanding"], "satisfaction": rating["satisfaction"],
            "preferred": rating["preferred"], "updates": updates.get(key, 0),
            "overall_preferred": overall.get(rating["participant_id"], ""),
            "attention_ok": attention.get(rating["participant_id"], 1),
            **{name: rating[name] for name in ELEMENTS},
            "position": rating["position"], "order": order.index(rating["instance"]) + 1,
            "completed": int(participant["completed_at"] is not None),
            "_sort": (rating["participant_id"], order.index(rating["instance"]),
                      rating["explanation"] != "personalized"),
        })
    rows.sort(key=lambda row: row.pop("_sort"))
    return rows


def export_csv_text(path: str | Path) -> str:
    """The export as CSV text, with a header line."""
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=COLUMNS, lineterminator="\n")
    writer.writeheader()
    writer.writerows(export_rows(path))
    return buffer.getvalue()


def table_one(path: str | Path) -> dict[str, dict[str, int]]:
    """The initial preference choices: element -> option -> participants (Table I)."""
    with _connect(path) as connection:
        counts: dict[str, dict[str, int]] = {name: {} for name in ELEMENTS}
        for row in connection.execute(
                "SELECT objective, locality, specificity, corpus FROM preferences "
                "WHERE source = 'initial'"):
            for name in ELEMENTS:
                counts[name][row[name]] = counts[name].get(row[name], 0) + 1
    return {name: dict(sorted(values.items(), key=lambda item: (-item[1], item[0])))
            for name, values in counts.items()}
