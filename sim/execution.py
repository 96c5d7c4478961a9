"""Executing a finalized plan in PyBullet: the closed loop of policy, disturbances and physics.

The loop (the spec's "Execution in simulation"):
    The robot starts centred on the start cell, facing north. Each step it reads its cell
    from the simulated pose, takes the plan's action there and carries it out
    (``navexplain.sim.slip.carry_out``) while the move's disturbances, drawn from one
    seeded NumPy generator per run (``DisturbanceParameters.sample``), act on it. Where the
    robot ends is read from the pose (``navexplain.sim.slip.classify``); nothing draws the
    outcome. The next step applies the policy in that cell. The run ends with ``stop`` at
    the destination, or after ``max_steps`` steps.

Determinism:
    A fresh ``p.DIRECT`` client per run, a fixed time step and the same sequence of
    PyBullet calls make the physics repeatable; the draws depend only on the seed. The
    trace holds simulated time only (no wall clock), rounded to 4 decimals, so the same
    seed gives the same ``trace.json`` byte for byte. Frames for the GIF are rendered
    after the physics, from recorded poses, so rendering cannot change the run.

Outputs (``execute_plan``): ``trace.json``, ``narration.txt`` and ``run.gif``, each
written atomically (``navexplain.sim.output``); or, without a folder, the frames in memory.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import numpy as np
from navexplain.explanation import ExecutedStep, Preference, narrate
from navexplain.explanation.corpus import blocker
from navexplain.planning import Action, GridMDP, Plan, SlipKind, nominal_route
from navexplain.sim.disturbances import DisturbanceParameters, MoveDisturbances, load_parameters
from navexplain.sim.gif import DEFAULT_FPS, write_gif
from navexplain.sim.output import atomic_write_json, atomic_write_text
from navexplain.sim.progress import Progress
from navexplain.sim.robot import TIME_STEP, Pose, Robot, import_pybullet, yaw_of
from navexplain.sim.scene import Scene, build_scene, cell_center
from navexplain.sim.slip import StepOutcome, carry_out, classify

__all__ = [
    "FRAME_INTERVAL",
    "ExecutionResult",
    "FrameSample",
    "Progress",
    "Simulation",
    "TraceStep",
    "describe_step",
    "execute_plan",
    "trace_document",
]

#: Simulated seconds between two GIF frames; the GIF plays them in real time.
FRAME_INTERVAL = 1.0 / DEFAULT_FPS
#: The robot's heading at the start: north, up on the map.
START_YAW = math.pi / 2
#: Decimals kept for times and poses in ``trace.json``.
_DECIMALS = 4

# ``progress`` (``navexplain.sim.progress.Progress``): after each executed step
# ``(n, None, line)`` with ``n`` counting from 1 and a line from ``describe_step``; after
# each rendered frame ``(n, number_of_frames, "rendering frames")``.


@dataclass(frozen=True)
class TraceStep:
    """One executed step.

    Attributes:
        index: 0 for the first step.
        cell: where the robot stood, read from its pose.
        action: the plan's action in ``cell``.
        intended_cell: where ``action`` leads without a slip (``cell`` when blocked).
        outcome: how the step really ended, read from the pose after it, with the
            disturbances that acted and whether the bumper touched anything.
        start_time, end_time: simulated seconds since the run began.
        pose: the robot's pose at ``end_time``.
    """

    index: int
    cell: int
    action: Action
    intended_cell: int
    outcome: StepOutcome
    start_time: float
    end_time: float
    pose: Pose

    @property
    def executed_step(self) -> ExecutedStep:
        """The step as the narration takes it (slip None for ``other``)."""
        return ExecutedStep(self.cell, self.action, self.intended_cell, self.outcome.cell,
                            self.outcome.slip)

    def to_dict(self) -> dict:
        """The step's ``trace.json`` entry (times and pose rounded to 4 decimals)."""
        return {
            "step": self.index + 1,  # from 1, as the progress lines and the GIF count
            "cell": self.cell,
            "action": self.action.word,
            "intended_cell": self.intended_cell,
            "outcome_cell": self.outcome.cell,
            "slip": self.outcome.label,
            "bump": self.outcome.bump,
            "contact": self.outcome.contact,
            "causes": list(self.outcome.causes),
            "start_time": _round(self.start_time),
            "time": _round(self.end_time),
            "pose": {"x": _round(self.pose.x), "y": _round(self.pose.y),
                     "yaw": _round(self.pose.yaw)},
        }


