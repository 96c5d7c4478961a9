"""Calibration: do the simulator's disturbances make the robot slip as the MDP says?

Validation (``validate``, plain ``navexplain calibrate``):
    ``trials`` single-move trials (``navexplain.sim.trials``), alternating between open
    start cells and cells next to obstacles and walls, on seeds never used by a fit
    (``SeedSequence((seed, 2))``; the fit draws from ``(seed, 1)``). The outcome of each is
    read from the pose. Observed counts ``O_k`` of the MDP's outcome kinds ``k`` (intended,
    stay, left, right, back) with model probability ``p_k > 0`` are compared with the
    expected counts ``E_k = trials * p_k`` by Pearson's chi-square test,

        chi2 = sum_k (O_k - E_k)^2 / E_k,   df = (number of kinds) - 1,
        p-value = Q(df / 2, chi2 / 2),

    where ``Q`` is the regularized upper incomplete gamma function (the chi-square survival
    function; Numerical Recipes, 3rd ed., section 6.2: series below ``a + 1``, Lentz's
    continued fraction above). Outcomes the MDP has no name for (``other``: a diagonal
    cell, two cells away) have no expected count: they are missing from the named kinds'
    counts, which the test sees, and their share must stay at most ``OTHER_LIMIT``. Each
    observed count gets a 95 % Wilson score interval. The fit is bad when the p-value is
    below ``SIGNIFICANCE`` or ``other`` exceeds ``OTHER_LIMIT``; the open and edge groups
    are also tested on their own.

Fitting (``fit``, ``navexplain calibrate --fit``):
    A move meets at most one incident (``DisturbanceParameters.sample``), so the outcome
    probabilities are linear in the incidents' rates ``r_i``:

        P(j) = M_0[j] + sum_i r_i (M_i[j] - M_0[j]),

    where ``M_i[j]`` is the probability of outcome ``j`` given incident ``i`` (0: none,
    then traction loss, push left, push right, push back). The fit measures ``M`` in
    trials with forced incidents (round robin over the five), then solves the four
    equations ``P(j) = p_j`` (stay, left, right, back) for the rates, non-negative
    (an active-set least-squares solve). One batch of trials, one solve: no rounds.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from navexplain.planning import GridMap, TransitionModel
from navexplain.sim.disturbances import INCIDENTS, DisturbanceParameters
from navexplain.sim.progress import Progress
from navexplain.sim.robot import TIME_STEP
from navexplain.sim.trials import (
    FIT_PURPOSE,
    GROUPS,
    OUTCOMES,
    VALIDATION_PURPOSE,
    TrialError,
    TrialRun,
    check_trials,
    run_trials,
    trial_generator,
)

__all__ = [
    "FIT_TRIALS",
    "OTHER_LIMIT",
    "SIGNIFICANCE",
    "CalibrationError",
    "CalibrationResult",
    "FitResult",
    "GroupTest",
    "chi_square_statistic",
    "chi_square_survival",
    "fit",
    "model_probabilities",
    "regularized_upper_gamma",
    "validate",
    "wilson_interval",
]

#: Below this p-value the physics do not fit the model.
SIGNIFICANCE = 0.001
#: The largest share of ``other`` outcomes a good fit may have.
OTHER_LIMIT = 0.01
#: The normal quantile of a two-sided 95 % interval.
Z_95 = 1.959963984540054
#: Trials of a fit: 500 per forced incident.
FIT_TRIALS = 2500
#: The largest miss of a fitted outcome probability the fit's solve may leave.
_FIT_TOLERANCE = 0.005
#: The incidents, in the order of ``DisturbanceParameters.rates``, and the outcome each aims at.
_INCIDENT_OUTCOMES = ("stay", "left", "right", "back")

_ITERATIONS, _EPSILON, _TINY = 500, 1e-15, 1e-300

CalibrationError = TrialError


def regularized_upper_gamma(a: float, x: float) -> float:
    """``Q(a, x) = Gamma(a, x) / Gamma(a)``, for ``a > 0`` and ``x >= 0``.

    Example:
        >>> round(regularized_upper_gamma(1.0, 2.0), 12) == round(math.exp(-2.0), 12)
        True

    Raises:
        ValueError: when ``a <= 0`` or ``x < 0``.
    """
    if a <= 0 or x < 0:
        raise ValueError(f"Q(a, x) needs a > 0 and x >= 0, got a={a}, x={x}")
    if x == 0:
        return 1.0
    log_prefactor = -x + a * math.log(x) - math.lgamma(a)
    if x < a + 1:  # the series of the lower function P converges fast here
        term = total = 1.0 / a
        denominator = a
        for _ in range(_ITERATIONS):
            denominator += 1
            term *= x / denominator
            total += term
            if abs(term) < abs(total) * _EPSILON:
                break
        return max(0.0, 1.0 - total * math.exp(log_prefactor))
    # Lentz's method on the continued fraction of Q.
    b = x + 1 - a
    c = 1 / _TINY
    d = 1 / b
    fraction = d
    for index in range(1, _ITERATIONS):
        coefficient = -index * (index - a)
        b += 2
        d = coefficient * d + b
        d = _TINY if abs(d) < _TINY else d
        c = b + coefficient / c
        c = _TINY if abs(c) < _TINY else c
        d = 1 / d
        change = d * c
        fraction *= change
        if abs(change - 1) < _EPSILON:
            break
    return math.exp(log_prefactor) * fraction


def chi_square_survival(statistic: float, degrees_of_freedom: int) -> float:
    """``P(X >= statistic)`` for ``X`` chi-square distributed: ``Q(df / 2, statistic / 2)``.

    Example:
        >>> round(chi_square_survival(3.841458820694124, 1), 6)
        0.05
    """
    if degrees_of_freedom < 1:
        raise ValueError(f"degrees_of_freedom must be at least 1, got {degrees_of_freedom}")
    if math.isinf(statistic):
        return 0.0
    return regularized_upper_gamma(degrees_of_freedom / 2, max(statistic, 0.0) / 2)


def chi_square_statistic(observed: Sequence[int], expected: Sequence[float]) -> float:
    """Pearson's ``sum (O - E)^2 / E``; infinite when a count falls where ``E`` is 0."""
    statistic = 0.0
    for count, mean in zip(observed, expected, strict=True):
        if mean > 0:
            statistic += (count - mean) ** 2 / mean
        elif count > 0:
            return math.inf
    return statistic


