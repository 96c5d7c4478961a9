"""The import rules of the layout: planning and explanation never need pybullet."""

import subprocess
import sys

import pytest

CHECK = """
import sys
sys.modules['pybullet'] = None  # any import of pybullet now fails
import {package}
assert 'pybullet' not in [m for m in sys.modules if sys.modules[m] is not None]
"""


@pytest.mark.parametrize("package", ["navexplain.planning", "navexplain.explanation"])
def test_package_imports_without_pybullet(package):
    result = subprocess.run([sys.executable, "-c", CHECK.format(package=package)],
                            capture_output=True, text=True)
    assert result.returncode == 0, result.stderr


def test_planning_imports_no_other_navexplain_package():
    code = ("import sys, navexplain.planning; bad = [m for m in sys.modules if "
            "m.split('.')[:2] in (['navexplain', 'explanation'], ['navexplain', 'sim'])]; "
            "print(bad); assert not bad")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stdout + result.stderr


def test_cli_start_does_not_import_pybullet():
    code = ("import sys; from navexplain.sim.cli import build_parser; build_parser(); "
            "assert 'pybullet' not in sys.modules and 'numba' not in sys.modules")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
