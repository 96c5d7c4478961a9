"""Physical disturbances of a move, their parameters, and the calibration file that holds them.

Nothing here picks an outcome cell. Each move the robot is commanded toward the intended
neighbour; these disturbances, drawn from the run's seeded NumPy generator, act on it, and
the physics plus the controller's response decide where it ends (``navexplain.sim.slip``).

The disturbances (each a name, a unit, a meaning):
    * ``traction_loss``: the robot sets off on a slippery patch (a spill, a polished floor):
      with probability ``traction_loss.rate`` per move, starting ``onset`` seconds (uniform
      in ``[0, onset_window]``) after the robot sets off, the tyres' Coulomb friction drops
      to ``traction_loss.friction`` for a ``duration`` (s, uniform in ``traction_loss.
      duration``). The wheels spin; the odometry counts the spinning as travel.
    * ``push_left``, ``push_right``, ``push_back``: a passer-by shoves the robot as it sets
      off: with probability ``push.left_rate`` (``right_rate``, ``back_rate``) per move, a
      horizontal force impulse ``J`` (N s, uniform in ``push.side_impulse``, or
      ``push.back_impulse`` for a shove from the front) acts on the base
      for ``push.duration`` seconds (force ``J / duration``) toward the robot's left (right,
      back), its direction spread by a normal angle of ``push.spread_deg`` degrees, at a
      time uniform in ``[0, push.window]`` after setting off.
    * ``encoder_error``: each wheel's encoder scale is off by a normal fraction of standard
      deviation ``estimate.encoder_error`` per move (wheel wear, tyre pressure).
    * ``fix_error``: every localisation fix is off by normal errors of standard deviation
      ``estimate.fix_position`` (m, per axis) and ``estimate.fix_heading_deg`` (degrees).

A move meets at most one of the four incidents (``DisturbanceParameters.sample``), so
their probabilities per move add up. Noise scale ``s`` (``--noise-scale``): every
probability is multiplied by ``s`` (scaled back in proportion should they add up to more
than 1), and every magnitude too: impulses, traction-loss durations, the friction's drop
``1 - friction``, encoder and fix errors. At ``s = 0`` nothing disturbs the robot.

Calibration file (TOML, ``assets/calibration/default.toml``): the sections
``[traction_loss]``, ``[push]`` and ``[estimate]`` hold the parameters above; ``[model]``
records the transition model they were fitted to and ``[fit]`` how (trials, seed).
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field, fields, replace
from pathlib import Path

import numpy as np
from navexplain.assets import asset_path
from navexplain.planning import TransitionModel
from navexplain.planning.errors import NavexplainError
from navexplain.sim.errors import CalibrationFileError
from navexplain.sim.output import atomic_write_text
from navexplain.sim.robot import WHEEL_FRICTION, Robot

__all__ = [
    "DEFAULT_CALIBRATION",
    "INCIDENTS",
    "CalibrationFileError",
    "DisturbanceParameters",
    "MoveDisturbances",
    "Push",
    "TractionLoss",
    "load_parameters",
    "read_toml",
    "save_parameters",
]

#: The four incidents, in the order of ``DisturbanceParameters.rates``.
INCIDENTS = ("traction_loss", "push_left", "push_right", "push_back")
#: The calibration shipped for the default model (0.8, then 0.05 each).
DEFAULT_CALIBRATION = ("calibration", "default.toml")


@dataclass(frozen=True)
class TractionLossParameters:
    """``[traction_loss]``: rate (per move), friction (coefficient), duration (s), onset (s)."""

    rate: float = 0.05
    friction: float = 0.005
    duration: tuple[float, float] = (3.0, 4.5)
    onset_window: float = 0.1


@dataclass(frozen=True)
class PushParameters:
    """``[push]``: rates (per move), impulses (N s), duration (s), window (s), spread (deg)."""

    left_rate: float = 0.05
    right_rate: float = 0.05
    back_rate: float = 0.05
    side_impulse: tuple[float, float] = (4.1, 4.6)
    back_impulse: tuple[float, float] = (5.2, 5.8)
    duration: float = 0.1
    window: float = 0.3
    spread_deg: float = 5.0


@dataclass(frozen=True)
class EstimateParameters:
    """``[estimate]``: encoder scale error (fraction), fix errors (m, degrees), all std devs."""

    encoder_error: float = 0.01
    fix_position: float = 0.02
    fix_heading_deg: float = 1.0


@dataclass(frozen=True)
class DisturbanceParameters:
    """Every disturbance's parameters (see the module docstring), and what they were fitted to.

    Attributes:
        traction_loss, push, estimate: the three sections of the calibration file.
        model: the transition model the rates were fitted to (None when not fitted).
        fit: notes on the fit (trials, seed, rounds), as written to ``[fit]``.
    """

    traction_loss: TractionLossParameters = field(default_factory=TractionLossParameters)
    push: PushParameters = field(default_factory=PushParameters)
    estimate: EstimateParameters = field(default_factory=EstimateParameters)
    model: TransitionModel | None = None
    fit: dict = field(default_factory=dict)

    def with_rates(self, stay: float, left: float, right: float,
                   back: float) -> DisturbanceParameters:
        """These parameters with new per-move probabilities of the four disturbances."""
        return replace(self, traction_loss=replace(self.traction_loss, rate=stay),
                       push=replace(self.push, left_rate=left, right_rate=right,
                                    back_rate=back))

    @property
    def rates(self) -> tuple[float, float, float, float]:
        """The per-move probabilities: traction loss, push left, push right, push back."""
        return (self.traction_loss.rate, self.push.left_rate, self.push.right_rate,
                self.push.back_rate)

    @property
    def rate_table(self) -> dict[str, float]:
        """Incident name (``INCIDENTS``) -> its probability per move."""
        return dict(zip(INCIDENTS, self.rates, strict=True))

    def sample(self, rng: np.random.Generator, noise_scale: float = 1.0) -> MoveDisturbances:
        """Draw one move's disturbances, scaled by ``noise_scale``.

        A move meets at most one incident (a traction loss or one push): one uniform
        ``u`` picks the first whose cumulative probability exceeds it (the rates times
        the scale; should they add up to more than 1, in proportion to them). Two
        incidents within one set-off would be rare (about 1 % of moves at the default
        rates) and, compounded (a shove on a slippery floor), would send the robot
        several cells away, an outcome the MDP has no name for.

        Always consumes the same six numbers from ``rng``, whatever the rates. The
        localisation fixes draw from the same generator (three normals each, as many as
        the physics needs), so a run is repeatable from its seed alone.
        """
        s = noise_scale
        choice, timing, size = rng.random(3)
        spread, left_error, right_error = rng.standard_normal(3)
        rates = np.array(self.rates) * s
        if rates.sum() > 1.0:
            rates /= rates.sum()
        incident = int(np.searchsorted(np.cumsum(rates), choice, side="right"))
        traction, pushes = None, ()
        if incident == 0:
            loss = self.traction_loss
            low, high = loss.duration
            traction = TractionLoss(
                onset=timing * loss.onset_window, duration=s * (low + (high - low) * size),
                friction=max(0.0, WHEEL_FRICTION - s * (WHEEL_FRICTION - loss.friction)))
        elif incident < 4:
            push = self.push
            low, high = push.back_impulse if incident == 3 else push.side_impulse
            impulse = s * (low + (high - low) * size)
            angle = (math.pi / 2, -math.pi / 2, math.pi)[incident - 1]
            pushes = (Push(push.window * timing, push.duration, impulse / push.duration,
                           angle + math.radians(push.spread_deg) * spread,
                           INCIDENTS[incident]),)
        estimate = self.estimate
        return MoveDisturbances(
            traction, pushes,
            encoder_errors=(s * estimate.encoder_error * left_error,
                            s * estimate.encoder_error * right_error),
            fix_position=s * estimate.fix_position,
            fix_heading=s * math.radians(estimate.fix_heading_deg))


@dataclass(frozen=True, order=True)
class Push:
    """A shove of ``force`` newtons, ``start`` to ``start + duration`` s after setting off.

    It pushes toward ``angle`` radians relative to the robot's heading when it set off (0
    ahead, pi/2 left); ``name`` is the disturbance's (``push_left``, ...).
    """

    start: float
    duration: float
    force: float
    angle: float
    name: str


@dataclass(frozen=True)
class TractionLoss:
    """The tyres' friction drops to ``friction`` from ``onset`` for ``duration`` seconds."""

    onset: float
    duration: float
    friction: float