def wilson_interval(count: int, trials: int, z: float = Z_95) -> tuple[float, float]:
    """The Wilson score interval of a proportion ``count / trials``, as ``(low, high)``.

    ``(p + z^2 / 2n -+ z sqrt(p (1 - p) / n + z^2 / 4n^2)) / (1 + z^2 / n)``; unlike the
    normal approximation it stays inside [0, 1] and is sound for counts near 0.

    Example:
        >>> [round(bound, 4) for bound in wilson_interval(0, 100)]
        [0.0, 0.037]
    """
    if trials < 1:
        raise ValueError(f"an interval needs at least one trial, got {trials}")
    share = count / trials
    z2 = z * z
    centre = share + z2 / (2 * trials)
    half = z * math.sqrt(share * (1 - share) / trials + z2 / (4 * trials * trials))
    scale = 1 + z2 / trials
    return max(0.0, (centre - half) / scale), min(1.0, (centre + half) / scale)


def model_probabilities(model: TransitionModel) -> dict[str, float]:
    """Outcome label -> the model's probability (``other``: 0)."""
    probabilities = {slip.value: p for slip, p in model.outcome_probabilities().items()}
    return {label: probabilities.get(label, 0.0) for label in OUTCOMES}


@dataclass(frozen=True)
class GroupTest:
    """The chi-square test of one group of trials (all, open or edge).

    Attributes:
        trials: how many trials.
        observed: outcome label -> count.
        probabilities: outcome label -> the model's probability.
        chi2, degrees_of_freedom, p_value: Pearson's test over the named kinds.
        contacts: trials in which the bumper touched an obstacle or a wall.
    """

    trials: int
    observed: Mapping[str, int]
    probabilities: Mapping[str, float]
    chi2: float
    degrees_of_freedom: int
    p_value: float
    contacts: int

    @classmethod
    def of(cls, run: TrialRun, probabilities: Mapping[str, float],
           group: str | None = None) -> GroupTest:
        """The test of ``run``'s trials in ``group`` (all when None)."""
        observed = run.counts(group)
        trials = sum(observed.values())
        named = [label for label in OUTCOMES if label != "other"
                 and (probabilities[label] > 0 or observed[label] > 0)]
        chi2 = chi_square_statistic([observed[label] for label in named],
                                    [trials * probabilities[label] for label in named])
        degrees = sum(probabilities[label] > 0 for label in OUTCOMES) - 1
        p_value = (chi_square_survival(chi2, degrees) if degrees
                   else 1.0 if chi2 == 0 else 0.0)
        contacts = sum(record.contact for record in run.records
                       if group is None or record.group == group)
        return cls(trials, observed, dict(probabilities), chi2, degrees, p_value, contacts)

    @property
    def expected(self) -> dict[str, float]:
        """Outcome label -> expected count, ``trials * probability``."""
        return {label: self.trials * p for label, p in self.probabilities.items()}

    @property
    def intervals(self) -> dict[str, tuple[float, float]]:
        """Outcome label -> the 95 % Wilson interval of its count."""
        return {label: tuple(self.trials * bound for bound in
                             wilson_interval(count, self.trials))
                for label, count in self.observed.items()}

    @property
    def other_share(self) -> float:
        """The share of trials ending in a cell the MDP has no name for."""
        return self.observed["other"] / self.trials if self.trials else 0.0

    @property
    def is_good_fit(self) -> bool:
        """p-value at least ``SIGNIFICANCE`` and ``other`` at most ``OTHER_LIMIT``."""
        return self.p_value >= SIGNIFICANCE and self.other_share <= OTHER_LIMIT

    def to_dict(self) -> dict:
        """The JSON: ``trials``, ``observed``, ``expected``, ``chi2``, ``p_value``, ...

        ``observed`` and ``expected`` hold ``counts`` and ``probabilities`` keyed by outcome;
        ``interval_95`` the 95 % interval of each count.
        """
        share = 1 / self.trials if self.trials else 0.0
        return {
            "trials": self.trials,
            "observed": {"counts": dict(self.observed),
                         "probabilities": {label: round(count * share, 6)
                                           for label, count in self.observed.items()}},
            "expected": {"counts": {label: round(value, 6)
                                    for label, value in self.expected.items()},
                         "probabilities": {label: round(p, 6)
                                           for label, p in self.probabilities.items()}},
            "interval_95": {label: [round(low, 3), round(high, 3)]
                            for label, (low, high) in self.intervals.items()},
            "chi2": None if math.isinf(self.chi2) else round(self.chi2, 6),
            "degrees_of_freedom": self.degrees_of_freedom,
            "p_value": round(self.p_value, 6),
            "contacts": self.contacts,
            "good_fit": self.is_good_fit,
        }


