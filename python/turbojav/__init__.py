"""turbojav: Python side of the turbo-jav flight-simulation engine.

The compiled engine is the module ``turbojav_core`` (pybind11); this package adds the plotting
layer (:mod:`turbojav.plotting`), small campaign readers (:mod:`turbojav.campaign`) and the
one-command study report (``python -m turbojav.report OUT_DIR``).

Units: SI, angles in degrees at every interface (suffix ``_deg``), rates in rad/s.
"""
import os
from pathlib import Path

__all__ = ["data_dir", "core", "jav_sim_path"]

_PKG_DATA = Path(__file__).resolve().parent / "data"
_SOURCE_DATA = Path(__file__).resolve().parents[2] / "data"

# An installed package carries the bundled data; the engine finds it through TURBOJAV_DATA_DIR.
if not os.environ.get("TURBOJAV_DATA_DIR") and (_PKG_DATA / "aero_coefficients.csv").is_file():
    os.environ["TURBOJAV_DATA_DIR"] = str(_PKG_DATA)


def data_dir() -> Path:
    """Folder of the bundled data: $TURBOJAV_DATA_DIR, else the installed package's data/,
    else the source tree's data/ (running from a clone)."""
    env = os.environ.get("TURBOJAV_DATA_DIR")
    if env:
        return Path(env)
    if (_PKG_DATA / "aero_coefficients.csv").is_file():
        return _PKG_DATA
    return _SOURCE_DATA


def core():
    """The compiled module turbojav_core, or None if it is not built/installed (the plotting
    functions work without it; the report then says which parts are missing)."""
    try:
        import turbojav_core  # noqa: PLC0415
    except ImportError:
        return None
    return turbojav_core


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
