"""A real study server on localhost, started as `navexplain study serve` in a subprocess."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import httpx
import pytest


@dataclass
class Server:
    """A running `study serve`: its URL, researcher token, database and process."""

    url: str
    token: str
    db: Path
    process: subprocess.Popen
    banner: str

    def kill(self, sig: int = signal.SIGKILL) -> None:
        self.process.send_signal(sig)
        self.process.wait(timeout=20)


def start_server(db: Path, *extra: str) -> Server:
    """`study serve` on any free port of 127.0.0.1 (the banner says which)."""
    process = subprocess.Popen(
        [sys.executable, "-m", "navexplain", "study", "serve", "--db", str(db), "--port", "0",
         *extra], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
        env={**os.environ, "PYTHONUNBUFFERED": "1"})
    banner = []
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        line = process.stdout.readline()
        if not line:
            raise RuntimeError("the server stopped: " + "".join(banner))
        banner.append(line)
        found = re.search(r"researcher: (http://\S+)/researcher\?token=(\S+)", line)
        if found:
            break
    url, token = found.group(1), found.group(2)
    while time.monotonic() < deadline:  # the banner comes just before uvicorn listens
        try:
            httpx.get(url + "/static/study.css", timeout=2)
            break
        except httpx.TransportError:
            time.sleep(0.05)
    return Server(url, token, db, process, "".join(banner))


@pytest.fixture
def server(tmp_path):
    running = start_server(tmp_path / "study.sqlite", "--no-gif")
    yield running
    if running.process.poll() is None:
        running.kill(signal.SIGTERM)


HIDDEN = re.compile(r'<input type="hidden" name="(\w+)" value="([^"]*)">')


def hidden_fields(page: str) -> dict[str, str]:
    """The hidden fields every form of the page carries: token, participant, seq, step."""
    fields = dict(HIDDEN.findall(page.split("</form>")[0]))
    fields.pop("action", None)
    return fields


def arrive(url: str, participant: str) -> tuple[httpx.Client, httpx.Response]:
    client = httpx.Client(base_url=url, follow_redirects=True, timeout=30)
    return client, client.get(f"/?participant={participant}")


PREFERENCE = {"objective": "shortest", "locality": "global", "specificity": "all",
              "corpus": "egocentric"}


def through_preference(client: httpx.Client, page: httpx.Response) -> httpx.Response:
    """Consent and the initial preference; returns the first instance's page."""
    page = client.post("/study", data={**hidden_fields(page.text), "action": "consent",
                                       "agree": "yes"})
    assert page.status_code == 200 and '<main id="preference">' in page.text
    page = client.post("/study", data={**hidden_fields(page.text), "action": "preference",
                                       **PREFERENCE})
    assert "Map 1 of 9" in page.text
    return page