@dataclass(frozen=True)
class CalibrationResult:
    """A validation: the test of all trials and of each start-cell group.

    Attributes:
        overall: the test of every trial; it decides ``is_good_fit``.
        groups: ``"open"`` / ``"edge"`` -> the test of that group's trials.
        noise_scale: the scale the disturbances ran at.
        simulated_time, wall_seconds: of all trials.
    """

    overall: GroupTest
    groups: Mapping[str, GroupTest]
    noise_scale: float
    simulated_time: float
    wall_seconds: float

    @property
    def is_good_fit(self) -> bool:
        """Whether the test of every trial does not reject the model."""
        return self.overall.is_good_fit

    def to_dict(self) -> dict:
        """The overall test's fields, then ``noise_scale``, the groups, the limits, times."""
        return {
            **self.overall.to_dict(),
            "noise_scale": self.noise_scale,
            "significance": SIGNIFICANCE,
            "other_limit": OTHER_LIMIT,
            "groups": {name: test.to_dict() for name, test in self.groups.items()},
            "simulated_time": round(self.simulated_time, 4),
            "wall_seconds": round(self.wall_seconds, 3),
        }


def validate(trials: int, seed: int, parameters: DisturbanceParameters,
             transition_model: TransitionModel | None = None, grid_map: GridMap | None = None,
             noise_scale: float = 1.0, time_step: float = TIME_STEP,
             progress: Progress | None = None) -> CalibrationResult:
    """Run ``trials`` validation trials and test them against the transition model.

    Args:
        trials: how many trials (1 to ``MAX_TRIALS``).
        seed: validation draws from ``SeedSequence((seed, 2))``, never a fit's numbers.
        parameters: the disturbances' parameters under test.
        transition_model: the model to test (default: the one the parameters were fitted
            to, else 0.8 and an even split).
        grid_map: where to run (default: the trials' arena).
        noise_scale: multiplies every disturbance.
        time_step: the physics tick.
        progress: told ``(done, trials, what)`` after each trial.

    Raises:
        TrialError: for a bad count or seed, or a map without start cells.
    """
    check_trials(trials, seed)
    model = transition_model or parameters.model or TransitionModel()
    run = run_trials(trials, trial_generator(seed, VALIDATION_PURPOSE), parameters, grid_map,
                     noise_scale, time_step=time_step, progress=progress,
                     label="validation trials")
    probabilities = model_probabilities(model)
    groups = {name: GroupTest.of(run, probabilities, name) for name in GROUPS
              if any(record.group == name for record in run.records)}
    return CalibrationResult(GroupTest.of(run, probabilities), groups, noise_scale,
                             run.simulated_time, run.wall_seconds)


