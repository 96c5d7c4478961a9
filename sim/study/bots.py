"""``study simulate``: bot participants that fill in the study's own HTML forms over HTTP.

Each bot is a participant ``<prefix>-<seed>-<i>`` with its own cookie jar. It reads every
page the server sends, finds the forms in it (``html.parser``: hidden fields, radio
buttons, check boxes, drop-downs and submit buttons, as a browser would), picks values
and posts them, following the redirect back to the page, until the completion code
appears. It is the load test (every request's latency is recorded) and a way to make a
synthetic data set.

What a bot does, drawn with ``random.Random("<seed>:<i>")`` from ``BotProfile``:

* the preference: each element from its weights (by default the paper's Table I counts;
  an option offered but not weighted is never picked, unless no offered option is);
* on each map instance: with ``ask_probability`` one question picked uniformly from the
  list, with ``update_probability`` one update changing one element (picked uniformly)
  to another offered option, answering the conflict's question yes with
  ``confirm_probability``; then the ratings: understanding and satisfaction of each
  explanation type from that type's weights over 1..5, and the personalized explanation
  chosen as the more favourable with ``prefer_personalized``;
* attention checks answered right with ``attentive`` (else a wrong option, uniformly);
* the overall choice personalized with ``overall_personalized``; each closing item
  "yes" with ``closing_yes`` (else another option).

Like the researcher, a bot knows the protocol (``--protocol``, the server's): which of
"A" and "B" is the personalized explanation comes from ``Protocol.assignment``, and an
attention check's right answer from the protocol.
"""

from __future__ import annotations

import dataclasses
import html.parser
import random
import threading
import time
import tomllib
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

from navexplain.explanation.preference import ELEMENTS
from navexplain.planning import NavexplainError
from navexplain.sim.study.protocol import Protocol

__all__ = ["BotProfile", "simulate"]


