"""Identification: estimate the transition model of the robot as simulated.

Calibration fits the disturbances to a given model; identification goes the other way. It
runs ``trials`` single-move trials (``navexplain.sim.trials``, seeds ``(seed, 3)``) under a
calibration, optionally on a floor of another friction, and estimates each outcome's
probability by its frequency ``f_k = n_k / N`` with a 95 % Wilson interval. The identified
``TransitionModel`` is

    success_probability = f_intended,   weights (stay, left, right, back) = (f_stay, ...),

so the MDP divides ``1 - f_intended`` in the proportions of the named slips; the share of
``other`` outcomes (which the MDP cannot name) is reported, and by this division spread
over the named slips in proportion.

Model file (TOML; ``--model FILE`` of plan, explain, ask, execute and chat)::

    [transition_model]
    success_probability = 0.78
    split = [0.05, 0.06, 0.05, 0.06]   # stay, left, right, back: relative weights

The optional ``[identification]`` table records how the numbers were measured.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from navexplain.planning import GridMap, TransitionModel
from navexplain.sim.calibration import wilson_interval
from navexplain.sim.disturbances import DisturbanceParameters, read_toml
from navexplain.sim.errors import ModelFileError
from navexplain.sim.output import atomic_write_text
from navexplain.sim.progress import Progress
from navexplain.sim.robot import TIME_STEP
from navexplain.sim.trials import (
    IDENTIFICATION_PURPOSE,
    OUTCOMES,
    check_trials,
    run_trials,
    trial_generator,
)

__all__ = ["Identification", "ModelFileError", "identify", "load_model", "save_model"]

_SPLIT = ("stay", "left", "right", "back")


@dataclass(frozen=True)
class Identification:
    """An identified transition model with its evidence.

    Attributes:
        trials: how many trials.
        counts: outcome label -> count.
        friction: the floor friction the trials ran on (None: the scene's 1.0).
        noise_scale: the disturbances' scale.
        contacts: trials whose bumper touched an obstacle or a wall.
        simulated_time, wall_seconds: of all trials.
    """

    trials: int
    counts: Mapping[str, int]
    friction: float | None
    noise_scale: float
    contacts: int
    simulated_time: float
    wall_seconds: float

    @property
    def frequencies(self) -> dict[str, float]:
        """Outcome label -> observed frequency."""
        return {label: count / self.trials for label, count in self.counts.items()}

    @property
    def intervals(self) -> dict[str, tuple[float, float]]:
        """Outcome label -> the 95 % Wilson interval of its probability."""
        return {label: wilson_interval(count, self.trials)
                for label, count in self.counts.items()}

    @property
    def model(self) -> TransitionModel:
        """The identified model (see the module docstring).

        Raises:
            ModelFileError: when no trial reached its intended cell (no model has p = 0).
        """
        frequencies = self.frequencies
        if frequencies["intended"] == 0:
            raise ModelFileError("no trial reached its intended cell: the robot as simulated "
                                 "has no transition model an MDP can use (success "
                                 "probability 0); lower --noise-scale or raise --friction")
        weights = [frequencies[label] for label in _SPLIT]
        if sum(weights) == 0:
            weights = [1.0] * 4  # every trial succeeded: the split does not matter
        return TransitionModel(frequencies["intended"], *weights)

    def to_dict(self) -> dict:
        """Counts, frequencies, intervals, the model, and the trials' conditions."""
        model = self.model
        return {
            "trials": self.trials,
            "observed": dict(self.counts),
            "probabilities": {label: round(value, 6)
                              for label, value in self.frequencies.items()},
            "interval_95": {label: [round(low, 6), round(high, 6)]
                            for label, (low, high) in self.intervals.items()},
            "transition_model": _model_table(model),
            "friction": self.friction,
            "noise_scale": self.noise_scale,
            "contacts": self.contacts,
            "simulated_time": round(self.simulated_time, 4),
            "wall_seconds": round(self.wall_seconds, 3),
        }


def _model_table(model: TransitionModel) -> dict:
    return {"success_probability": round(model.success_probability, 6),
            "split": [round(weight, 6) for weight in (model.stay_weight, model.left_weight,
                                                      model.right_weight, model.back_weight)]}


def identify(trials: int, seed: int, parameters: DisturbanceParameters,
             friction: float | None = None, noise_scale: float = 1.0,
             grid_map: GridMap | None = None, time_step: float = TIME_STEP,
             progress: Progress | None = None) -> Identification:
    """Estimate the simulated robot's transition model from ``trials`` trials.

    Raises:
        TrialError: for a bad count or seed, or a map without start cells.
    """
    check_trials(trials, seed)
    run = run_trials(trials, trial_generator(seed, IDENTIFICATION_PURPOSE), parameters,
                     grid_map, noise_scale, friction, time_step, progress=progress,
                     label="identification trials")
    return Identification(trials, run.counts(), friction, noise_scale,
                          sum(record.contact for record in run.records), run.simulated_time,
                          run.wall_seconds)


def save_model(identification: Identification, path: str | Path, note: str = "") -> None:
    """Write the identified model as a model file (atomically)."""
    model = _model_table(identification.model)
    frequencies = identification.frequencies
    lines = [
        "# navexplain transition model, identified from the simulated robot "
        "(navexplain identify)",
        "[transition_model]",
        f"success_probability = {model['success_probability']!r}",
        f"split = [{', '.join(repr(weight) for weight in model['split'])}]  "
        "# stay, left, right, back: relative weights",
        "",
        "[identification]",
        f"trials = {identification.trials}",
        f"friction = {'1.0' if identification.friction is None else repr(identification.friction)}",
        f"noise_scale = {identification.noise_scale!r}",
        f"other = {round(frequencies['other'], 6)!r}  # share of outcomes the MDP cannot name",
    ]
    if note:
        lines.append(f"source = {note!r}".replace("'", '"'))
    lines += [f"{label}_interval_95 = [{low:.6f}, {high:.6f}]"
              for label, (low, high) in identification.intervals.items() if label in OUTCOMES]
    atomic_write_text(Path(path), "\n".join(lines) + "\n")


def load_model(path: str | Path) -> TransitionModel:
    """Read a model file's ``[transition_model]``.

    Raises:
        ModelFileError: naming the file and what is wrong with it.
    """
    source = Path(path)
    document = read_toml(source, ModelFileError, "model file",
                         "'navexplain identify --out FILE'")
    table = document.get("transition_model")
    if not isinstance(table, dict):
        raise ModelFileError(f"--model: '{source}' has no [transition_model] table")
    split = table.get("split", [1.0, 1.0, 1.0, 1.0])
    probability = table.get("success_probability")
    numbers = isinstance(split, list) and len(split) == 4 and all(
        isinstance(value, int | float) and not isinstance(value, bool) for value in split)
    if not numbers or not isinstance(probability, int | float) or isinstance(probability, bool):
        raise ModelFileError(f"--model: '{source}' needs success_probability = P and split = "
                             "[STAY, LEFT, RIGHT, BACK] as numbers")
    try:
        return TransitionModel(float(probability), *(float(value) for value in split))
    except ValueError as error:
        raise ModelFileError(f"--model: '{source}': {error}") from None
