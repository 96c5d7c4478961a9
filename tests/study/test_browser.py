"""A real browser (Playwright driving Debian's Chromium) takes one participant through the
whole paper-study: consent, the drop-downs, nine maps with a question, a hard, a none and a
soft update, both attention checks, the closing items, and the robot's GIF at the end."""

from __future__ import annotations

import io
import os
import shutil
import signal
import sqlite3
from pathlib import Path

import pytest
from navexplain.sim.study.protocol import load_protocol
from PIL import Image

from tests.study.conftest import start_server

CHROMIUM = os.environ.get("NAVEXPLAIN_CHROMIUM") or shutil.which("chromium") or "/usr/bin/chromium"
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
        "--disable-component-update", "--disable-sync", "--no-first-run"]
playwright_api = pytest.importorskip("playwright.sync_api", reason="the test extra's playwright "
                                     "is not installed: pip install '.[test]'")
if not Path(CHROMIUM).is_file():
    if os.environ.get("CI"):
        raise RuntimeError(f"CI must run the browser test, but there is no Chromium at {CHROMIUM}"
                           " (.ci/run installs Debian's chromium)")
    pytest.skip(f"no Chromium at {CHROMIUM}: apt-get install chromium (as .ci/run does)",
                allow_module_level=True)

CRIMSON = (217, 41, 38)  # COLOURS["crowded"] in 8-bit RGB, as the map picture draws it


@pytest.fixture
def browser_page():
    with playwright_api.sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        page = browser.new_page(viewport={"width": 1200, "height": 900})
        page.set_default_timeout(20_000)
        yield page
        browser.close()


def submit(page, button: str) -> None:
    """Click a form's button and wait for the page the server answers with."""
    with page.expect_navigation():
        page.click(button)


def open_update(page) -> None:
    page.eval_on_selector("details", "details => { details.open = true; }")


def image_loaded(page, selector: str) -> bool:
    """Whether the image has loaded (waiting up to 20 s for it), with a real size."""
    page.wait_for_function(f"() => document.querySelector({selector!r})?.complete")
    return page.eval_on_selector(selector, "img => img.naturalWidth > 0")


def test_one_participant_through_the_whole_paper_study(tmp_path, browser_page):
    page = browser_page
    server = start_server(tmp_path / "study.sqlite", "--runs", str(tmp_path / "runs"))
    protocol = load_protocol("paper-study")
    try:
        page.goto(f"{server.url}/?participant=browser-1&STUDY_ID=s1")
        assert page.locator("h2").first.inner_text() == "Welcome"
        assert image_loaded(page, "img.map")
        page.check("input[name=agree]")
        submit(page, "#start")

        assert page.locator("select").count() == 4
        offered = page.eval_on_selector_all("#select-locality option", "os => os.map(o => o.value)")
        assert offered == list(protocol.options["locality"])
        assert "explains nothing on this map" in page.inner_text("main")  # alleyways there
        page.select_option("#select-objective", "shortest")
        page.select_option("#select-corpus", "concrete")
        submit(page, "#submit-preference")

        attention_seen = []
        for number in range(1, 10):
            assert page.inner_text("main h2") == f"Map {number} of 9"
            assert page.locator("article.explanation").count() == 2
            assert image_loaded(page, "img.map")
            if number == 1:
                page.screenshot(path=str(tmp_path / "instance.png"), full_page=True)
                question = page.eval_on_selector("#question option:nth-child(2)", "o => o.text")
                page.select_option("#question", index=1)
                submit(page, "#ask")
                assert question in page.inner_text("#dialogue")
                open_update(page)
                page.select_option("#update-objective", "safest")
                submit(page, "#update")
                assert "which needs a new plan" in page.inner_text("#confirm")
                submit(page, "#confirm-yes")
                assert "the safest route" in page.inner_text("#preference")
                assert "I planned the safest route" in page.inner_text("#dialogue")
            if number == 2:
                open_update(page)
                submit(page, "#update")  # unchanged: the "none" conflict
                assert "Have you finished updating?" in page.inner_text("#confirm")
                submit(page, "#confirm-no")
                assert "differs from your current one" in page.inner_text("#dialogue")
                page.select_option("#update-corpus", "landmark")
                submit(page, "#update")
                assert "the plan stays the same" in page.inner_text("#confirm")
                submit(page, "#confirm-yes")
                assert "landmarks" in page.inner_text("#preference")
            for item in ("understanding", "satisfaction"):
                page.check(f"input[name={item}_A][value='4']")
                page.check(f"input[name={item}_B][value='3']")
            page.check("input[name=preferred][value=A]")
            submit(page, "#next")
            if number in (3, 6):
                check = next(c for c in protocol.attention_checks if c.after == number)
                assert check.question in page.inner_text("main")
                page.check(f"input[name=answer][value='{check.answer}']")
                submit(page, "#submit-choice")
                attention_seen.append(check.id)
        assert attention_seen == ["colour", "direction"]

        page.reload()  # a reload shows the same step, and stores nothing twice
        page.check("input[name=overall][value=personalized]")
        page.check("input[name=liked_questions][value=yes]")
        page.check("input[name=liked_conflicts][value=no]")
        submit(page, "#submit-choice")
        code = page.inner_text("#completion-code")
        assert len(code) == 8
        page.wait_for_selector("#robot-gif", timeout=90_000)  # the page refreshes itself
        assert image_loaded(page, "#robot-gif")
        page.screenshot(path=str(tmp_path / "done.png"), full_page=True)
    finally:
        server.kill(signal.SIGTERM)

    shot = Image.open(tmp_path / "instance.png").convert("RGB")
    assert shot.width == 1200 and shot.height >= 900
    assert CRIMSON in {colour for _, colour in shot.getcolors(1 << 20)}  # the map is there
    gif = Image.open(io.BytesIO((tmp_path / "runs" / "1" / "run.gif").read_bytes()))
    assert gif.n_frames > 10

    with sqlite3.connect(tmp_path / "study.sqlite") as db:
        row = db.execute("SELECT completion_code, parameters, completed_at FROM participants "
                         "WHERE external_id = 'browser-1'").fetchone()
        assert row[0] == code and '"STUDY_ID": "s1"' in row[1] and row[2] is not None
        assert db.execute("SELECT COUNT(*) FROM ratings").fetchone()[0] == 18
        assert db.execute("SELECT COUNT(*) FROM questions").fetchone()[0] == 1
        updates = db.execute("SELECT conflict, accepted FROM preferences WHERE source = 'update' "
                             "ORDER BY id").fetchall()
        assert updates == [("hard", 1), ("none", 0), ("soft", 1)]
        assert db.execute("SELECT COUNT(*) FROM attention WHERE correct = 1").fetchone()[0] == 2
        closing = dict(db.execute("SELECT item, answer FROM closing"))
        assert closing == {"overall": "personalized", "liked_questions": "yes",
                           "liked_conflicts": "no"}
        # 1 consent + 1 preference + 9 ratings + 1 question + 3 updates + 3 confirmations
        # + 2 attention checks + 1 closing
        assert db.execute("SELECT COUNT(*) FROM answers").fetchone()[0] == 21
        pages = db.execute("SELECT COUNT(*) FROM pages").fetchone()[0]
        assert pages >= 21