@dataclass(frozen=True)
class BotProfile:
    """The bots' distributions; weights need not sum to 1. See the module's docstring."""

    objective: dict = field(default_factory=lambda: {"shortest": 45, "safest": 27,
                                                     "balanced": 16})
    locality: dict = field(default_factory=lambda: {"global": 67, "region:highways": 15,
                                                    "region:alleyways": 2})
    specificity: dict = field(default_factory=lambda: {"all": 69, "critical": 19})
    corpus: dict = field(default_factory=lambda: {"egocentric": 77, "landmark": 11})
    ask_probability: float = 0.4
    update_probability: float = 0.1
    confirm_probability: float = 0.85
    understanding_personalized: tuple = (2, 4, 14, 38, 42)
    understanding_basic: tuple = (2, 4, 15, 38, 41)
    satisfaction_personalized: tuple = (2, 4, 12, 36, 46)
    satisfaction_basic: tuple = (4, 8, 22, 36, 30)
    prefer_personalized: float = 0.57
    overall_personalized: float = 0.92
    attentive: float = 0.95
    closing_yes: float = 0.88

    @classmethod
    def load(cls, path: str | Path) -> BotProfile:
        """A profile with the keys of a TOML file replacing the defaults.

        Raises:
            NavexplainError: for a missing file, bad TOML or an unknown key.
        """
        try:
            table = tomllib.loads(Path(path).read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as error:
            raise NavexplainError(f"bot profile {path}: {error}") from None
        known = {item.name for item in dataclasses.fields(cls)}
        unknown = sorted(set(table) - known)
        if unknown:
            raise NavexplainError(f"bot profile {path}: unknown key '{unknown[0]}'; the keys "
                                  f"are {', '.join(sorted(known))}")
        return cls(**{key: tuple(value) if isinstance(value, list) else value
                      for key, value in table.items()})


@dataclass
class _Form:
    fields: dict = field(default_factory=dict)  # hidden inputs: name -> value
    choices: dict = field(default_factory=dict)  # radios and selects: name -> [values]
    checkboxes: dict = field(default_factory=dict)
    buttons: list = field(default_factory=list)  # (name, value) of submit buttons
    selected: dict = field(default_factory=dict)  # drop-downs: name -> the selected option


class _FormReader(html.parser.HTMLParser):
    """The POST forms of a page, as a browser sees them."""

    def __init__(self) -> None:
        super().__init__()
        self.forms: list[_Form] = []
        self._form: _Form | None = None
        self._select = ""

    def handle_starttag(self, tag: str, attributes: list) -> None:
        attrs = {name: value or "" for name, value in attributes}
        if tag == "form" and attrs.get("method", "").lower() == "post":
            self._form = _Form()
            self.forms.append(self._form)
        if self._form is None:
            return
        kind = attrs.get("type", "")
        if tag == "input" and kind == "hidden":
            self._form.fields[attrs["name"]] = attrs.get("value", "")
        elif tag == "input" and kind == "radio":
            self._form.choices.setdefault(attrs["name"], []).append(attrs["value"])
        elif tag == "input" and kind == "checkbox":
            self._form.checkboxes[attrs["name"]] = attrs.get("value", "on")
        elif tag == "select":
            self._select = attrs["name"]
            self._form.choices[self._select] = []
        elif tag == "option" and self._select:
            self._form.choices[self._select].append(attrs.get("value", ""))
            if "selected" in attrs:
                self._form.selected[self._select] = attrs.get("value", "")
        elif tag == "button" and "name" in attrs:
            self._form.buttons.append((attrs["name"], attrs.get("value", "")))

    def handle_endtag(self, tag: str) -> None:
        if tag == "form":
            self._form = None
        elif tag == "select":
            self._select = ""


def _forms(page: str) -> dict[str, _Form]:
    reader = _FormReader()
    reader.feed(page)
    return {form.fields.get("action", ""): form for form in reader.forms}


def _weighted(rng: random.Random, weights: dict, offered: list[str]) -> str:
    pool = [(value, float(weights.get(value, 0))) for value in offered]
    if not any(weight > 0 for _, weight in pool):
        return rng.choice(offered)
    return rng.choices([value for value, _ in pool], [weight for _, weight in pool])[0]


class _Bot:
    """One bot participant; records every request's latency and status."""

    def __init__(self, client, participant: str, rng: random.Random, profile: BotProfile,
                 protocol: Protocol, record) -> None:
        self.client, self.participant, self.rng = client, participant, rng
        self.profile, self.protocol, self.record = profile, protocol, record
        _, _, self.personalized_first = protocol.assignment(participant)
        self.done_on_instance: set[tuple[str, str]] = set()

    def request(self, method: str, url: str, **kwargs):
        began = time.perf_counter()
        response = self.client.request(method, url, **kwargs)
        self.record(time.perf_counter() - began, method, response.status_code)
        return response

    def run(self) -> bool:
        """Go through the study; True when the completion code was shown."""
        response = self.request("GET", f"/?participant={self.participant}")
        for _ in range(200):  # far more pages than any protocol has: a stuck bot stops
            if response.status_code == 303:
                response = self.request("GET", response.headers["location"])
                continue
            if response.status_code != 200:
                return False
            page = response.text
            if 'id="completion-code"' in page:
                return True
            forms = _forms(page)
            if not forms:
                return False
            action, data = self.answer(forms)
            form = forms[action]
            response = self.request("POST", "/study", data={**form.fields, **data})
            if response.status_code != 303:
                return False
        return False

    def answer(self, forms: dict[str, _Form]) -> tuple[str, dict]:
        """Which form to send and its values."""
        profile, rng = self.profile, self.rng
        step = next(iter(forms.values())).fields["step"]
        if "consent" in forms:
            return "consent", {"agree": forms["consent"].checkboxes["agree"]}
        if "preference" in forms:
            choices = forms["preference"].choices
            return "preference", {name: _weighted(rng, getattr(profile, name), choices[name])
                                  for name in ELEMENTS}
        if "confirm" in forms:
            return "confirm", {"answer": "yes" if rng.random() < profile.confirm_probability
                               else "no"}
        if "rate" in forms:
            return self._on_instance(step, forms)
        if "attention" in forms:
            check = next(check for check in self.protocol.attention_checks
                         if step == f"attention:{check.id}")
            options = forms["attention"].choices["answer"]
            wrong = [option for option in options if option != check.answer]
            right = rng.random() < profile.attentive or not wrong
            return "attention", {"answer": check.answer if right else rng.choice(wrong)}
        if "closing" in forms:
            data = {}
            for name, options in forms["closing"].choices.items():
                if name == "overall":
                    data[name] = ("personalized" if rng.random() < profile.overall_personalized
                                  else "basic")
                else:
                    others = [option for option in options if option != "yes"]
                    data[name] = ("yes" if "yes" in options and (
                        rng.random() < profile.closing_yes or not others)
                        else rng.choice(others))
            return "closing", data
        raise NavexplainError(f"the bot found no form it knows on the page of step '{step}'")

    def _on_instance(self, step: str, forms: dict[str, _Form]) -> tuple[str, dict]:
        profile, rng = self.profile, self.rng
        if "ask" in forms and (step, "ask") not in self.done_on_instance:
            self.done_on_instance.add((step, "ask"))
            if rng.random() < profile.ask_probability:
                return "ask", {"question": rng.choice(forms["ask"].choices["question"])}
        if "update" in forms and (step, "update") not in self.done_on_instance:
            self.done_on_instance.add((step, "update"))
            if rng.random() < profile.update_probability:
                choices = forms["update"].choices
                current = {name: _selected(forms["update"], name) for name in ELEMENTS}
                changeable = [name for name in ELEMENTS if len(choices[name]) > 1]
                element = rng.choice(changeable)
                current[element] = rng.choice([value for value in choices[element]
                                               if value != current[element]])
                return "update", current
        instance = step.removeprefix("instance:")
        personalized = "A" if self.personalized_first[instance] else "B"
        basic = "B" if personalized == "A" else "A"
        data = {}
        for position, kind in ((personalized, "personalized"), (basic, "basic")):
            for measure in ("understanding", "satisfaction"):
                weights = getattr(profile, f"{measure}_{kind}")
                data[f"{measure}_{position}"] = str(rng.choices(range(1, 6), weights)[0])
        data["preferred"] = personalized if rng.random() < profile.prefer_personalized else basic
        return "rate", data


def _selected(form: _Form, name: str) -> str:
    """The value a drop-down shows as selected (the bot reads it from the page)."""
    return form.selected.get(name, form.choices[name][0])



def simulate(url: str, participants: int, concurrency: int, seed: int,
             profile: BotProfile | None = None, prefix: str = "bot",
             protocol: Protocol | None = None) -> dict:
    """Run ``participants`` bots, ``concurrency`` at a time, against the server at ``url``.

    Returns:
        ``participants``, ``completed``, ``requests``, ``acknowledged`` (answers the server
        acknowledged with its redirect), ``errors`` (other 4xx/5xx statuses and failed
        bots), ``seconds``, ``pages_per_second``, ``latency_p50``, ``latency_p95`` and
        ``latency_max`` (seconds).
    """
    import httpx
    from navexplain.sim.study.protocol import load_protocol

    profile = profile or BotProfile()
    protocol = protocol or load_protocol()
    latencies: list[float] = []
    counts = {"acknowledged": 0, "errors": 0, "completed": 0}
    lock = threading.Lock()

    def record(seconds: float, method: str, status: int) -> None:
        with lock:
            latencies.append(seconds)
            if method == "POST" and status == 303:
                counts["acknowledged"] += 1
            elif status >= 400:
                counts["errors"] += 1

    def one(index: int) -> None:
        with httpx.Client(base_url=url.rstrip("/"), timeout=60) as client:
            bot = _Bot(client, f"{prefix}-{seed}-{index}", random.Random(f"{seed}:{index}"),
                       profile, protocol, record)
            finished = bot.run()
        with lock:
            counts["completed" if finished else "errors"] += 1

    began = time.perf_counter()
    try:
        with ThreadPoolExecutor(max_workers=concurrency) as pool:
            list(pool.map(one, range(participants)))
    except httpx.HTTPError as error:
        raise NavexplainError(f"cannot reach the study server at {url}: {error}") from None
    seconds = time.perf_counter() - began
    ordered = sorted(latencies)

    def quantile(share: float) -> float:
        return ordered[min(len(ordered) - 1, int(share * len(ordered)))] if ordered else 0.0

    return {"participants": participants, "completed": counts["completed"],
            "requests": len(ordered), "acknowledged": counts["acknowledged"],
            "errors": counts["errors"], "seconds": seconds,
            "pages_per_second": len(ordered) / seconds if seconds else 0.0,
            "latency_p50": quantile(0.5), "latency_p95": quantile(0.95),
            "latency_max": ordered[-1] if ordered else 0.0}
