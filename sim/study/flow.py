"""A participant's way through a protocol: the steps, in order, and which one is current.

The steps are ``consent``, ``preference``, one ``instance:<id>`` per map instance in the
participant's seeded order (with ``attention:<id>`` after the instance each check names),
``closing`` (the overall choice and the closing items) and ``done``. The current step is
the first one without a completing answer in the database, so a participant who reloads
or comes back later continues exactly there, also after a server restart.
"""

from __future__ import annotations

from dataclasses import dataclass

from navexplain.sim.study.protocol import AttentionCheck, Protocol

__all__ = ["Step", "current_step", "participant_steps"]


@dataclass(frozen=True)
class Step:
    """One page of the study.

    Attributes:
        key: the step's name in the database (``instance:office-b``).
        kind: ``consent``, ``preference``, ``instance``, ``attention``, ``closing``, ``done``.
        instance: the instance's id (``instance`` steps).
        check: the attention check (``attention`` steps).
        number: for an instance, its position in the participant's order, from 1.
    """

    key: str
    kind: str
    instance: str = ""
    check: AttentionCheck | None = None
    number: int = 0


def participant_steps(protocol: Protocol, order: list[str]) -> list[Step]:
    """Every step of a participant whose instance order is ``order``."""
    steps = [Step("consent", "consent"), Step("preference", "preference")]
    for number, instance_id in enumerate(order, 1):
        steps.append(Step(f"instance:{instance_id}", "instance", instance_id, number=number))
        steps += [Step(f"attention:{check.id}", "attention", check=check)
                  for check in protocol.attention_checks if check.after == number]
    return [*steps, Step("closing", "closing"), Step("done", "done")]


def current_step(steps: list[Step], completed: set[str]) -> Step:
    """The first step not completed (``done`` once every other step is)."""
    return next(step for step in steps if step.key not in completed or step.kind == "done")