@dataclass
class MoveDisturbances:
    """One move's disturbances, and their effect on the robot tick by tick (``apply``).

    ``arm(robot)`` marks the moment the robot sets off (times count from it) and its
    heading then; ``apply`` is the robot's ``before_tick``: it sets the tyres' friction
    and the push forces for the coming tick. ``active`` names what acts right now (for the
    GIF), ``causes`` everything that acted during the move.
    """

    traction: TractionLoss | None
    pushes: tuple[Push, ...]
    encoder_errors: tuple[float, float] = (0.0, 0.0)
    fix_position: float = 0.0
    fix_heading: float = 0.0
    set_off: float | None = None
    heading: float = 0.0
    active: tuple[str, ...] = ()
    push_direction: float | None = None
    causes: set = field(default_factory=set)

    def arm(self, robot: Robot) -> None:
        """Start the clock of the move's disturbances now, relative to the estimated heading."""
        self.set_off = robot.time
        self.heading = robot.estimate.yaw

    def apply(self, robot: Robot) -> None:
        """Set the friction and forces for the coming tick (the robot's ``before_tick``)."""
        active = []
        self.push_direction = None
        if self.set_off is not None:
            elapsed = robot.time - self.set_off
            loss = self.traction
            slippery = loss is not None and loss.onset <= elapsed < loss.onset + loss.duration
            friction = loss.friction if slippery else WHEEL_FRICTION
            if friction != robot.wheel_friction:
                robot.set_wheel_friction(friction)
            if slippery:
                active.append("traction_loss")
            for push in self.pushes:
                if push.start <= elapsed < push.start + push.duration:
                    direction = self.heading + push.angle
                    robot.push(push.force * math.cos(direction), push.force * math.sin(direction))
                    active.append(push.name)
                    self.push_direction = direction
        self.active = tuple(active)
        self.causes.update(active)

    def finish(self, robot: Robot) -> None:
        """End the move's disturbances: full friction again, nothing acting."""
        self.set_off = None
        self.active = ()
        self.push_direction = None
        if robot.wheel_friction != WHEEL_FRICTION:
            robot.set_wheel_friction(WHEEL_FRICTION)

    def fix(self, robot: Robot, rng: np.random.Generator) -> None:
        """Take a localisation fix with this move's errors (three normals from ``rng``)."""
        dx, dy, dyaw = rng.standard_normal(3)
        robot.take_fix(self.fix_position * dx, self.fix_position * dy, self.fix_heading * dyaw)