class FrameSample(NamedTuple):
    """The robot's base pose at one frame time, recorded during the run for the GIF.

    Attributes:
        time: simulated seconds since the run began.
        step: index of the step under way.
        position: the base's ``(x, y, z)``.
        orientation: the base's quaternion ``(x, y, z, w)``.
        active: the disturbances acting now (``traction_loss``, ``push_left``, ...).
        push_direction: the world direction (radians) of a push acting now, or None.
        contact: whether the bumper touches an obstacle or the wall now.
    """

    time: float
    step: int
    position: tuple[float, float, float]
    orientation: tuple[float, float, float, float]
    active: tuple[str, ...] = ()
    push_direction: float | None = None
    contact: bool = False


@dataclass(frozen=True)
class ExecutionResult:
    """What an execution did and wrote.

    Attributes:
        steps: every executed step, in order.
        narration: one sentence (or None, unselected by the preference) per step.
        reached_destination: whether the run ended with ``stop`` at the destination.
        simulated_time: simulated seconds of the whole run.
        physics_seconds: wall-clock seconds the physics loop took (not in the trace).
        files: name -> path of every file written.
        frames: the captioned frames, HxWx3 uint8 arrays, when they were rendered (with
            ``gif``), in memory even when no folder was given; else empty.
    """

    steps: tuple[TraceStep, ...]
    narration: tuple[str | None, ...]
    reached_destination: bool
    simulated_time: float
    physics_seconds: float
    files: dict[str, Path]
    frames: tuple[np.ndarray, ...] = ()

    @property
    def frame_count(self) -> int:
        """Frames rendered (0 without ``gif``).

        ``run.gif`` may hold fewer: identical consecutive frames merge into a longer one.
        """
        return len(self.frames)

    @property
    def speed_up(self) -> float:
        """Simulated time over the physics loop's wall time."""
        return self.simulated_time / self.physics_seconds if self.physics_seconds else math.inf


def _reached(steps: Sequence[TraceStep]) -> bool:
    """Whether a run's last step is the stop at the destination."""
    return bool(steps) and steps[-1].action is Action.STOP


def _round(value: float) -> float:
    """``value`` to 4 decimals, without a negative zero."""
    return round(value, _DECIMALS) + 0.0


