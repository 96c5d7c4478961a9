"""kill -9 in the middle of a participant: every acknowledged answer, and the dialogue's
state (a conflict waiting for its yes or no), are there after the restart."""

from __future__ import annotations

import re
import signal
import sqlite3

from tests.study.conftest import arrive, hidden_fields, start_server, through_preference


def test_a_killed_server_loses_no_acknowledged_answer(tmp_path):
    db = tmp_path / "study.sqlite"
    server = start_server(db, "--no-gif")
    client, page = arrive(server.url, "survivor")
    page = through_preference(client, page)
    first_map = re.search(r'<img class="map" src="([^"]+)"', page.text).group(1)
    page = client.post("/study", data={**hidden_fields(page.text), "action": "ask",
                                       "question": "1"})
    assert page.status_code == 200 and "Q:" in page.text
    page = client.post("/study", data={**hidden_fields(page.text), "action": "update",
                                       "objective": "safest", "locality": "global",
                                       "specificity": "all", "corpus": "egocentric"})
    assert "which needs a new plan" in page.text
    stale = hidden_fields(page.text)
    server.kill(signal.SIGKILL)

    with sqlite3.connect(db) as connection:
        assert connection.execute("SELECT COUNT(*) FROM answers").fetchone()[0] == 4

    server = start_server(db, "--no-gif")
    try:
        cookies = client.cookies
        client = arrive(server.url, "survivor")[0]
        client.cookies = cookies
        page = client.get("/study")
        assert f'src="{first_map}"' in page.text  # the same map and plan ...
        assert "which needs a new plan" in page.text  # ... still waiting for yes or no
        assert "Q:" in page.text  # the question asked before the kill
        page = client.post("/study", data={**stale, "action": "confirm", "answer": "yes"})
        assert "the safest route" in page.text
        again = client.post("/study", data={**stale, "action": "confirm", "answer": "yes"})
        assert again.status_code == 409  # the pre-kill form, replayed
    finally:
        server.kill(signal.SIGTERM)
    with sqlite3.connect(db) as connection:
        assert connection.execute("SELECT COUNT(*) FROM answers").fetchone()[0] == 5
        assert connection.execute(
            "SELECT conflict, accepted FROM preferences WHERE source = 'update'").fetchall() == [
            ("hard", 1)]
        schema = connection.execute("SELECT value FROM meta WHERE key = 'schema_version'")
        assert schema.fetchone()[0] == "1"
        assert connection.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
