"""Protocols: the bundled paper-study, the seeded assignment, and clear errors for bad files."""

from __future__ import annotations

import subprocess
import sys

import pytest
from navexplain.sim.study.protocol import ProtocolError, bundled_protocol_names, load_protocol


def test_the_paper_study_has_nine_instances_on_three_maps():
    protocol = load_protocol("paper-study")
    assert "paper-study" in bundled_protocol_names()
    assert len(protocol.instances) == 9
    assert sorted({instance.map_name for instance in protocol.instances}) == [
        "hospital", "office", "warehouse"]
    starts = {instance.grid_map.start for instance in protocol.instances if
              instance.map_name == "warehouse"}
    assert starts == {45, 42}
    blocked = protocol.instance("warehouse-c").grid_map
    assert not blocked.is_free(24)


def test_the_assignment_is_seeded_and_differs_between_participants():
    protocol = load_protocol("paper-study")
    assert protocol.assignment("alice") == protocol.assignment("alice")
    orders = {tuple(protocol.assignment(f"p{i}")[1]) for i in range(20)}
    assert len(orders) > 15
    firsts = [first for i in range(200) for first in protocol.assignment(f"p{i}")[2].values()]
    assert 0.4 < sum(firsts) / len(firsts) < 0.6


@pytest.mark.parametrize(("text", "message"), [
    ("name = 'x'", "missing key 'elicitation'"),
    ("name = 'x'\n[elicitation]\nmap = 'paper'\nobjective = ['shortest']\nlocality = "
     "['region:highways']\nspecificity = ['all']\ncorpus = ['concrete']\n[[instances]]\n"
     "id = 'a'\nmap = 'paper'", "region:highways' is not valid on the map 'paper'"),
    ("name = 'x'\n[elicitation]\nmap = 'paper'\nobjective = ['shortest']\nlocality = "
     "['global']\nspecificity = ['all']\ncorpus = ['concrete']\n[[instances]]\n"
     "id = 'a'\nmap = 'paper'\nstart = 10", "start = 10 must be a corridor or crowded cell"),
    ("name = [", "x.toml: "),
])
def test_bad_protocols_are_refused_with_the_reason(tmp_path, text, message):
    path = tmp_path / "x.toml"
    path.write_text(text)
    with pytest.raises(ProtocolError, match=r"x\.toml") as error:
        load_protocol(path)
    assert message in str(error.value)


def test_serve_refuses_a_bad_protocol_in_one_line(tmp_path):
    run = subprocess.run([sys.executable, "-m", "navexplain", "study", "serve", "nosuch",
                          "--db", str(tmp_path / "s.sqlite")], capture_output=True, text=True,
                         timeout=60)
    assert run.returncode == 2 and len(run.stderr.strip().splitlines()) == 1
    assert "no protocol file or bundled protocol 'nosuch'" in run.stderr
    assert not (tmp_path / "s.sqlite").exists()
