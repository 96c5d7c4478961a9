"""The study's web application: Starlette routes, plain HTML forms, server-side checks.

Participants arrive at ``/?participant=ID`` (or ``/?PROLIFIC_PID=ID&STUDY_ID=..&SESSION_ID=..``).
The first visit creates them, with a secret token kept in an HttpOnly cookie; every page
after that is ``GET /study`` (the current step, from the database) and every answer a
``POST /study`` followed by a redirect back (post/redirect/get, so a reload never
resubmits). The token also travels in each form (a per-participant form token), and
the form names the answer it is (``seq``) and its step, so:

* a form without the participant's cookie, or whose token or participant differ from the
  cookie's: 403, nothing stored (a forged form, another participant's id);
* a form for an answer already given or a step already passed: 409 (a replay);
* a field missing, unexpected or out of range (a Likert value of 7): 400 or 422;
* a body over ``forms.MAX_BODY`` bytes: 413; not ``application/x-www-form-urlencoded``: 415.

The researcher's pages (``/researcher``, ``/researcher/export.csv``) need the token that
``serve`` prints at start-up, as ``?token=`` or ``Authorization: Bearer``.
"""

from __future__ import annotations

import hashlib
import hmac
import json
import secrets
import sqlite3
import threading
import time
from collections import defaultdict
from pathlib import Path

from jinja2 import Environment, FileSystemLoader, select_autoescape
from navexplain.explanation import PreferenceError, questions
from navexplain.explanation.preference import ELEMENTS
from navexplain.planning import GridMDP, Objective, solve
from navexplain.sim.picture import map_png
from navexplain.sim.study.database import StudyDatabase
from navexplain.sim.study.dialogue import Dialogues, InstanceDialogue
from navexplain.sim.study.elicitation import elicitation_menus, option_label
from navexplain.sim.study.export import export_csv_text
from navexplain.sim.study.flow import Step, current_step, participant_steps
from navexplain.sim.study.forms import (
    MAX_BODY,
    BodyLimit,
    FormError,
    expect_form,
    integer_field,
    parse_form,
)
from navexplain.sim.study.gif_jobs import GifRenderer
from navexplain.sim.study.protocol import Protocol
from starlette.applications import Starlette
from starlette.concurrency import run_in_threadpool
from starlette.requests import Request
from starlette.responses import HTMLResponse, PlainTextResponse, RedirectResponse, Response
from starlette.routing import Mount, Route
from starlette.staticfiles import StaticFiles

__all__ = ["StudyServer"]

COOKIE = "navexplain_study"
#: What a participant id may look like: crowd-sourcing ids are alphanumeric.
_ID_CHARACTERS = frozenset("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_.-")
_ID_MAX = 64
#: The query parameters that may carry the participant id, first match wins.
ID_PARAMETERS = ("participant", "PROLIFIC_PID")
#: Crowd-sourcing parameters stored with the participant when given.
EXTRA_PARAMETERS = ("STUDY_ID", "SESSION_ID")
_FOLDER = Path(__file__).parent
LIKERT_ITEMS = (("understanding", "no understanding", "fully understand"),
                ("satisfaction", "not satisfied", "fully satisfied"))


def _token_hash(token: str) -> str:
    return hashlib.sha256(token.encode()).hexdigest()