class Simulation:
    """A fresh PyBullet DIRECT client holding a map's scene and the robot (a context manager).

    Args:
        mdp: the MDP whose map is built (its transition model is not used here: the
            disturbances decide the outcomes).
        time_step: the physics tick in seconds.
        cell: where the robot starts (default: the map's start), facing north.
        parameters: the disturbances' parameters (default: the shipped calibration,
            ``navexplain.sim.disturbances.load_parameters()``).
        noise_scale: multiplies every disturbance's probability and magnitude (0: none).
    """

    def __init__(self, mdp: GridMDP, time_step: float = TIME_STEP, cell: int | None = None,
                 parameters: DisturbanceParameters | None = None, noise_scale: float = 1.0):
        if not noise_scale >= 0 or math.isinf(noise_scale):
            raise ValueError(f"noise_scale must be a finite number >= 0, got {noise_scale}")
        pybullet = import_pybullet()
        self.mdp = mdp
        self.parameters = load_parameters() if parameters is None else parameters
        self.noise_scale = float(noise_scale)
        #: The disturbances of the move under way (None between moves).
        self.disturbances: MoveDisturbances | None = None
        self.client = pybullet.connect(pybullet.DIRECT)
        try:
            self.scene: Scene = build_scene(self.client, mdp.grid_map)
            start = mdp.start if cell is None else cell
            self.robot = Robot(self.client, *cell_center(mdp.grid_map, start), START_YAW,
                               time_step=time_step)
        except BaseException:
            pybullet.disconnect(self.client)
            raise

    def __enter__(self) -> Simulation:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()

    def close(self) -> None:
        """Disconnect the client (idempotent)."""
        if self.client is not None:
            import_pybullet().disconnect(self.client)
            self.client = None

    def cell(self) -> int | None:
        """The cell the robot's pose is in (None off the map)."""
        pose = self.robot.pose()
        return self.scene.cell_at(pose.x, pose.y)

    def set_floor_friction(self, friction: float) -> None:
        """Set the floor's Coulomb friction coefficient (the scene's default is 1.0)."""
        import_pybullet().changeDynamics(self.scene.floor, -1, lateralFriction=friction,
                                         physicsClientId=self.client)

    def reset(self, cell: int, yaw: float = START_YAW) -> None:
        """Put the robot at rest on ``cell``'s centre facing ``yaw``, its estimate exact.

        Raises:
            ValueError: when ``cell`` is not a free cell of the map.
        """
        centre = cell_center(self.mdp.grid_map, cell)
        if not self.mdp.free[cell]:
            raise ValueError(f"cell {cell} is an obstacle; the robot can only stand on a free "
                             "cell")
        self.robot.place(*centre, yaw)

    def step(self, index: int, cell: int, action: Action,
             rng: np.random.Generator) -> TraceStep:
        """Command one move of ``action`` from ``cell`` under disturbances drawn from ``rng``.

        The outcome is read from the pose after the robot has settled (see
        ``navexplain.sim.slip``).

        Raises:
            SettleError, ControlError: on a simulation fault (``navexplain.sim.slip``).
        """
        start_time = self.robot.time
        disturbances = (MoveDisturbances(None, ()) if action is Action.STOP
                        else self.parameters.sample(rng, self.noise_scale))
        self.disturbances = disturbances
        try:
            report = carry_out(self.robot, self.mdp, cell, action, disturbances, rng)
        finally:
            self.disturbances = None
        outcome = classify(self.mdp, cell, action, self.cell(), report.contact_angle,
                           tuple(sorted(disturbances.causes)))
        return TraceStep(index, cell, action, self.mdp.move(cell, action), outcome,
                         start_time, self.robot.time, self.robot.pose())

    def run(self, plan: Plan, seed: int, max_steps: int | None = None,
            progress: Progress | None = None,
            on_step: Callable[[int], None] | None = None) -> tuple[TraceStep, ...]:
        """Execute ``plan`` from the robot's cell until it stops at the destination.

        Args:
            plan: the finalized plan; its MDP must be this simulation's.
            seed: the seed of the run's NumPy generator (the disturbances' draws).
            max_steps: the step cap (default: ten times the nominal route, at least 100).
            progress: called once per executed step.
            on_step: called with a step's index as it begins (e.g. to tag frames).

        Raises:
            ValueError: when ``plan`` belongs to another MDP.
            SettleError, ControlError: on a simulation fault (see ``navexplain.sim.slip``).
        """
        if plan.mdp is not self.mdp:
            raise ValueError("the plan was made for another MDP than this simulation's; build "
                             "the Simulation from plan.mdp")
        rng = np.random.default_rng(seed)
        if max_steps is None:
            max_steps = max(100, 10 * len(nominal_route(self.mdp, plan.policy)))
        steps: list[TraceStep] = []
        cell = self.cell()
        while len(steps) < max_steps and cell is not None:
            action = plan.action(cell)
            if action is None:  # a cell the plan has no action for: it cannot reach the goal
                break
            if on_step is not None:
                on_step(len(steps))
            step = self.step(len(steps), cell, action, rng)
            steps.append(step)
            if progress is not None:
                progress(step.index + 1, None, describe_step(self.mdp, step))
            if action is Action.STOP:
                break
            cell = self.cell()  # the policy acts wherever the robot really is now
        return tuple(steps)


#: What each disturbance did, in a progress line's words.
_CAUSE_WORDS = {"traction_loss": "the wheels lost grip", "push_left": "pushed to its left",
                "push_right": "pushed to its right", "push_back": "pushed back"}


def describe_step(mdp: GridMDP, step: TraceStep) -> str:
    """A progress line: ``step 3: grid 22 north -> grid 17`` plus what happened, if anything.

    Steps count from 1, as in ``trace.json`` and the GIF's captions; a slip is worded as
    the narration words it in the concrete corpus ("slipped south", "stayed put").
    """
    line = f"step {step.index + 1}: grid {step.cell} {step.action.word}"
    if step.action is Action.STOP:
        return f"{line} (arrived at {mdp.grid_map.place_name(step.cell) or 'the destination'})"
    line += f" -> grid {step.outcome.cell}"
    outcome = step.outcome
    causes = ", ".join(_CAUSE_WORDS[cause] for cause in outcome.causes)
    if outcome.bump:
        what = blocker(mdp.grid_map, step.cell, outcome.slip.direction(step.action))
        slipped = ("" if outcome.slip is SlipKind.INTENDED
                   else f"slipped {outcome.slip.direction(step.action).word}, ")
        happened = f"{slipped}bumped into {what} and came back"
    elif outcome.slip is SlipKind.INTENDED:
        happened = "" if not causes else "went on"
    elif outcome.slip is None:
        happened = "ended off course, in no neighbour of its cell"
    elif outcome.slip is SlipKind.STAY:
        happened = "stayed put"
    else:
        happened = f"slipped {outcome.slip.direction(step.action).word}"
    if not happened:
        return line
    return f"{line} ({happened}{': ' + causes if causes else ''})"


