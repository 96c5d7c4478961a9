"""Calibration: the chi-square maths, and a seeded chi-square test of the physics' slips."""

import json
import math
import subprocess
import sys

import pytest
from navexplain.planning import GridMDP, SlipKind, TransitionModel, parse_map
from navexplain.sim.calibration import (
    ARENA,
    CalibrationError,
    calibrate,
    chi_square_statistic,
    chi_square_survival,
    open_cells,
    regularized_upper_gamma,
)
from navexplain.sim.cli.commands.calibrate import TransitionModelError, parse_model


@pytest.mark.parametrize("statistic", [0.01, 0.5, 1.0, 3.0, 7.5, 20.0, 60.0])
def test_survival_function_matches_closed_forms(statistic):
    x = statistic
    closed_forms = {
        1: math.erfc(math.sqrt(x / 2)),
        2: math.exp(-x / 2),
        3: math.erfc(math.sqrt(x / 2)) + math.sqrt(2 * x / math.pi) * math.exp(-x / 2),
        4: math.exp(-x / 2) * (1 + x / 2),
        6: math.exp(-x / 2) * (1 + x / 2 + x * x / 8),
    }
    for degrees_of_freedom, expected in closed_forms.items():
        assert chi_square_survival(x, degrees_of_freedom) == pytest.approx(expected, rel=1e-9,
                                                                             abs=1e-300)


def test_survival_function_edges():
    assert chi_square_survival(0.0, 4) == 1.0
    assert chi_square_survival(math.inf, 4) == 0.0
    assert regularized_upper_gamma(2.5, 0.0) == 1.0
    with pytest.raises(ValueError, match="needs a > 0 and x >= 0, got a=0, x=1"):
        regularized_upper_gamma(0, 1)
    with pytest.raises(ValueError, match="degrees_of_freedom must be at least 1, got 0"):
        chi_square_survival(1.0, 0)


def test_chi_square_statistic_by_hand():
    assert chi_square_statistic([165, 13, 6, 7, 9], [160, 10, 10, 10, 10]) == pytest.approx(
        25 / 160 + 9 / 10 + 16 / 10 + 9 / 10 + 1 / 10)
    assert chi_square_statistic([5, 0], [5.0, 0.0]) == 0.0
    assert chi_square_statistic([4, 1], [5.0, 0.0]) == math.inf


def test_open_cells(paper_mdp):
    assert open_cells(paper_mdp) == (18,)
    assert open_cells(GridMDP(ARENA)) == (6, 7, 8, 11, 12, 13, 16, 17, 18)


def test_seeded_calibration_fits_the_model_and_has_power():
    result = calibrate(300, seed=2024)
    assert sum(result.observed.values()) == 300
    assert result.disagreements == 0  # the physics realised every draw
    assert result.degrees_of_freedom == 4
    assert result.is_good_fit and result.p_value > 0.001
    # The same counts tested against a wrong model (0.6 success) are rejected.
    wrong = TransitionModel(0.6).outcome_probabilities()
    statistic = chi_square_statistic([result.observed[k] for k in SlipKind],
                                     [300 * wrong[k] for k in SlipKind])
    assert chi_square_survival(statistic, 4) < 0.001


def test_calibration_of_a_skewed_model_with_an_impossible_outcome():
    model = TransitionModel(0.5, stay_weight=3, left_weight=1, right_weight=0, back_weight=1)
    result = calibrate(120, seed=11, transition_model=model)
    assert result.observed[SlipKind.RIGHT] == 0
    assert result.degrees_of_freedom == 3
    assert result.is_good_fit
    document = result.to_dict()
    assert document["expected"]["probabilities"] == {
        "intended": 0.5, "stay": 0.3, "left": 0.1, "right": 0.0, "back": 0.1}
    assert document["expected"]["counts"]["stay"] == 36.0


def test_calibration_is_deterministic():
    first, second = calibrate(20, seed=5), calibrate(20, seed=5)
    assert first.observed == second.observed and first.chi2 == second.chi2


def test_calibration_needs_trials_and_open_cells():
    with pytest.raises(CalibrationError, match="--trials must be at least 1, got 0"):
        calibrate(0, seed=1)
    corridor = parse_map('layout = """\nS . . D\n"""', source="corridor.toml")
    with pytest.raises(CalibrationError, match="has no open cell"):
        calibrate(10, seed=1, grid_map=corridor)


def test_parse_model():
    assert parse_model(0.7, "2:1:1:0") == TransitionModel(0.7, 2, 1, 1, 0)
    with pytest.raises(TransitionModelError, match="expected four numbers STAY:LEFT:RIGHT:BACK"):
        parse_model(0.8, "1:1")
    with pytest.raises(TransitionModelError, match=r"success_probability must be in \(0, 1\]"):
        parse_model(1.5, "1:1:1:1")


def test_calibrate_command_json():
    completed = subprocess.run(
        [sys.executable, "-m", "navexplain", "calibrate", "--trials", "40", "--seed", "3",
         "--json"],
        capture_output=True, text=True, timeout=120, check=False)
    assert completed.returncode == 0, completed.stderr
    document = json.loads(completed.stdout)
    assert document["trials"] == 40
    assert set(document["observed"]) == {"counts", "probabilities"}
    assert set(document["expected"]["counts"]) == {"intended", "stay", "left", "right", "back"}
    assert sum(document["observed"]["counts"].values()) == 40
    assert 0.0 <= document["p_value"] <= 1.0 and document["chi2"] >= 0.0


def test_calibrate_command_rejects_a_bad_split():
    completed = subprocess.run(
        [sys.executable, "-m", "navexplain", "calibrate", "--split", "1:x:1:1"],
        capture_output=True, text=True, timeout=60, check=False)
    assert completed.returncode == 2
    assert completed.stderr.strip().endswith("--split: expected four numbers STAY:LEFT:RIGHT:"
                                             "BACK such as 1:1:1:1, got '1:x:1:1'")
