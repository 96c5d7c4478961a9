"""Identification: the simulated robot's transition model, estimated with intervals; --model."""

import json
import subprocess
import sys

import pytest
from navexplain.sim.disturbances import DisturbanceParameters
from navexplain.sim.identification import ModelFileError, identify, load_model, save_model


@pytest.fixture(scope="module")
def known():
    """A known setting: traction losses on a fifth of the moves, nothing else."""
    parameters = DisturbanceParameters().with_rates(0.2, 0.0, 0.0, 0.0)
    return identify(600, 2, parameters)


def test_identification_recovers_a_known_setting_within_its_interval(known):
    intervals = known.intervals
    # a traction loss makes the robot stay in all but a few of its moves
    assert intervals["stay"][0] <= 0.2 <= intervals["stay"][1]
    assert intervals["intended"][0] <= 0.8 <= intervals["intended"][1]
    assert known.counts["left"] == known.counts["right"] == known.counts["back"] == 0
    model = known.model
    assert model.success_probability == known.counts["intended"] / 600
    assert model.left_weight == model.right_weight == model.back_weight == 0.0


def test_the_model_file_round_trips(known, tmp_path):
    save_model(known, tmp_path / "model.toml")
    loaded, model = load_model(tmp_path / "model.toml"), known.model
    assert loaded.success_probability == pytest.approx(model.success_probability, abs=1e-6)
    assert loaded.stay_weight == pytest.approx(model.stay_weight, abs=1e-6)
    (tmp_path / "bad.toml").write_text("[transition_model]\nsuccess_probability = 2\n")
    with pytest.raises(ModelFileError, match="success_probability must be in"):
        load_model(tmp_path / "bad.toml")
    with pytest.raises(ModelFileError, match="no model file"):
        load_model(tmp_path / "missing.toml")


def _navexplain(*arguments):
    return subprocess.run([sys.executable, "-m", "navexplain", *arguments],
                          capture_output=True, text=True, timeout=300, check=False)


def test_identify_writes_a_model_that_plan_and_explain_use(tmp_path):
    model_file = tmp_path / "slippery.toml"
    completed = _navexplain("identify", "--trials", "300", "--friction", "0.3", "--out",
                            str(model_file), "--json")
    assert completed.returncode == 0, completed.stderr
    document = json.loads(completed.stdout)
    assert document["trials"] == sum(document["observed"].values()) == 300
    assert document["friction"] == 0.3
    for label, (low, high) in document["interval_95"].items():
        assert low <= document["probabilities"][label] <= high
    identified = load_model(model_file)
    assert identified.success_probability == document["transition_model"][
        "success_probability"]
    # on a slippery floor a shove carries the robot further: often past its neighbours
    assert document["probabilities"]["other"] > 0.05
    assert "identification trials 300/300" in completed.stderr
    default = json.loads(_navexplain("plan", "paper", "--json").stdout)
    identified_plan = json.loads(_navexplain("plan", "paper", "--json", "--model",
                                             str(model_file)).stdout)
    assert identified_plan["expected_steps"] != default["expected_steps"]
    poor = tmp_path / "poor.toml"
    poor.write_text("[transition_model]\nsuccess_probability = 0.6\nsplit = [1, 1, 1, 1]\n")
    slippery = json.loads(_navexplain("plan", "paper", "--json", "--model", str(poor)).stdout)
    assert slippery["expected_steps"] > default["expected_steps"] + 2
    again = _navexplain("identify", "--trials", "10", "--out", str(model_file))
    assert again.returncode == 2 and "exists; pass --force" in again.stderr


def test_a_bad_model_file_is_one_line_and_exit_2(tmp_path):
    (tmp_path / "bad.toml").write_text("not toml [")
    for command in (["plan", "paper"], ["explain", "paper"], ["execute", "paper", "--no-gif"]):
        completed = _navexplain(*command, "--model", str(tmp_path / "bad.toml"))
        assert completed.returncode == 2, command
        assert completed.stderr.count("\n") == 1 and "cannot read model file" in completed.stderr
