"""`study analyze` against values computed by hand, and against the paper's chi-squares."""

from __future__ import annotations

import csv
import json
import math
import subprocess
import sys

import numpy as np
import pytest
from navexplain.sim.study.analysis import analyze_csv, choice_test, friedman
from navexplain.sim.study.export import COLUMNS
from scipy import stats


def test_the_papers_chi_squares():
    per_instance, overall = choice_test(451, 792), choice_test(81, 88)
    # (451 - 396)^2 / 396 * 2 = 6050 / 396 and (81 - 44)^2 / 44 * 2 = 2738 / 44
    assert per_instance["chi2"] == pytest.approx(6050 / 396) and round(per_instance["chi2"], 3) \
        == 15.278
    assert overall["chi2"] == pytest.approx(2738 / 44) and round(overall["chi2"], 2) == 62.23
    assert per_instance["p_value"] == pytest.approx(9.29e-5, rel=0.01)  # paper: p <= 0.000093
    assert per_instance["personalized_share"] == pytest.approx(0.5694, abs=1e-4)  # 56.95 %
    assert overall["personalized_share"] == pytest.approx(0.9205, abs=1e-4)  # 92.05 %


def test_friedman_for_two_types_by_hand():
    # Blocks (personalized, basic): 3 favour personalized, 1 basic, 2 tied.
    table = np.array([[5, 3], [4, 2], [3, 1], [2, 4], [3, 3], [5, 5]])
    # Ranks: R_personalized = 2+2+2+1+1.5+1.5 = 10, R_basic = 1+1+1+2+1.5+1.5 = 8; n = 6,
    # k = 2: 12/(6*2*3) * (100 + 64) - 3*6*3 = 164/3 - 54 = 2/3; two tied blocks of t = 2
    # give C = 1 - 2*(8 - 2)/(6*2*3) = 2/3; Q = (2/3)/(2/3) = 1 = (3 - 1)^2 / (3 + 1).
    q, p = friedman(table)
    assert q == pytest.approx(1.0)
    assert p == pytest.approx(stats.chi2.sf(1.0, 1)) and p == pytest.approx(0.3173, abs=1e-4)
    assert friedman(np.array([[3, 3], [4, 4]])) == (None, None)  # every block tied


def test_friedman_agrees_with_scipy_for_three_treatments():
    draws = np.random.default_rng(5).integers(1, 6, size=(40, 3))
    expected = stats.friedmanchisquare(*draws.T)
    q, p = friedman(draws)
    assert q == pytest.approx(expected.statistic) and p == pytest.approx(expected.pvalue)


def write_csv(path, blocks, overall, attention, updates):
    """blocks: participant -> [(instance, (u_p, s_p), (u_b, s_b), personalized chosen)]."""
    with path.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=COLUMNS)
        writer.writeheader()
        for participant, rows in blocks.items():
            for order, (instance, mine, basic, chosen) in enumerate(rows, 1):
                for kind, (understanding, satisfaction) in (("personalized", mine),
                                                            ("basic", basic)):
                    writer.writerow({
                        "participant": participant, "instance": instance, "map": "warehouse",
                        "explanation": kind, "understanding": understanding,
                        "satisfaction": satisfaction,
                        "preferred": int(chosen == (kind == "personalized")),
                        "updates": updates[participant][order - 1],
                        "overall_preferred": overall[participant],
                        "attention_ok": attention[participant], "objective": "shortest",
                        "locality": "global", "specificity": "all", "corpus": "concrete",
                        "position": "A", "order": order, "completed": 1})


def test_a_small_csv_by_hand(tmp_path):
    path = tmp_path / "small.csv"
    write_csv(path, {
        "p1": [("a", (5, 5), (4, 3), True), ("b", (4, 4), (4, 2), True)],
        "p2": [("a", (3, 2), (3, 4), False), ("b", (5, 4), (2, 4), True)],
        "p3": [("a", (1, 1), (5, 5), False), ("b", (1, 1), (5, 5), False)],  # inattentive
    }, overall={"p1": "personalized", "p2": "basic", "p3": "basic"},
        attention={"p1": 1, "p2": 1, "p3": 0}, updates={"p1": [2, 1], "p2": [0, 0],
                                                        "p3": [4, 0]})
    result = analyze_csv(path)
    assert result["excluded"]["participants"] == ["p3"] and result["participants"] == 2
    understanding, satisfaction = result["understanding"], result["satisfaction"]
    assert understanding["n_blocks"] == 4
    # understanding pairs (5,4) (4,4) (3,3) (5,2): 2 untied, both for personalized: Q = 2
    assert understanding["friedman_q"] == pytest.approx(2.0)
    # satisfaction pairs (5,3) (4,2) (2,4) (4,4): 2 for, 1 against: Q = 1/3
    assert satisfaction["friedman_q"] == pytest.approx(1 / 3)
    assert understanding["mean"] == {"personalized": 4.25, "basic": 3.25}
    assert understanding["sd"]["personalized"] == pytest.approx(math.sqrt(2.75 / 3))
    w, p = stats.shapiro([5, 4, 4, 4, 3, 3, 5, 2])
    assert understanding["shapiro_w"] == pytest.approx(w) and understanding["shapiro_p"] == \
        pytest.approx(p)
    # choices: personalized 3 of 4: chi2 = (3-2)^2/2 * 2 = 1; overall 1 of 2: chi2 = 0
    assert result["choice_per_instance"]["chi2"] == pytest.approx(1.0)
    assert result["choice_per_instance"]["personalized_share"] == 0.75
    assert result["choice_overall"]["chi2"] == pytest.approx(0.0)
    assert result["updates"] == {"total": 3, "never_updated": 1, "updated_at_least_once": 1,
                                 "share_updated": 0.5, "users_by_updates": {"0": 1, "3": 1},
                                 "per_participant": {"p1": 3, "p2": 0}}


def test_the_command_reports_and_refuses_bad_files(tmp_path):
    path = tmp_path / "small.csv"
    write_csv(path, {"p1": [("a", (5, 5), (4, 3), True), ("b", (4, 4), (4, 2), True)],
                     "p2": [("a", (3, 2), (3, 4), False), ("b", (5, 4), (2, 4), True)]},
              overall={"p1": "personalized", "p2": "personalized"},
              attention={"p1": 1, "p2": 1}, updates={"p1": [0, 0], "p2": [1, 0]})
    run = subprocess.run([sys.executable, "-m", "navexplain", "study", "analyze", str(path),
                          "--json"], capture_output=True, text=True, timeout=60)
    assert run.returncode == 0, run.stderr
    keys = json.loads(run.stdout)
    assert {"understanding", "satisfaction", "choice_per_instance", "choice_overall",
            "updates"} <= set(keys)
    assert keys["choice_overall"]["chi2"] == pytest.approx(2.0)  # 2 of 2: (2-1)^2/1 * 2
    bad = tmp_path / "bad.csv"
    bad.write_text("participant,instance\np1,a\n")
    run = subprocess.run([sys.executable, "-m", "navexplain", "study", "analyze", str(bad)],
                         capture_output=True, text=True, timeout=60)
    assert run.returncode == 2 and len(run.stderr.strip().splitlines()) == 1
    assert "missing column(s) explanation" in run.stderr
    path.write_text(path.read_text().replace(",5,5,", ",9,5,", 1))
    run = subprocess.run([sys.executable, "-m", "navexplain", "study", "analyze", str(path)],
                         capture_output=True, text=True, timeout=60)
    assert run.returncode == 2 and "small.csv:2:" in run.stderr and "1 to 5" in run.stderr
