"""Every bad input to the study server: a clear 4xx, and nothing stored."""

from __future__ import annotations

import html
import sqlite3

import httpx
from navexplain.sim.study.forms import MAX_BODY

from tests.study.conftest import arrive, hidden_fields, through_preference

RATINGS = {"understanding_A": "4", "satisfaction_A": "5", "understanding_B": "3",
           "satisfaction_B": "2", "preferred": "A"}


def stored(server) -> tuple[int, int]:
    with sqlite3.connect(server.db) as connection:
        return (connection.execute("SELECT COUNT(*) FROM answers").fetchone()[0],
                connection.execute("SELECT COUNT(*) FROM ratings").fetchone()[0])


def refused(response: httpx.Response, status: int, words: str) -> None:
    assert response.status_code == status, response.text[:300]
    assert words in html.unescape(response.text)


def test_the_server_listens_on_localhost_by_default(server):
    assert "http://127.0.0.1:" in server.banner
    assert server.url.startswith("http://127.0.0.1:")


def test_bad_answers_are_refused_and_nothing_is_stored(server):
    client, page = arrive(server.url, "careful")
    page = through_preference(client, page)
    form = {**hidden_fields(page.text), "action": "rate"}
    before = stored(server)
    refused(client.post("/study", data={**form, **RATINGS, "understanding_A": "7"}), 422,
            "choose a value from 1 to 5")
    refused(client.post("/study", data={**form, **RATINGS, "satisfaction_B": "-1"}), 422,
            "from 1 to 5")
    refused(client.post("/study", data={**form, **RATINGS, "preferred": "C"}), 422,
            "Choose explanation A or B")
    missing = {key: value for key, value in RATINGS.items() if key != "preferred"}
    refused(client.post("/study", data={**form, **missing}), 400, "preferred is missing")
    refused(client.post("/study", data={**form, **RATINGS, "admin": "1"}), 400,
            "Unexpected field 'admin'")
    refused(client.post("/study", content=httpx.QueryParams({**form, **RATINGS}).__str__()
                        + "&preferred=B", headers={"content-type":
                                                  "application/x-www-form-urlencoded"}),
            400, "sent twice")
    refused(client.post("/study", data={**form, **RATINGS, "token": "forged"}), 403,
            "does not carry your study token")
    refused(client.post("/study", data={**form, **RATINGS, "participant": "someone-else"}),
            403, "another participant")
    refused(client.post("/study", data={**form, **RATINGS, "seq": "0"}), 409,
            "already sent")
    refused(client.post("/study", data={**form, **RATINGS, "step": "instance:office-a"}
                        if form["step"] != "instance:office-a" else
                        {**form, **RATINGS, "step": "instance:office-b"}), 409, "moved on")
    refused(client.post("/study", data={**form, **RATINGS, "action": "attention"}), 400,
            "Unknown action 'attention' on a map page")
    update = {**form, "action": "update", "objective": "fastest", "locality": "global",
              "specificity": "all", "corpus": "concrete"}
    refused(client.post("/study", data=update), 422, "objective: 'fastest' is not one")
    refused(client.post("/study", data={**form, "action": "ask", "question": "999"}), 422,
            "question: choose a value from 1 to")
    refused(client.post("/study", data={**form, "action": "confirm", "answer": "yes"}), 409,
            "no question to confirm")
    refused(client.post("/study", json={**form, **RATINGS}), 415, "HTML form")
    refused(client.post("/study", content=b"token=" + b"x" * (2 * MAX_BODY),
                        headers={"content-type": "application/x-www-form-urlencoded"}),
            413, f"at most {MAX_BODY} bytes")
    def streamed():  # no Content-Length: the limit counts what arrives
        for _ in range(8):
            yield b"x" * 4096

    refused(client.post("/study", content=streamed(),
                        headers={"content-type": "application/x-www-form-urlencoded"}),
            413, f"at most {MAX_BODY} bytes")
    refused(client.post("/study", content=b"\xff\xfe=1",
                        headers={"content-type": "application/x-www-form-urlencoded"}),
            400, "could not be read")
    stranger = httpx.Client(base_url=server.url)
    refused(stranger.post("/study", data={**form, **RATINGS}), 403, "personal link")
    refused(stranger.get("/study"), 403, "personal link")
    assert stored(server) == before
    accepted = client.post("/study", data={**form, **RATINGS})  # the same form, now right
    assert accepted.status_code == 200 and "Map 2 of 9" in accepted.text
    assert stored(server) == (before[0] + 1, before[1] + 2)
    refused(client.post("/study", data={**form, **RATINGS}), 409, "already sent")  # replayed
    assert stored(server) == (before[0] + 1, before[1] + 2)


def test_participants_see_only_their_own_pages(server):
    client, page = arrive(server.url, "first")
    through_preference(client, page)
    other, _ = arrive(server.url, "second")
    refused(other.get("/?participant=first"), 403, "already started the study in another "
            "browser")
    refused(other.get("/?participant=bad%20id!"), 400, "letters, digits")
    refused(httpx.get(server.url + "/"), 400, "personal link")
    refused(other.get("/study/map/no-such-map.png"), 404, "no map")
    refused(other.get("/resume/not-a-token"), 403, "not valid")
    assert client.get("/study/map/elicitation.png").headers["content-type"] == "image/png"


def test_the_researcher_pages_need_the_token(server):
    refused(httpx.get(server.url + "/researcher"), 403, "token")
    refused(httpx.get(server.url + "/researcher?token=wrong"), 403, "token")
    refused(httpx.get(server.url + "/researcher/export.csv"), 403, "token")
    client, page = arrive(server.url, "watched")
    through_preference(client, page)
    progress = httpx.get(f"{server.url}/researcher?token={server.token}")
    assert progress.status_code == 200 and "watched" in progress.text
    assert "instance:" in progress.text
    export = httpx.get(f"{server.url}/researcher/export.csv",
                       headers={"Authorization": f"Bearer {server.token}"})
    assert export.status_code == 200
    assert export.text.startswith("participant,instance,map,explanation,understanding")


def test_finishing_updates_on_a_map_closes_them_there_only(server):
    client, page = arrive(server.url, "finisher")
    page = through_preference(client, page)
    unchanged = {"action": "update", "objective": "shortest", "locality": "global",
                 "specificity": "all", "corpus": "egocentric"}
    page = client.post("/study", data={**hidden_fields(page.text), **unchanged})
    assert "Have you finished updating?" in page.text
    page = client.post("/study", data={**hidden_fields(page.text), "action": "confirm",
                                       "answer": "yes"})
    assert "You have finished updating your preference on this map" in page.text
    assert "will now execute" not in page.text and 'id="update-form"' not in page.text
    refused(client.post("/study", data={**hidden_fields(page.text), **unchanged}), 409,
            "Updates are closed on this map")
    page = client.post("/study", data={**hidden_fields(page.text), "action": "rate", **RATINGS})
    assert "Map 2 of 9" in page.text and 'id="update-form"' in page.text
    with sqlite3.connect(server.db) as connection:
        assert connection.execute("SELECT conflict, accepted FROM preferences WHERE source = "
                                  "'update'").fetchall() == [("none", 1)]
