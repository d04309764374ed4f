"""Shared fixtures of the Python tests: the compiled module, the data folder, the jav_sim CLI.

Run by CTest (test `python`) with PYTHONPATH = module folder + python/, TURBOJAV_DATA_DIR and
TURBOJAV_JAV_SIM set; also runnable by hand with the same variables.
"""
import json
import os
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def tc():
    import turbojav_core  # a missing module is a failure, not a skip: CTest registers us only when built

    return turbojav_core


@pytest.fixture(scope="session")
def data_dir():
    return Path(os.environ.get("TURBOJAV_DATA_DIR", REPO / "data"))


@pytest.fixture(scope="session")
def jav_sim():
    exe = os.environ.get("TURBOJAV_JAV_SIM")
    if not exe:
        cands = sorted(REPO.glob("build*/apps/jav_sim"))
        exe = str(cands[0]) if cands else None
    if not exe or not os.access(exe, os.X_OK):
        pytest.skip("jav_sim binary not found (set TURBOJAV_JAV_SIM)")

    def run(*args, parse_json=True):
        p = subprocess.run([exe, *map(str, args)], capture_output=True, text=True, cwd=REPO)
        if p.returncode not in (0, 3):
            raise AssertionError(f"jav_sim {' '.join(map(str, args))} failed ({p.returncode}): {p.stderr}")
        return json.loads(p.stdout) if parse_json else p.stdout

    return run
