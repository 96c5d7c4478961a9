"""A study protocol: what the participants see, in which order, read from a TOML file.

A protocol names the preference options offered (each element's drop-down), the map
instances (a bundled map or a map file, optionally with another start or destination or
blocked cells: the paper's "3 states over 3 maps"), the attention checks and where they
come, and the closing items. ``assets/studies/paper-study.toml`` is the paper's study and
documents every key.

Every option is checked on every instance's map when the protocol is loaded, and every
instance is planned once, so a protocol that would fail in front of a participant fails
at ``navexplain study serve`` instead, naming the file and the key.
"""

from __future__ import annotations

import hashlib
import random
import tomllib
from dataclasses import dataclass
from pathlib import Path

from navexplain.assets import asset_path
from navexplain.explanation import Preference, PreferenceError
from navexplain.explanation.preference import ELEMENTS
from navexplain.planning import CellKind, GridMap, GridMDP, NavexplainError, load_map, solve

__all__ = ["AttentionCheck", "ClosingItem", "Instance", "Protocol", "ProtocolError",
           "bundled_protocol_names", "load_protocol"]

class ProtocolError(NavexplainError):
    """A protocol file is missing or malformed; the message names the file and the key."""


@dataclass(frozen=True)
class Instance:
    """One map instance: a map, possibly with its start, destination or obstacles changed.

    Attributes:
        id: the instance's name in the data (``warehouse-b``).
        map_name: the bundled map's name or the map file it came from.
        grid_map: the map as the participant sees it.
    """

    id: str
    map_name: str
    grid_map: GridMap


@dataclass(frozen=True)
class AttentionCheck:
    """An instructed-response item, shown after the participant's ``after``-th instance."""

    id: str
    after: int
    question: str
    options: tuple[str, ...]
    answer: str


@dataclass(frozen=True)
class ClosingItem:
    """A question asked once at the end (after the overall choice)."""

    id: str
    question: str
    options: tuple[str, ...]


@dataclass(frozen=True)
class Protocol:
    """A loaded, checked protocol.

    Attributes:
        name: the protocol's name (stored with every database it runs on).
        title: the page title participants see.
        seed: the base of every participant's randomisation (see ``assignment``).
        options: element -> the values offered in its drop-down.
        elicitation_map: the map the drop-downs' example explanations are worked out on.
        instances: the map instances, in the file's order.
        attention_checks: the attention checks.
        closing: the closing items.
        gif: whether the final page shows the robot executing the final plan.
        digest: SHA-256 of the protocol file, stored with the database.
    """

    name: str
    title: str
    seed: int
    options: dict[str, tuple[str, ...]]
    elicitation_map: GridMap
    instances: tuple[Instance, ...]
    attention_checks: tuple[AttentionCheck, ...]
    closing: tuple[ClosingItem, ...]
    gif: bool
    digest: str

    def instance(self, instance_id: str) -> Instance:
        """The instance called ``instance_id`` (KeyError when there is none)."""
        for instance in self.instances:
            if instance.id == instance_id:
                return instance
        raise KeyError(instance_id)

    def assignment(self, participant: str) -> tuple[int, list[str], dict[str, bool]]:
        """A participant's seeded randomisation: (seed, instance order, personalized first).

        The seed is the first 8 bytes of SHA-256(``"<protocol seed>:<participant>"``), so
        the same participant always gets the same order; ``random.Random(seed)`` shuffles
        the instances and then draws, per instance in that order, whether the
        personalized explanation is shown first (as "A") or second.
        """
        digest = hashlib.sha256(f"{self.seed}:{participant}".encode()).digest()
        seed = int.from_bytes(digest[:8], "big") >> 1  # fits SQLite's signed 64-bit integer
        draw = random.Random(seed)
        order = [instance.id for instance in self.instances]
        draw.shuffle(order)
        personalized_first = {instance_id: draw.random() < 0.5 for instance_id in order}
        return seed, order, personalized_first


def bundled_protocol_names() -> tuple[str, ...]:
    """Names of the protocols shipped in ``assets/studies/``, sorted."""
    return tuple(sorted(entry.name.removesuffix(".toml")
                        for entry in asset_path("studies").iterdir()
                        if entry.name.endswith(".toml")))