@dataclass(frozen=True)
class FitResult:
    """A fit: the fitted parameters and the measured conversion matrix behind them.

    Attributes:
        parameters: the base parameters with the fitted rates and the model recorded.
        conversion: incident name -> outcome label -> probability (``M`` above).
        trials: trials run; wall_seconds: their wall-clock time.
    """

    parameters: DisturbanceParameters
    conversion: Mapping[str, Mapping[str, float]]
    trials: int
    wall_seconds: float


def fit(transition_model: TransitionModel, seed: int, base: DisturbanceParameters,
        trials: int = FIT_TRIALS, grid_map: GridMap | None = None,
        time_step: float = TIME_STEP,
        progress: Progress | None = None) -> FitResult:
    """Fit the incidents' rates to ``transition_model`` (see the module docstring).

    Args:
        transition_model: the target; its success probability must leave room for the
            incidents: it is reachable when the solved rates add up to at most 1.
        seed: the fit draws from ``SeedSequence((seed, 1))``.
        base: the parameters whose magnitudes are kept (their rates are replaced).
        trials: trials to measure the conversion matrix (at least 5, one per incident;
            ``--fit-trials``).
        grid_map: where to run (default: the trials' arena).
        time_step: the physics tick.
        progress: told ``(done, trials, what)`` after each trial.

    Raises:
        TrialError: for a bad count or seed, or a map without start cells.
        CalibrationError: when no non-negative rates reach the model.
    """
    check_trials(trials, seed, "--fit-trials", least=5)  # one per incident at least
    none = base.with_rates(0.0, 0.0, 0.0, 0.0)
    variants = [none] + [base.with_rates(*(1.0 if index == incident else 0.0
                                           for index in range(4))) for incident in range(4)]
    run = run_trials(trials, trial_generator(seed, FIT_PURPOSE), base, grid_map,
                     time_step=time_step, variants=variants, progress=progress,
                     label="fitting trials")
    names = ("none", *INCIDENTS)
    matrix = np.zeros((5, len(OUTCOMES)))
    for trial, record in enumerate(run.records):
        matrix[trial % 5, OUTCOMES.index(record.outcome)] += 1
    matrix /= np.maximum(matrix.sum(axis=1, keepdims=True), 1)
    targets = model_probabilities(transition_model)
    columns = [OUTCOMES.index(label) for label in _INCIDENT_OUTCOMES]
    effect = (matrix[1:, columns] - matrix[0, columns]).T  # rows: outcomes, cols: incidents
    wanted = np.array([targets[label] for label in _INCIDENT_OUTCOMES]) - matrix[0, columns]
    rates = _non_negative_solve(effect, wanted)
    missed = np.abs(effect @ rates - wanted)
    if rates.sum() > 1.0 + 1e-9 or missed.max() > _FIT_TOLERANCE:
        worst = _INCIDENT_OUTCOMES[int(np.argmax(missed))]
        raise TrialError(
            f"no disturbance rates reach success probability "
            f"{transition_model.success_probability} with that split: "
            + (f"the incidents would need a total rate of {rates.sum():.2f} per move (at "
               "most 1)" if rates.sum() > 1.0 + 1e-9 else
               f"no incident makes '{worst}' often enough") +
            "; choose a success probability of at least 0.5, or stronger disturbances in "
            "the calibration file")
    conversion = {name: {label: float(matrix[row, column])
                         for column, label in enumerate(OUTCOMES)}
                  for row, name in enumerate(names)}
    fitted = base.with_rates(*(float(round(rate, 6)) for rate in rates))
    fitted = DisturbanceParameters(
        fitted.traction_loss, fitted.push, fitted.estimate, model=transition_model,
        fit={"seed": seed, "trials": trials, "method": "conversion matrix, one solve",
             **{f"{name}_to_{label}": round(conversion[name][label], 4)
                for name, label in zip(names[1:], _INCIDENT_OUTCOMES, strict=True)}})
    return FitResult(fitted, conversion, trials, run.wall_seconds)


def _non_negative_solve(matrix: np.ndarray, target: np.ndarray) -> np.ndarray:
    """The least-squares ``x >= 0`` of ``matrix @ x = target`` (a small active-set loop)."""
    free = np.ones(matrix.shape[1], dtype=bool)
    solution = np.zeros(matrix.shape[1])
    for _ in range(matrix.shape[1] + 1):
        solution[:] = 0.0
        if free.any():
            solution[free] = np.linalg.lstsq(matrix[:, free], target, rcond=None)[0]
        negative = solution < 0
        if not negative.any():
            return solution
        free &= ~negative
    return np.clip(solution, 0.0, None)