def trace_document(plan: Plan, seed: int, steps: Sequence[TraceStep],
                   time_step: float = TIME_STEP, noise_scale: float = 1.0,
                   parameters: DisturbanceParameters | None = None) -> dict:
    """The ``trace.json`` document: the run's settings and one entry per executed step.

    The settings include the noise scale and, when given, the disturbances' rates per move
    (from the calibration file the run used).
    """
    mdp = plan.mdp
    model = mdp.transition_model
    return {
        "map": mdp.grid_map.name,
        "objective": plan.objective.value,
        "seed": seed,
        # Rounded: 0.2 / 4 is 0.04999999999999999 in binary floating point.
        "transition_model": {"success_probability": model.success_probability,
                             **{slip.value: round(model.probability(slip), 12)
                                for slip in SlipKind if slip is not SlipKind.INTENDED}},
        "time_step": time_step,
        "noise_scale": noise_scale,
        **({} if parameters is None else {"disturbance_rates": parameters.rate_table}),
        "start": mdp.start,
        "destination": mdp.destination,
        "reached_destination": _reached(steps),
        "steps_taken": len(steps),
        "simulated_time": _round(steps[-1].end_time) if steps else 0.0,
        "steps": [step.to_dict() for step in steps],
    }


#: Simulated seconds a disturbance's mark stays in the GIF after it acted: a 0.1 s push
#: falls between two frames 0.2 s apart otherwise.
_MARK_HOLD = 0.4


class _FrameRecorder:
    """Records the robot's pose every ``interval`` simulated seconds, tagged with the step.

    Each sample also keeps what disturbed the robot within the last ``_MARK_HOLD`` seconds
    (the disturbances acting, a push's direction, a bumper contact), for the GIF's marks;
    the recorder watches every tick for them.
    """

    def __init__(self, simulation: Simulation, interval: float):
        self.simulation = simulation
        self.every = max(1, round(interval / simulation.robot.time_step))
        self.step = 0
        self.samples: list[FrameSample] = []
        self._seen: dict[str, float] = {}
        self._push_direction: float | None = None
        self.record(simulation.robot)

    def record(self, robot: Robot) -> None:
        """Watch for marks every tick; keep a sample every ``every`` ticks (``on_tick``)."""
        disturbances = self.simulation.disturbances
        if disturbances is not None:
            for name in disturbances.active:
                self._seen[name] = robot.time
            if disturbances.push_direction is not None:
                self._push_direction = disturbances.push_direction
        if robot.ticks % self.every:
            return
        if robot.bumper_contact() is not None:
            self._seen["contact"] = robot.time
        recent = sorted(name for name, time in self._seen.items()
                        if robot.time - time <= _MARK_HOLD)
        pushed = any(name.startswith("push") for name in recent)
        position, orientation = robot.base_state()
        self.samples.append(FrameSample(
            robot.time, self.step, position, orientation,
            tuple(name for name in recent if name != "contact"),
            self._push_direction if pushed else None, "contact" in recent))

    def begin_step(self, index: int) -> None:
        """Frames from now on belong to step ``index``."""
        self.step = index


#: Simulated seconds the GIF lingers on the last step's caption after the run.
_LAST_CAPTION_HOLD = 1.5