class StudyServer:
    """The study's state shared by every request: protocol, database, live dialogues.

    Args:
        protocol: the loaded protocol.
        database: the study database.
        researcher_token: the secret of the researcher's pages.
        gif_renderer: renders the final runs; None when the study shows no GIF.
    """

    def __init__(self, protocol: Protocol, database: StudyDatabase, researcher_token: str,
                 gif_renderer: GifRenderer | None = None) -> None:
        self.protocol = protocol
        self.database = database
        self.researcher_token = researcher_token
        self.gifs = gif_renderer if protocol.gif else None
        self.dialogues = Dialogues({instance.id: instance for instance in protocol.instances})
        self.templates = Environment(loader=FileSystemLoader(_FOLDER / "templates"),
                                     autoescape=select_autoescape(["html"]))
        self._participant_locks: dict[int, threading.Lock] = defaultdict(threading.Lock)
        self._pictures: dict[tuple[str, str], bytes] = {}
        self._elements = elicitation_menus(protocol)

    # -- the application ------------------------------------------------------------------
    def app(self) -> Starlette:
        """The Starlette application (wrapped in the body-size limit)."""
        routes = [
            Route("/", self._enter),
            Route("/resume/{token}", self._resume),
            Route("/study", self._page, methods=["GET"]),
            Route("/study", self._post, methods=["POST"]),
            Route("/study/map/{name}.png", self._map_picture),
            Route("/study/robot.gif", self._robot_gif),
            Route("/researcher", self._researcher),
            Route("/researcher/export.csv", self._researcher_export),
            Mount("/static", StaticFiles(directory=_FOLDER / "static"), name="static"),
        ]
        return BodyLimit(Starlette(routes=routes), MAX_BODY, self._error_page)

    def _render(self, template: str, status: int = 200, **context) -> HTMLResponse:
        context.setdefault("title", self.protocol.title)
        context.setdefault("page_id", template.removesuffix(".html"))
        html = self.templates.get_template(template).render(**context)
        return HTMLResponse(html, status_code=status,
                            headers={"Cache-Control": "no-store",
                                     "X-Content-Type-Options": "nosniff",
                                     "Content-Security-Policy": "default-src 'self'"})

    def _error_page(self, status: int, message: str) -> HTMLResponse:
        heading = {400: "The form was incomplete", 403: "Not allowed", 404: "Not found",
                   409: "This form was already answered", 413: "Too much data",
                   415: "Not a form", 422: "Please check your answer"}.get(status, "Error")
        return self._render("error.html", status, heading=heading, message=message)

    # -- arriving ------------------------------------------------------------------------------
    async def _enter(self, request: Request) -> Response:
        return await _threaded(self._enter_sync, request, self._error_page)

    def _enter_sync(self, request: Request) -> Response:
        query = request.query_params
        given = [(name, query[name]) for name in ID_PARAMETERS if name in query]
        known = self._cookie_participant(request)
        if not given:
            if known is not None:
                return RedirectResponse("/study", 303)
            raise FormError(400, "This study is reached through a personal link with your "
                                 "participant id, such as /?participant=YOUR_ID.")
        source, external_id = given[0]
        if not (0 < len(external_id) <= _ID_MAX and set(external_id) <= _ID_CHARACTERS):
            raise FormError(400, f"A participant id has 1 to {_ID_MAX} letters, digits, '.', "
                                 "'_' or '-'.")
        existing = self.database.participant_by_external_id(external_id)
        if existing is not None:
            if known is not None and known["id"] == existing["id"]:
                return RedirectResponse("/study", 303)
            raise FormError(403, "This participant id has already started the study in "
                                 "another browser; continue there, or use the personal link "
                                 "shown at the bottom of every page.")
        token = secrets.token_urlsafe(24)
        seed, order, personalized_first = self.protocol.assignment(external_id)
        parameters = {name: query[name] for name in EXTRA_PARAMETERS if name in query}
        try:
            self.database.add_participant(
                external_id=external_id, id_source=source, parameters=parameters,
                token_hash=_token_hash(token), seed=seed, order=order,
                personalized_first=personalized_first,
                completion_code=secrets.token_hex(4).upper())
        except sqlite3.IntegrityError:  # the same id arrived twice at once
            raise FormError(403, "This participant id has already started the study.") from None
        return self._with_cookie(RedirectResponse("/study", 303), token)

    async def _resume(self, request: Request) -> Response:
        token = request.path_params["token"]
        if self.database.participant_by_token_hash(_token_hash(token)) is None:
            return self._error_page(403, "This personal link is not valid.")
        return self._with_cookie(RedirectResponse("/study", 303), token)

    @staticmethod
    def _with_cookie(response: Response, token: str) -> Response:
        response.set_cookie(COOKIE, token, max_age=60 * 60 * 24 * 30, httponly=True,
                            samesite="lax", path="/")
        return response

    def _cookie_participant(self, request: Request) -> sqlite3.Row | None:
        token = request.cookies.get(COOKIE, "")
        return self.database.participant_by_token_hash(_token_hash(token)) if token else None

    def _participant(self, request: Request) -> sqlite3.Row:
        participant = self._cookie_participant(request)
        if participant is None:
            raise FormError(403, "Open the study through your personal link first (your "
                                 "browser did not send your study cookie).")
        return participant

    # -- pages -------------------------------------------------------------------------------------
    async def _page(self, request: Request) -> Response:
        return await _threaded(self._page_sync, request, self._error_page)

    def _page_sync(self, request: Request) -> Response:
        participant = self._participant(request)
        with self._participant_locks[participant["id"]]:
            steps = self._steps(participant)
            step = current_step(steps, self.database.completed_steps(participant["id"]))
            self.database.page_shown(participant["id"], step.key)
            context = {"token": request.cookies[COOKIE], "participant": participant["external_id"],
                       "seq": self.database.answer_count(participant["id"]), "step": step.key,
                       "progress": (steps.index(step) + 1, len(steps)),
                       "resume_link": f"{request.base_url}resume/{request.cookies[COOKIE]}"}
            return getattr(self, f"_show_{step.kind}")(participant, step, context)

    def _steps(self, participant: sqlite3.Row) -> list[Step]:
        return participant_steps(self.protocol, json.loads(participant["instance_order"]))

    def _show_consent(self, participant, step, context) -> Response:
        return self._render("consent.html", instances=len(self.protocol.instances), **context)

    def _show_preference(self, participant, step, context) -> Response:
        return self._render("preference.html", elements=self._elements, **context)

    def _show_instance(self, participant, step: Step, context) -> Response:
        dialogue = self._dialogue(participant["id"], step.instance)
        session = dialogue.session
        personalized_first = self._personalized_first(participant)[step.instance]
        sentences, empty = dialogue.personalized()
        personalized = {"sentences": sentences, "empty": empty or "(no explanation)"}
        basic = {"sentences": [dialogue.basic()], "empty": ""}
        shown = [personalized, basic] if personalized_first else [basic, personalized]
        for position, item in zip("AB", shown, strict=True):
            item["position"] = position
        preference = session.preference.to_dict()
        asked = self.database.rows(
            "SELECT question, answer FROM questions WHERE participant_id = ? AND instance = ? "
            "ORDER BY id", (participant["id"], step.instance))
        grid_map = session.grid_map
        return self._render(
            "instance.html", number=step.number, total=len(self.protocol.instances),
            start=grid_map.start, destination=grid_map.destination,
            preference_text=", ".join(option_label(name, preference[name])
                                      for name in ELEMENTS),
            map_url=f"/study/map/{step.instance}.png?objective={session.plan.objective.value}",
            explanations=shown, messages=dialogue.last_messages, asked=asked,
            confirm_question=session.prompt.question if dialogue.awaits_confirmation else "",
            questions=self._offered_questions(dialogue) if dialogue.can_ask else [],
            can_update=dialogue.can_update, update_open=dialogue.revising,
            elements=self._menus_with(preference), positions="AB",
            likert_items=LIKERT_ITEMS, **context)

    def _show_attention(self, participant, step: Step, context) -> Response:
        check = step.check
        items = [{"name": "answer", "question": check.question,
                  "options": [(option, option) for option in check.options]}]
        return self._render("choice.html", action="attention", items=items, **context)

    def _show_closing(self, participant, step, context) -> Response:
        self._request_gif(participant)
        items = [{"name": "overall", "question": "Overall, which type of explanation did you "
                  "find more favourable?",
                  "options": [("personalized", "the explanations that followed my preference"),
                              ("basic", "the basic one-sentence explanations")]}]
        items += [{"name": item.id, "question": item.question,
                   "options": [(option, option) for option in item.options]}
                  for item in self.protocol.closing]
        return self._render("choice.html", action="closing", items=items,
                            intro="Last questions.", **context)

    def _show_done(self, participant, step, context) -> Response:
        gif_ready = gif_pending = False
        gif_failed = preference_text = ""
        if self.gifs is not None:
            self._request_gif(participant)
            gif_ready = self.gifs.gif_path(participant["id"]).is_file()
            gif_failed = "" if gif_ready else self.gifs.failed(participant["id"])
            gif_pending = not gif_ready and not gif_failed
            final = self._final_preference(participant)
            preference_text = ", ".join(option_label(name, final[name]) for name in ELEMENTS)
        context.pop("resume_link")
        return self._render("done.html", code=participant["completion_code"],
                            gif_ready=gif_ready, gif_pending=gif_pending, gif_failed=gif_failed,
                            preference_text=preference_text, **context)

    # -- answers -----------------------------------------------------------------------------------
    async def _post(self, request: Request) -> Response:
        content_type = request.headers.get("content-type", "").split(";")[0].strip()
        if content_type != "application/x-www-form-urlencoded":
            return self._error_page(415, "Answers are sent as an HTML form "
                                         "(application/x-www-form-urlencoded).")
        body = await request.body()
        return await _threaded(self._post_sync, (request, body), self._error_page)

    def _post_sync(self, request_and_body: tuple[Request, bytes]) -> Response:
        request, body = request_and_body
        fields = parse_form(body)
        participant = self._participant(request)
        if not hmac.compare_digest(fields.get("token", ""), request.cookies.get(COOKIE, "")):
            raise FormError(403, "This form does not carry your study token (it was not made "
                                 "for you); reload the study page and answer there.")
        if fields.get("participant") != participant["external_id"]:
            raise FormError(403, "This form is for another participant; you can only answer "
                                 "for yourself.")
        with self._participant_locks[participant["id"]]:
            step = current_step(self._steps(participant),
                                self.database.completed_steps(participant["id"]))
            seq = self.database.answer_count(participant["id"])
            if fields.get("seq") != str(seq) or fields.get("step") != step.key:
                raise FormError(409, "This form was already sent, or the study has moved on "
                                     "since the page was loaded; nothing was stored again. "
                                     "Reload the page to continue.")
            action = fields.get("action", "")
            handler = getattr(self, f"_answer_{step.kind}", None)
            if handler is None:
                raise FormError(409, "The study is finished; there is nothing more to answer.")
            payload = {name: value for name, value in fields.items()
                       if name not in ("token", "participant", "seq", "step")}
            handler(participant, step, seq, action, payload)
        return RedirectResponse("/study", 303)

    def _answer_consent(self, participant, step, seq, action, fields) -> None:
        expect_form(action, "consent", fields, {"action", "agree"})
        if fields["agree"] != "yes":
            raise FormError(422, "Please tick the box to agree before you start.")
        with self.database.answer(participant["id"], seq, step.key, action, fields, True):
            pass

    def _answer_preference(self, participant, step, seq, action, fields) -> None:
        expect_form(action, "preference", fields, {"action", *ELEMENTS})
        preference = self._checked_preference(fields)
        with self.database.answer(participant["id"], seq, step.key, action, fields,
                                  True) as cursor:
            _insert_preference(cursor, participant["id"], None, preference, "initial", None, 1)

    def _answer_instance(self, participant, step: Step, seq, action, fields) -> None:
        dialogue = self._dialogue(participant["id"], step.instance)
        session = dialogue.session
        if action == "rate":
            self._rate(participant, step, seq, fields, dialogue)
            return
        if action == "ask":
            expect_form(action, "ask", fields, {"action", "question"})
            if not dialogue.can_ask:
                raise FormError(409, "Answer the question shown on the page first.")
            offered = self._offered_questions(dialogue)
            number = integer_field(fields["question"], "question", 1, len(offered))
            replies = [offered[number - 1]]
        elif action == "update":
            expect_form(action, "update", fields, {"action", *ELEMENTS})
            if not dialogue.can_update:
                raise FormError(409, "Updates are closed on this map: you said you had "
                                     "finished, or a question waits for your answer.")
            replies = dialogue.replies_for_update(self._checked_preference(fields))
        elif action == "confirm":
            expect_form(action, "confirm", fields, {"action", "answer"})
            if not dialogue.awaits_confirmation:
                raise FormError(409, "There is no question to confirm on this map.")
            if fields["answer"] not in ("yes", "no"):
                raise FormError(422, "Answer yes or no.")
            replies = [fields["answer"]]
        else:
            raise FormError(400, f"Unknown action '{action}' on a map page.")
        updates_before = len(session.updates)
        try:
            turns = dialogue.give(replies)
            with self.database.answer(participant["id"], seq, step.key, action, fields,
                                      False) as cursor:
                self._store_replies(cursor, participant["id"], step.instance, replies)
                if action == "ask" and not turns[-1].rejected:
                    cursor.execute(
                        "INSERT INTO questions (participant_id, instance, question, answer, "
                        "asked_at) VALUES (?, ?, ?, ?, ?)",
                        (participant["id"], step.instance, replies[0],
                         turns[-1].messages[0].text, time.time()))
                for record in session.updates[updates_before:]:
                    _insert_preference(cursor, participant["id"], step.instance,
                                       record.conflict.updated.to_dict(), "update",
                                       record.conflict.kind.value, int(record.confirmed))
        except BaseException:
            self.dialogues.forget(participant["id"], step.instance)
            raise

    def _rate(self, participant, step: Step, seq, fields, dialogue: InstanceDialogue) -> None:
        names = {f"{item}_{position}" for item, _, _ in LIKERT_ITEMS for position in "AB"}
        expect_form(fields.get("action"), "rate", fields, {"action", "preferred", *names})
        if dialogue.awaits_confirmation:
            raise FormError(409, "Answer the question about your update first.")
        values = {name: integer_field(fields[name], name.replace("_", " of explanation "), 1, 5)
                  for name in names}
        if fields["preferred"] not in ("A", "B"):
            raise FormError(422, "Choose explanation A or B as the more favourable one.")
        personalized_position = "A" if self._personalized_first(participant)[step.instance] \
            else "B"
        preference = dialogue.session.preference.to_dict()
        instance = self.protocol.instance(step.instance)
        with self.database.answer(participant["id"], seq, step.key, "rate", fields,
                                  True) as cursor:
            for explanation in ("personalized", "basic"):
                position = personalized_position if explanation == "personalized" else (
                    "B" if personalized_position == "A" else "A")
                cursor.execute(
                    "INSERT INTO ratings (participant_id, instance, map, explanation, position, "
                    "understanding, satisfaction, preferred, objective, locality, specificity, "
                    "corpus, rated_at) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                    (participant["id"], step.instance, instance.map_name, explanation, position,
                     values[f"understanding_{position}"], values[f"satisfaction_{position}"],
                     int(fields["preferred"] == position),
                     *(preference[name] for name in ELEMENTS), time.time()))
        self.dialogues.forget(participant["id"], step.instance)
        if step.number == len(self.protocol.instances):
            self._request_gif(participant)

    def _answer_attention(self, participant, step: Step, seq, action, fields) -> None:
        expect_form(action, "attention", fields, {"action", "answer"})
        check = step.check
        if fields["answer"] not in check.options:
            raise FormError(422, f"Choose one of: {', '.join(check.options)}.")
        with self.database.answer(participant["id"], seq, step.key, action, fields,
                                  True) as cursor:
            cursor.execute("INSERT INTO attention VALUES (?, ?, ?, ?, ?)",
                           (participant["id"], check.id, fields["answer"],
                            int(fields["answer"] == check.answer), time.time()))

    def _answer_closing(self, participant, step, seq, action, fields) -> None:
        items = {item.id: item.options for item in self.protocol.closing}
        items["overall"] = ("personalized", "basic")
        expect_form(action, "closing", fields, {"action", *items})
        for name, options in items.items():
            if fields[name] not in options:
                raise FormError(422, f"{name}: choose one of {', '.join(options)}.")
        with self.database.answer(participant["id"], seq, step.key, action, fields,
                                  True) as cursor:
            cursor.executemany("INSERT INTO closing VALUES (?, ?, ?, ?)",
                               [(participant["id"], name, fields[name], time.time())
                                for name in items])
            cursor.execute("UPDATE participants SET completed_at = ? WHERE id = ?",
                           (time.time(), participant["id"]))

    # -- helpers -------------------------------------------------------------------------------
    def _dialogue(self, participant_id: int, instance_id: str) -> InstanceDialogue:
        preset = self.database.preference_before(participant_id, instance_id)
        return self.dialogues.get(participant_id, instance_id, preset,
                                  self.database.replies(participant_id, instance_id))

    @staticmethod
    def _store_replies(cursor, participant_id: int, instance_id: str, replies: list[str]) -> None:
        first = cursor.execute("SELECT COUNT(*) FROM replies WHERE participant_id = ? AND "
                               "instance = ?", (participant_id, instance_id)).fetchone()[0]
        cursor.executemany("INSERT INTO replies VALUES (?, ?, ?, ?)",
                           [(participant_id, instance_id, first + number, text)
                            for number, text in enumerate(replies)])

    @staticmethod
    def _offered_questions(dialogue: InstanceDialogue) -> list[str]:
        try:
            return list(questions(dialogue.session.plan, dialogue.session.preference))
        except PreferenceError:  # an empty explanation offers no question
            return []

    @staticmethod
    def _personalized_first(participant: sqlite3.Row) -> dict[str, bool]:
        return json.loads(participant["personalized_first"])

    def _checked_preference(self, fields: dict[str, str]) -> dict[str, str]:
        for name in ELEMENTS:
            if fields[name] not in self.protocol.options[name]:
                raise FormError(422, f"{name}: '{fields[name][:40]}' is not one of the options "
                                     f"({', '.join(self.protocol.options[name])}).")
        return {name: fields[name] for name in ELEMENTS}

    def _final_preference(self, participant: sqlite3.Row) -> dict[str, str]:
        """The preference in force when the last instance was rated."""
        last = json.loads(participant["instance_order"])[-1]
        found = self.database.rows(
            "SELECT objective, locality, specificity, corpus FROM ratings WHERE "
            "participant_id = ? AND instance = ? LIMIT 1", (participant["id"], last))
        return dict(found[0]) if found else {}

    def _request_gif(self, participant: sqlite3.Row) -> None:
        final = self._final_preference(participant)
        if self.gifs is not None and final:
            self.gifs.request(participant["id"], json.loads(participant["instance_order"])[-1],
                              final, participant["seed"] % 2**31)

    def _menus_with(self, preference: dict[str, str]) -> list[dict]:
        return [{**menu, "selected": preference[menu["name"]]} for menu in self._elements]

    # -- pictures ------------------------------------------------------------------------------
    async def _map_picture(self, request: Request) -> Response:
        return await _threaded(self._map_picture_sync, request, self._error_page)

    def _map_picture_sync(self, request: Request) -> Response:
        participant = self._participant(request)
        name = request.path_params["name"]
        objective = request.query_params.get("objective", "")
        if name == "elicitation":
            grid_map, plan_objective = self.protocol.elicitation_map, None
        elif name in json.loads(participant["instance_order"]):
            if objective not in self.protocol.options["objective"]:
                raise FormError(422, "objective: not one of the study's objectives.")
            grid_map = self.protocol.instance(name).grid_map
            plan_objective = Objective.parse(objective)
        else:
            raise FormError(404, f"There is no map '{name[:40]}' in your study.")
        key = (name, objective)
        if key not in self._pictures:
            route = ([step.cell for step in solve(GridMDP(grid_map), plan_objective).route]
                     if plan_objective else [])
            self._pictures[key] = map_png(grid_map, route)
        return Response(self._pictures[key], media_type="image/png",
                        headers={"Cache-Control": "private, max-age=3600"})

    async def _robot_gif(self, request: Request) -> Response:
        return await _threaded(self._robot_gif_sync, request, self._error_page)

    def _robot_gif_sync(self, request: Request) -> Response:
        participant = self._participant(request)
        path = self.gifs.gif_path(participant["id"]) if self.gifs is not None else None
        if path is None or not path.is_file():
            raise FormError(404, "The robot's run is not ready yet.")
        return Response(path.read_bytes(), media_type="image/gif",
                        headers={"Cache-Control": "private, no-store"})

    # -- the researcher ------------------------------------------------------------------------
    def _researcher_allowed(self, request: Request) -> bool:
        given = request.query_params.get("token", "")
        header = request.headers.get("authorization", "")
        if header.startswith("Bearer "):
            given = header.removeprefix("Bearer ")
        return hmac.compare_digest(given, self.researcher_token)

    async def _researcher(self, request: Request) -> Response:
        if not self._researcher_allowed(request):
            return self._error_page(403, "The researcher's pages need the token that "
                                         "'navexplain study serve' printed at start-up.")
        return await _threaded(self._researcher_sync, request, self._error_page)

    def _researcher_sync(self, request: Request) -> Response:
        rows = []
        for participant in self.database.rows("SELECT * FROM participants ORDER BY id"):
            completed = self.database.completed_steps(participant["id"])
            attention = self.database.rows("SELECT SUM(correct), COUNT(*) FROM attention WHERE "
                                           "participant_id = ?", (participant["id"],))[0]
            rows.append({"external_id": participant["external_id"],
                         "id_source": participant["id_source"],
                         "answers": self.database.answer_count(participant["id"]),
                         "step": current_step(self._steps(participant), completed).key,
                         "attention": f"{attention[0] or 0} of {attention[1]} right",
                         "created": _utc(participant["created_at"]),
                         "completed": _utc(participant["completed_at"])})
        return self._render("researcher.html", rows=rows,
                            completed=sum(row["completed"] != "" for row in rows),
                            token=self.researcher_token)

    async def _researcher_export(self, request: Request) -> Response:
        if not self._researcher_allowed(request):
            return self._error_page(403, "The export needs the researcher's token.")
        text = await run_in_threadpool(export_csv_text, self.database.path)
        return PlainTextResponse(text, media_type="text/csv",
                                 headers={"Content-Disposition":
                                          'attachment; filename="study.csv"'})


def _utc(timestamp: float | None) -> str:
    return "" if timestamp is None else time.strftime("%Y-%m-%d %H:%M:%S",
                                                      time.gmtime(timestamp))


async def _threaded(function, argument, error_page):
    """``function(argument)`` in Starlette's thread pool; a ``FormError`` as its error page."""
    try:
        return await run_in_threadpool(function, argument)
    except FormError as error:
        return error_page(error.status, str(error))


def _insert_preference(cursor, participant_id: int, instance: str | None,
                       preference: dict[str, str], source: str, conflict: str | None,
                       accepted: int) -> None:
    cursor.execute(
        "INSERT INTO preferences (participant_id, instance, objective, locality, specificity, "
        "corpus, source, conflict, accepted, at) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
        (participant_id, instance, *(preference[name] for name in ELEMENTS), source, conflict,
         accepted, time.time()))


