"""Calibration: the chi-square maths, the shipped calibration against fresh seeds, the fit."""

import json
import math
import subprocess
import sys
from dataclasses import replace

import pytest
from navexplain.planning import GridMDP, TransitionModel
from navexplain.sim.calibration import (
    SIGNIFICANCE,
    GroupTest,
    chi_square_statistic,
    chi_square_survival,
    fit,
    model_probabilities,
    regularized_upper_gamma,
    validate,
    wilson_interval,
)
from navexplain.sim.cli.commands.calibrate import TransitionModelError, parse_model
from navexplain.sim.disturbances import (
    CalibrationFileError,
    DisturbanceParameters,
    load_parameters,
    save_parameters,
)
from navexplain.sim.trials import (
    ARENA,
    FIT_PURPOSE,
    VALIDATION_PURPOSE,
    TrialError,
    edge_cells,
    open_cells,
    run_trials,
    trial_generator,
)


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


def test_wilson_interval_by_hand():
    low, high = wilson_interval(50, 1000)
    # p = 0.05, n = 1000, z = 1.96: the textbook 0.0381 .. 0.0654
    assert (round(low, 4), round(high, 4)) == (0.0381, 0.0653)
    assert wilson_interval(1000, 1000)[1] == 1.0


def test_start_cells_of_the_arena():
    mdp = GridMDP(ARENA)
    assert open_cells(mdp) and edge_cells(mdp)
    assert not set(open_cells(mdp)) & set(edge_cells(mdp))
    assert mdp.destination not in open_cells(mdp) + edge_cells(mdp)
    # row 2, col 2 is an obstacle: its neighbours 8, 13, 15 and 20 are edge cells
    assert {8, 13, 15, 20} <= set(edge_cells(mdp)) and 7 in open_cells(mdp)


def test_fit_and_validation_never_share_a_seed():
    fitting = trial_generator(0, FIT_PURPOSE).random(5)
    validating = trial_generator(0, VALIDATION_PURPOSE).random(5)
    assert not set(fitting) & set(validating)


@pytest.fixture(scope="module")
def shipped_validation():
    """2000 fresh-seed trials of the shipped calibration (about 30 s of CPU)."""
    return validate(2000, 0, load_parameters())


def test_the_shipped_calibration_passes_on_2000_fresh_trials(shipped_validation):
    result = shipped_validation
    assert result.overall.p_value > 0.01, result.to_dict()
    assert result.overall.other_share < 0.01
    assert set(result.groups) == {"open", "edge"}
    assert result.groups["open"].trials == result.groups["edge"].trials == 1000
    # open cells touch something only after a shove into a diagonal obstacle's corner
    assert result.groups["open"].contacts < 10 < result.groups["edge"].contacts
    for label, (low, high) in result.overall.intervals.items():
        if label != "other":
            assert low <= result.overall.expected[label] <= high, label


def test_the_same_trials_reject_a_model_they_do_not_follow(shipped_validation):
    # the chi-square test can fail: the same counts against success 0.75
    wrong = {label: p for label, p in model_probabilities(TransitionModel(0.75)).items()}
    observed = shipped_validation.overall.observed
    statistic = chi_square_statistic([observed[k] for k in wrong if k != "other"],
                                     [2000 * wrong[k] for k in wrong if k != "other"])
    assert chi_square_survival(statistic, 4) < SIGNIFICANCE


def test_noise_scale_moves_the_outcomes():
    parameters = load_parameters()
    quiet = validate(60, 5, parameters, noise_scale=0.0)
    assert quiet.overall.observed["intended"] == 60
    doubled = validate(400, 5, parameters, noise_scale=2.0)
    intended = doubled.overall.observed["intended"] / 400
    assert intended < 0.72  # the fitted 0.8 falls clearly
    assert not doubled.is_good_fit


def test_fit_reaches_a_skewed_model_and_validates():
    model = TransitionModel(0.65, 2.0, 1.0, 0.0, 1.0)
    fitted = fit(model, 3, load_parameters(), trials=250)
    assert fitted.parameters.push.right_rate == 0.0
    assert fitted.parameters.model == model
    result = validate(400, 3, fitted.parameters)
    assert result.overall.observed["right"] == 0
    assert result.overall.p_value > SIGNIFICANCE, result.to_dict()


def test_a_fit_needs_one_trial_per_incident():
    with pytest.raises(TrialError, match="--fit-trials must be at least 5, got 4"):
        fit(TransitionModel(), 0, load_parameters(), trials=4)


