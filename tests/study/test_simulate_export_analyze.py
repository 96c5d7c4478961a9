"""`study simulate` with 50 bots at concurrency 10 against a real server, then `study
export` and `study analyze` on what they left, all as a user runs them."""

from __future__ import annotations

import csv
import json
import signal
import sqlite3
import subprocess
import sys

from navexplain.sim.study.export import COLUMNS
from PIL import Image

from tests.study.conftest import start_server


def navexplain(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "navexplain", *args], capture_output=True,
                          text=True, timeout=300)


def test_fifty_bots_then_export_and_analyze(tmp_path):
    db = tmp_path / "study.sqlite"
    server = start_server(db, "--no-gif")
    try:
        done = navexplain("study", "simulate", "--url", server.url, "--participants", "50",
                          "--concurrency", "10", "--seed", "3", "--json")
        assert done.returncode == 0, done.stderr
        result = json.loads(done.stdout)
    finally:
        server.kill(signal.SIGTERM)
    assert result["completed"] == 50 and result["errors"] == 0
    assert result["latency_p95"] > 0 and result["pages_per_second"] > 0
    print(f"50 bots at concurrency 10: {result['pages_per_second']:.0f} pages/s, p95 "
          f"{1000 * result['latency_p95']:.0f} ms")
    with sqlite3.connect(db) as connection:
        answers = connection.execute("SELECT COUNT(*) FROM answers").fetchone()[0]
        finished = connection.execute(
            "SELECT COUNT(*) FROM participants WHERE completed_at IS NOT NULL").fetchone()[0]
        ratings = connection.execute("SELECT COUNT(*) FROM ratings").fetchone()[0]
    assert answers == result["acknowledged"]  # every acknowledged answer is in the file
    assert finished == 50 and ratings == 50 * 9 * 2

    out = tmp_path / "study.csv"
    exported = navexplain("study", "export", "--db", str(db), "--csv", str(out), "--json")
    assert exported.returncode == 0, exported.stderr
    table = json.loads(exported.stdout)["table_one"]
    assert sum(table["objective"].values()) == 50
    assert set(table["corpus"]) <= {"egocentric", "landmark", "concrete"}
    with out.open() as handle:
        rows = list(csv.DictReader(handle))
    assert tuple(rows[0]) == COLUMNS and len(rows) == 900
    assert {row["explanation"] for row in rows} == {"personalized", "basic"}

    analysed = navexplain("study", "analyze", str(out), "--json", "--plots",
                          str(tmp_path / "plots"))
    assert analysed.returncode == 0, analysed.stderr
    report = json.loads(analysed.stdout)
    excluded = {row["participant"] for row in rows if row["attention_ok"] == "0"}
    assert report["excluded"]["participants"] == sorted(excluded)
    assert report["participants"] == 50 - len(excluded)
    kept = [row for row in rows if row["participant"] not in excluded]
    assert report["understanding"]["n_blocks"] == len(kept) // 2
    personalized = [row for row in kept if row["explanation"] == "personalized"]
    chosen = sum(int(row["preferred"]) for row in personalized)
    assert report["choice_per_instance"]["personalized_share"] == chosen / len(personalized)
    for key in ("shapiro_w", "shapiro_p", "friedman_q", "friedman_p", "n_blocks", "mean", "sd"):
        assert key in report["satisfaction"]
    for path in report["plots"]:
        with Image.open(path) as figure:
            assert figure.format == "PNG" and figure.width > 300
    text = navexplain("study", "analyze", str(out))
    assert f"{len(excluded)} excluded for failing an attention check" in text.stdout or (
        not excluded and "none failed an attention check" in text.stdout)