def load_protocol(name_or_path: str | Path = "paper-study") -> Protocol:
    """Load and check a protocol given as a TOML file or a bundled protocol's name.

    Raises:
        ProtocolError: for a missing file, bad TOML, a missing or wrong key, an option
            that is not valid on an instance's map, or an instance that cannot be planned.
    """
    path = Path(name_or_path)
    if path.is_file():
        source, data = str(path), path.read_bytes()
    elif str(name_or_path) in bundled_protocol_names():
        source = f"{name_or_path}.toml"
        data = asset_path("studies", source).read_bytes()
    else:
        raise ProtocolError(f"no protocol file or bundled protocol '{name_or_path}'; the "
                            f"bundled ones are {', '.join(bundled_protocol_names())}")
    try:
        table = tomllib.loads(data.decode("utf-8"))
    except (UnicodeDecodeError, tomllib.TOMLDecodeError) as error:
        raise ProtocolError(f"{source}: {error}") from None
    try:
        return _build(table, source, hashlib.sha256(data).hexdigest(),
                      path.parent if path.is_file() else None)
    except (NavexplainError, KeyError, TypeError, ValueError) as error:
        if isinstance(error, ProtocolError):
            raise
        detail = f"missing key {error}" if isinstance(error, KeyError) else str(error)
        raise ProtocolError(f"{source}: {detail}") from None


def _build(table: dict, source: str, digest: str, folder: Path | None) -> Protocol:
    def resolve_map(name: str) -> GridMap:
        beside = folder / name if folder is not None else None
        return load_map(beside if beside is not None and beside.is_file() else name)

    elicitation = table["elicitation"]
    options = {element: tuple(str(value) for value in elicitation[element])
               for element in ELEMENTS}
    for element, values in options.items():
        if not values:
            raise ProtocolError(f"{source}: elicitation.{element} offers no option")
    elicitation_map = resolve_map(str(elicitation["map"]))
    instances = tuple(_instance(entry, resolve_map, source) for entry in table["instances"])
    if len({instance.id for instance in instances}) != len(instances):
        raise ProtocolError(f"{source}: two instances have the same id")
    for grid_map in (elicitation_map, *(instance.grid_map for instance in instances)):
        _check_options(grid_map, options, source)
        mdp = GridMDP(grid_map)
        for objective in options["objective"]:
            solve(mdp, Preference.parse(objective=objective, grid_map=grid_map).objective)
    checks = tuple(AttentionCheck(str(entry["id"]), int(entry["after"]), str(entry["question"]),
                                  tuple(map(str, entry["options"])), str(entry["answer"]))
                   for entry in table.get("attention_checks", ()))
    for check in checks:
        if check.answer not in check.options or not 1 <= check.after <= len(instances):
            raise ProtocolError(f"{source}: attention check '{check.id}' needs its answer among "
                                f"its options and 'after' from 1 to {len(instances)}")
    closing = tuple(ClosingItem(str(entry["id"]), str(entry["question"]),
                                tuple(map(str, entry["options"])))
                    for entry in table.get("closing", ()))
    return Protocol(str(table["name"]), str(table.get("title", table["name"])),
                    int(table.get("seed", 0)), options, elicitation_map, instances, checks,
                    closing, bool(table.get("gif", True)), digest)


def _check_options(grid_map: GridMap, options: dict[str, tuple[str, ...]], source: str) -> None:
    for element, values in options.items():
        for value in values:
            try:
                Preference.parse(grid_map=grid_map, **{element: value})
            except PreferenceError as error:
                raise ProtocolError(f"{source}: elicitation.{element} = '{value}' is not valid "
                                    f"on the map '{grid_map.name}': {error}") from None


def _instance(entry: dict, resolve_map, source: str) -> Instance:
    """An instance's map: the named map with ``start``, ``destination`` and ``blocked``."""
    instance_id = str(entry["id"])
    base = resolve_map(str(entry["map"]))
    kinds = base.kinds.copy()
    for key, kind in (("start", CellKind.START), ("destination", CellKind.DESTINATION)):
        if key in entry:
            cell = int(entry[key])
            if not base.contains(cell) or base.kind(cell) not in (CellKind.CORRIDOR,
                                                                  CellKind.CROWDED):
                raise ProtocolError(f"{source}: instance '{instance_id}': {key} = {cell} must "
                                    "be a corridor or crowded cell of the map")
            kinds[kinds == kind] = CellKind.CORRIDOR
            kinds.flat[cell] = kind
    grid_map = GridMap(kinds, base.name, base.description, base.regions, base.names,
                       base.source)
    for cell in entry.get("blocked", ()):
        grid_map = grid_map.with_obstacle(int(cell))
    return Instance(instance_id, str(entry["map"]), grid_map)
