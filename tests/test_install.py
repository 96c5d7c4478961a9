"""The install a user gets: the wheel's contents, and a fresh virtual environment outside
the repository running the command line and the Python quick start."""

import os
import subprocess
import sys
import venv
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("planning", "explanation", "sim", "assets")
QUICK_START = """
import navexplain as nx
plan = nx.plan("paper", objective="safest")
print(nx.explain(plan, corpus="landmark"))
print(nx.ask(plan, "What if grid 13 were blocked?"))
run = nx.execute(plan, seed=3)
print(len(run.frames()), run.save_gif("run.gif"))
"""


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("wheel")
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(folder),
                    str(ROOT)], check=True, capture_output=True, timeout=600)
    (built,) = folder.glob("navexplain-*.whl")
    return built


def _source_files() -> set[str]:
    """Every file of the source tree that must ship, as its path inside the wheel."""
    files = {f"navexplain/{name}" for name in ("__init__.py", "__main__.py")}
    for package in PACKAGES:
        for path in (ROOT / package).rglob("*"):
            if path.is_file() and "__pycache__" not in path.parts and path.suffix != ".pyc":
                files.add(f"navexplain/{path.relative_to(ROOT).as_posix()}")
    return files


def test_the_wheel_holds_every_module_and_asset_and_nothing_else_on_top(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    missing = _source_files() - names
    assert not missing, f"left out of the wheel: {sorted(missing)[:10]}"
    tops = {name.split("/")[0] for name in names}
    assert {top for top in tops if not top.endswith(".dist-info")} == {"navexplain"}, tops
    assert not any(name.startswith("navexplain/tests/") for name in names)


def test_empty_folders_named_like_the_subpackages_change_nothing(tmp_path):
    for name in ("planning", "sim", "assets", "explanation"):
        (tmp_path / name).mkdir()
    code = ("import navexplain.planning as p, navexplain.assets as a; "
            "print(p.__file__); print(p.load_map('paper').name)")
    result = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True,
                            text=True, env={**os.environ, "PYTHONPATH": ""})
    assert result.returncode == 0, result.stderr
    location, name = result.stdout.split()
    assert not location.startswith(str(tmp_path)) and name == "paper"


@pytest.mark.slow
def test_a_fresh_venv_outside_the_repository_runs_the_demo_and_the_quick_start(
        wheel, tmp_path):
    environment = tmp_path / "venv"
    venv.create(environment, with_pip=True)
    python = environment / "bin" / "python"
    install = subprocess.run([str(python), "-m", "pip", "install", "-q", str(wheel)],
                             capture_output=True, text=True, timeout=900)
    assert install.returncode == 0, install.stderr[-2000:]
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    clean = {key: value for key, value in os.environ.items()
             if key not in ("PYTHONPATH", "VIRTUAL_ENV")}
    demo = subprocess.run([str(environment / "bin" / "navexplain"), "demo", "--out", "demo"],
                          cwd=elsewhere, capture_output=True, text=True, timeout=600, env=clean)
    assert demo.returncode == 0, demo.stderr[-2000:]
    assert {"transcript.json", "trace.json", "narration.txt", "run.gif"} <= {
        path.name for path in (elsewhere / "demo").iterdir()}
    quick = subprocess.run([str(python), "-c", QUICK_START], cwd=elsewhere, capture_output=True,
                           text=True, timeout=600, env=clean)
    assert quick.returncode == 0, quick.stderr[-2000:]
    assert "1. The robot moves along the corridor in the start." in quick.stdout
    assert (elsewhere / "run.gif").read_bytes()[:6] == b"GIF89a"