def execute_plan(plan: Plan, preference: Preference, out_dir: str | Path | None, seed: int,
                 gif: bool = True, progress: Progress | None = None, *,
                 max_steps: int | None = None, time_step: float = TIME_STEP,
                 frame_interval: float = FRAME_INTERVAL, noise_scale: float = 1.0,
                 parameters: DisturbanceParameters | None = None,
                 **render_options) -> ExecutionResult:
    """Execute a finalized plan in PyBullet, narrate it, and write the run's files.

    Args:
        plan: the finalized plan (its MDP gives the map).
        preference: the user's preference, for the narration's wording and selection.
        out_dir: the folder for ``trace.json``, ``narration.txt`` and ``run.gif``; created
            if missing (the command line checks it first with ``prepare_output_folder``).
            None writes nothing; the frames, when rendered, stay in ``result.frames``.
        seed: the seed of the disturbances; the same seed gives the same trace and GIF,
            byte for byte.
        gif: render the frames (every ``frame_interval`` simulated seconds, each captioned
            with the narration of the last step that has ended) and, with a folder, write
            ``run.gif``.
        progress: ``progress(index, total_or_None, message)`` per step, then per frame.
        max_steps: the step cap (see ``Simulation.run``).
        time_step: the physics tick, in seconds.
        frame_interval: simulated seconds between frames.
        noise_scale: multiplies every disturbance (see ``Simulation``).
        parameters: the disturbances' parameters (default: the shipped calibration).
        **render_options: passed to the GIF renderer (e.g. ``size``).

    Raises:
        ValueError: when ``seed`` or ``noise_scale`` is negative.
        OutputError: when a file cannot be written.
    """
    if int(seed) < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed}")
    seed = int(seed)
    folder = None if out_dir is None else Path(out_dir)
    if folder is not None:
        folder.mkdir(parents=True, exist_ok=True)
    frames: list[np.ndarray] = []
    with Simulation(plan.mdp, time_step, parameters=parameters,
                    noise_scale=noise_scale) as simulation:
        recorder = _FrameRecorder(simulation, frame_interval) if gif else None
        simulation.robot.on_tick = recorder.record if recorder else None
        began = time.perf_counter()
        steps = simulation.run(plan, seed, max_steps, progress,
                               on_step=recorder.begin_step if recorder else None)
        physics_seconds = time.perf_counter() - began
        if recorder is not None:
            recorder.begin_step(len(steps))  # after the run: the last caption lingers
            simulation.robot.hold(_LAST_CAPTION_HOLD)
        simulation.robot.on_tick = None
        narration = narrate([step.executed_step for step in steps], plan, preference)
        files: dict[str, Path] = {}
        if recorder is not None and steps:
            frames = list(_captioned_frames(simulation, plan, recorder.samples, narration,
                                            progress, render_options))
            if folder is not None:
                write_gif(folder / "run.gif", frames, fps=1.0 / frame_interval)
                files["run.gif"] = folder / "run.gif"
    if folder is not None:
        atomic_write_json(folder / "trace.json",
                          trace_document(plan, seed, steps, time_step, noise_scale,
                                         simulation.parameters))
        atomic_write_text(folder / "narration.txt",
                          "".join(f"{line}\n" for line in narration if line is not None))
        files.update({"trace.json": folder / "trace.json",
                      "narration.txt": folder / "narration.txt"})
    return ExecutionResult(
        steps=steps, narration=narration,
        reached_destination=_reached(steps),
        simulated_time=steps[-1].end_time if steps else 0.0, physics_seconds=physics_seconds,
        files=files, frames=tuple(frames))


def _captioned_frames(simulation: Simulation, plan: Plan, samples: Sequence[FrameSample],
                      narration: Sequence[str | None], progress: Progress | None,
                      render_options: dict):
    """Replay the recorded poses in the run's client and render each as a captioned frame.

    The robot is the only moving body, so putting its base back at a recorded pose shows
    the scene exactly as it was then. While step ``k`` is under way its frames carry the
    narration of step ``k - 1``, which has happened (blank before the first step ends, and
    where the preference selects no sentence); after the run, the last step's.
    """
    from navexplain.sim.marks import RobotMarks
    from navexplain.sim.render import Renderer

    route = [step.cell for step in nominal_route(plan.mdp, plan.policy)]
    title = f"{plan.mdp.grid_map.name or 'grid'} map: {plan.objective.phrase}"
    renderer = Renderer(simulation.scene, route, **{"title": title, **render_options})
    total_steps = len(narration)
    trail: list[tuple[float, float]] = []
    for number, sample in enumerate(samples, start=1):
        simulation.robot.show(sample.position, sample.orientation)
        trail.append(sample.position[:2])
        step = min(sample.step, total_steps)
        caption = (narration[step - 1] or "") if step > 0 else ""
        label = (f"step {step + 1} of {total_steps}" if step < total_steps
                 else f"done: {total_steps} steps")
        x, y, _ = sample.position
        marks = RobotMarks(x, y, yaw_of(sample.orientation), sample.active, sample.push_direction,
                           sample.contact)
        yield renderer.capture(sample.position[:2], trail, caption, label, marks)
        if progress is not None:
            progress(number, len(samples), "rendering frames")