# -- the calibration file -------------------------------------------------------------------
def read_toml(source: Path, error: type[NavexplainError], what: str, writer: str) -> dict:
    """The TOML document in ``source``; a missing or unreadable file raises ``error``.

    The messages name ``what`` the file is and, for a missing one, the command that
    writes one (``writer``).
    """
    try:
        return tomllib.loads(source.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise error(f"no {what} '{source}'; write one with {writer}") from None
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as problem:
        raise error(f"cannot read {what} '{source}': {problem}") from None


def load_parameters(path: str | Path | None = None) -> DisturbanceParameters:
    """Read a calibration file (default: the shipped one for the 0.8 / 0.05 model).

    Raises:
        CalibrationFileError: when the file cannot be read, is not TOML, or a value is
            missing or of the wrong type.
    """
    source = Path(asset_path(*DEFAULT_CALIBRATION)) if path is None else Path(path)
    document = read_toml(source, CalibrationFileError, "calibration file",
                         "'navexplain calibrate --fit --params FILE'")
    sections = {"traction_loss": TractionLossParameters, "push": PushParameters,
                "estimate": EstimateParameters}
    values = {}
    for name, kind in sections.items():
        table = document.get(name)
        if not isinstance(table, dict):
            raise CalibrationFileError(f"calibration file '{source}' has no [{name}] section")
        arguments = {}
        for item in fields(kind):
            if item.name not in table:
                raise CalibrationFileError(f"calibration file '{source}': [{name}] lacks "
                                           f"'{item.name}'")
            value = table[item.name]
            arguments[item.name] = _checked(source, name, item.name, value,
                                            isinstance(item.default, tuple))
        values[name] = kind(**arguments)
    model = document.get("model")
    fitted = None
    if isinstance(model, dict):
        try:
            fitted = TransitionModel(model["success_probability"], *model["split"])
        except (KeyError, TypeError, ValueError) as error:
            raise CalibrationFileError(f"calibration file '{source}': bad [model]: "
                                       f"{error}") from None
    return DisturbanceParameters(**values, model=fitted, fit=dict(document.get("fit", {})))


def _checked(source: Path, section: str, name: str, value, pair: bool):
    """A parameter's value: a non-negative number, or a pair ``[low, high]`` of them."""
    def number(item) -> bool:
        return isinstance(item, int | float) and not isinstance(item, bool) and item >= 0

    if pair:
        if isinstance(value, list) and len(value) == 2 and all(map(number, value)) and (
                value[0] <= value[1]):
            return (float(value[0]), float(value[1]))
        raise CalibrationFileError(f"calibration file '{source}': [{section}] {name} must be "
                                   f"[low, high] with 0 <= low <= high, got {value!r}")
    if not number(value):
        raise CalibrationFileError(f"calibration file '{source}': [{section}] {name} must be "
                                   f"a non-negative number, got {value!r}")
    return float(value)


_UNITS = {
    "traction_loss": {"rate": "probability per move", "friction": "tyre-floor Coulomb "
                      "friction coefficient during the loss", "duration": "seconds, uniform",
                      "onset_window": "seconds after setting off, uniform"},
    "push": {"left_rate": "probability per move of a shove toward the robot's left",
             "right_rate": "... toward its right", "back_rate": "... backwards",
             "side_impulse": "newton seconds of a shove left or right, uniform",
             "back_impulse": "newton seconds of a shove backwards, uniform",
             "duration": "seconds the force acts",
             "window": "seconds after setting off; the push time is uniform in it",
             "spread_deg": "standard deviation of the direction, degrees"},
    "estimate": {"encoder_error": "standard deviation of each encoder's scale error per move",
                 "fix_position": "standard deviation of a localisation fix, metres per axis",
                 "fix_heading_deg": "standard deviation of a fix's heading, degrees"},
}


def save_parameters(parameters: DisturbanceParameters, path: str | Path) -> None:
    """Write ``parameters`` as a calibration file (atomically; comments give the units)."""
    lines = ["# navexplain disturbance calibration: see navexplain/sim/disturbances.py", ""]
    if parameters.model is not None:
        model = parameters.model
        lines += ["[model]  # the transition model these rates were fitted to",
                  f"success_probability = {model.success_probability!r}",
                  f"split = [{model.stay_weight!r}, {model.left_weight!r}, "
                  f"{model.right_weight!r}, {model.back_weight!r}]  # stay, left, right, back",
                  ""]
    if parameters.fit:
        lines += ["[fit]"] + [f"{key} = {_toml_value(value)}"
                              for key, value in parameters.fit.items()] + [""]
    for name, section in (("traction_loss", parameters.traction_loss),
                          ("push", parameters.push), ("estimate", parameters.estimate)):
        lines.append(f"[{name}]")
        for item in fields(section):
            value = getattr(section, item.name)
            lines.append(f"{item.name} = {_toml_value(value)}  # {_UNITS[name][item.name]}")
        lines.append("")
    atomic_write_text(Path(path), "\n".join(lines))


def _toml_value(value) -> str:
    """A TOML literal of a number, string or pair."""
    if isinstance(value, tuple | list):
        return "[" + ", ".join(_toml_value(item) for item in value) + "]"
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, float):
        return repr(round(value, 6))
    return repr(value)