def test_a_fit_beyond_what_the_disturbances_can_do_is_refused():
    # shoves too weak to cross a cell boundary cannot make half the moves end left
    weak = load_parameters()
    weak = replace(weak, push=replace(weak.push, side_impulse=(1.0, 1.2)))
    with pytest.raises(TrialError, match=r"reach success probability 0\.5 with that split: no "
                                         r"incident makes 'left' often enough"):
        fit(TransitionModel(0.5, 0.0, 1.0, 0.0, 0.0), 0, weak, trials=60)


def test_calibration_file_round_trip_and_errors(tmp_path):
    parameters = load_parameters()
    assert parameters.model == TransitionModel()
    save_parameters(parameters, tmp_path / "copy.toml")
    again = load_parameters(tmp_path / "copy.toml")
    assert again.rates == parameters.rates and again.push == parameters.push
    (tmp_path / "bad.toml").write_text("[push]\nleft_rate = 0.1\n")
    with pytest.raises(CalibrationFileError, match=r"has no \[traction_loss\] section"):
        load_parameters(tmp_path / "bad.toml")
    (tmp_path / "negative.toml").write_text(
        (tmp_path / "copy.toml").read_text().replace("window = 0.3", "window = -1"))
    with pytest.raises(CalibrationFileError, match=r"\[push\] window must be a non-negative"):
        load_parameters(tmp_path / "negative.toml")
    with pytest.raises(CalibrationFileError, match="no calibration file"):
        load_parameters(tmp_path / "missing.toml")


def test_trials_count_contacts_per_group():
    run = run_trials(40, trial_generator(9, VALIDATION_PURPOSE), DisturbanceParameters())
    test = GroupTest.of(run, model_probabilities(TransitionModel()), "edge")
    assert test.trials == 20
    assert test.contacts == sum(record.contact for record in run.records
                                if record.group == "edge")


def test_parse_model():
    assert parse_model(0.7, "2:1:1:0") == TransitionModel(0.7, 2, 1, 1, 0)
    with pytest.raises(TransitionModelError, match="expected four numbers"):
        parse_model(0.8, "1:1")
    with pytest.raises(TransitionModelError, match="success_probability must be in"):
        parse_model(1.5, "1:1:1:1")


def _calibrate(*arguments):
    return subprocess.run([sys.executable, "-m", "navexplain", "calibrate", *arguments],
                          capture_output=True, text=True, timeout=300, check=False)


def test_calibrate_command_json():
    completed = _calibrate("--trials", "100", "--seed", "4", "--json")
    assert completed.returncode in (0, 1), completed.stderr
    document = json.loads(completed.stdout)
    for key in ("trials", "observed", "expected", "chi2", "p_value", "noise_scale",
                "contacts", "groups", "interval_95"):
        assert key in document
    outcomes = {"intended", "stay", "left", "right", "back", "other"}
    assert set(document["observed"]) == set(document["expected"]) == {"counts", "probabilities"}
    assert set(document["observed"]["counts"]) == set(document["expected"]["counts"]) == outcomes
    assert document["trials"] == sum(document["observed"]["counts"].values()) == 100
    assert sum(document["expected"]["probabilities"].values()) == pytest.approx(1.0)
    assert set(document["groups"]) == {"open", "edge"}
    assert document["contacts"] == document["groups"]["edge"]["contacts"]
    assert completed.returncode == (0 if document["good_fit"] else 1)
    assert "validation trials 100/100" in completed.stderr


def test_calibrate_exits_1_on_a_bad_fit():
    completed = _calibrate("--trials", "200", "--noise-scale", "2")
    assert completed.returncode == 1, completed.stdout
    assert "BAD FIT" in completed.stdout


def test_calibrate_fit_writes_the_file(tmp_path):
    target = tmp_path / "fitted.toml"
    completed = _calibrate("--fit", "--fit-trials", "100", "--trials", "50", "--params",
                           str(target), "--success-probability", "0.9")
    assert completed.returncode in (0, 1), completed.stderr
    assert "fitting trials 100/100" in completed.stderr
    assert load_parameters(target).model == TransitionModel(0.9)
    again = _calibrate("--fit", "--params", str(target))
    assert again.returncode == 2 and "exists; pass --force" in again.stderr


@pytest.mark.parametrize("arguments, message", [
    (["--fit"], "--fit needs --params FILE"),
    (["--split", "1:1"], "expected four numbers"),
    (["--trials", "0"], "--trials must be at least 1"),
    (["--params", "/nonexistent/x.toml"], "no calibration file"),
    (["--noise-scale", "x"], "expected a number at least 0"),
])
def test_calibrate_rejects_bad_input_in_one_line(arguments, message):
    completed = _calibrate(*arguments)
    assert completed.returncode == 2
    assert completed.stderr.count("\n") == 1 and message in completed.stderr
