"""The Python API as the README shows it: strings for choices, objects that print as text."""

import navexplain as nx
import numpy as np
import pytest
from navexplain.explanation import PreferenceError
from navexplain.planning import GridMDP, Objective, load_map, solve


def test_readme_quick_start(tmp_path):
    plan = nx.plan("paper", objective="safest")
    assert str(plan) == "safest plan on paper: 20E 21E 22N 17N 12W 11N 6N 1E 2E 3E 4stop"
    explanation = nx.explain(plan, corpus="landmark", specificity="critical")
    assert str(explanation).splitlines() == [
        "1. The robot moves along the corridor in the start.",
        "2. The robot moves along the corridor in the landmark.",
        "3. The robot stops in the destination."]
    answer = nx.ask(plan, "What if grid 13 were blocked?")
    assert str(answer) == answer.text and "grid 13" in answer.text
    run = nx.execute(plan, seed=3)
    frames = run.frames()
    assert frames and all(frame.dtype == np.uint8 and frame.shape[2] == 3 for frame in frames)
    assert run.reached_destination
    path = run.save_gif(tmp_path / "run.gif")
    assert path.read_bytes()[:6] == b"GIF89a"


def test_a_plan_accepts_a_grid_map_and_a_path(tmp_path):
    source = tmp_path / "m.toml"
    source.write_text('layout = """\nS . D\n"""\n')
    assert [s.cell for s in nx.plan(source).route] == [0, 1, 2]
    assert nx.plan(load_map("paper")).objective is Objective.SHORTEST


def test_solve_takes_the_objective_by_name():
    mdp = GridMDP(load_map("paper"))
    assert np.array_equal(solve(mdp, "safest").policy, solve(mdp, Objective.SAFEST).policy)


def test_the_objective_is_given_once():
    plan = nx.plan("paper", "safest")
    with pytest.raises(PreferenceError, match="plan was made for safest"):
        nx.explain(plan, preference=nx.Preference())
    with pytest.raises(PreferenceError, match="not both"):
        nx.explain(plan, corpus="landmark", preference=nx.Preference.parse("safest"))
    same = nx.explain(plan, preference=nx.Preference.parse("safest", corpus="landmark"))
    assert same.texts() == nx.explain(plan, corpus="landmark").texts()


def test_importing_navexplain_loads_no_subpackage():
    import subprocess
    import sys
    code = ("import sys, navexplain; print(sorted(m for m in sys.modules "
            "if m.startswith('navexplain.')))")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0 and result.stdout.strip() == "[]", result.stdout
