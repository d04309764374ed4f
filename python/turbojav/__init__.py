"""turbojav: Python side of the turbo-jav flight-simulation engine.

The compiled engine is the module ``turbojav_core`` (pybind11); this package adds the plotting
layer (:mod:`turbojav.plotting`), plain CSV readers for the plots (:mod:`turbojav.campaign`) and
the one-command study report (``python -m turbojav.report OUT_DIR``). All physics is the
engine's: without ``turbojav_core`` the package can plot given arrays, and :func:`engine` raises
an ImportError that says how to build or install it.

Units: SI, angles in degrees at every interface (suffix ``_deg``), rates in rad/s.
"""
import os
from pathlib import Path

__all__ = ["data_dir", "core", "engine", "jav_sim_path", "ENGINE_FIX", "ENGINE_MISSING"]

_PKG_DATA = Path(__file__).resolve().parent / "data"
_SOURCE_DATA = Path(__file__).resolve().parents[2] / "data"

ENGINE_FIX = ("build it in the clone (bash scripts/setup.sh) and put build/bindings and python/ "
              "on PYTHONPATH, or install the package (pip install . in the clone)")
ENGINE_MISSING = ("the compiled engine turbojav_core is not importable: an installation error, "
                  "not a mode of this package. Fix: " + ENGINE_FIX)


def data_dir() -> Path:
    """The engine's data folder (turbojav_core.data_dir(): set_data_dir(), $TURBOJAV_DATA_DIR,
    the installed data, the source tree's data/). Without the engine the same order in Python:
    $TURBOJAV_DATA_DIR, the installed package's data/, the source tree's data/."""
    tc = core()
    if tc is not None and hasattr(tc, "data_dir"):
        return Path(tc.data_dir())
    env = os.environ.get("TURBOJAV_DATA_DIR")
    if env:
        return Path(env)
    if (_PKG_DATA / "aero_coefficients.csv").is_file():
        return _PKG_DATA
    return _SOURCE_DATA


def core():
    """The compiled module turbojav_core, or None if it is not built/installed (the plotting
    functions work without it; the report then marks every engine part "not available" with the
    fix). Use :func:`engine` where the engine is required."""
    try:
        import turbojav_core  # noqa: PLC0415
    except ImportError:
        return None
    return turbojav_core


def engine():
    """The compiled module turbojav_core; ImportError naming the fix if it is missing."""
    tc = core()
    if tc is None:
        raise ImportError(ENGINE_MISSING)
    return tc


def jav_sim_path():
    """Path of the jav_sim binary: $TURBOJAV_JAV_SIM, else <clone>/build*/apps/jav_sim, else
    None."""
    env = os.environ.get("TURBOJAV_JAV_SIM")
    if env and os.access(env, os.X_OK):
        return Path(env)
    root = Path(__file__).resolve().parents[2]
    build = os.environ.get("TURBOJAV_BUILD_DIR", "build")
    for cand in [root / build / "apps" / "jav_sim", *sorted(root.glob("build*/apps/jav_sim"))]:
        if cand.is_file() and os.access(cand, os.X_OK):
            return cand
    return None
