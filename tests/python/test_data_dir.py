"""turbojav_core.data_dir / set_data_dir: the engine's data folder is an explicit API (no hidden
environment changes), and the Python package agrees with it."""
import os
from pathlib import Path

import turbojav


def test_data_dir_follows_the_search(tc, data_dir):
    # CTest sets TURBOJAV_DATA_DIR (by hand: unset, the source tree's data/); the module leaves
    # the choice to the engine's search and sets no environment variable itself.
    assert Path(tc.data_dir()).resolve() == data_dir.resolve()
    assert tc.default_data_dir() == tc.data_dir()
    assert turbojav.data_dir() == Path(tc.data_dir())
    if "TURBOJAV_DATA_DIR" not in os.environ:
        assert not any(c["source"] == "set_data_dir" and c["usable"] for c in tc.data_dir_candidates())


def test_set_data_dir_wins_and_clears(tc, tmp_path):
    before = tc.data_dir()
    try:
        tc.set_data_dir(str(tmp_path))
        assert tc.data_dir() == str(tmp_path)
        cands = tc.data_dir_candidates()
        assert [c["source"] for c in cands][:2] == ["set_data_dir", "TURBOJAV_DATA_DIR"]
        assert cands[0] == {"source": "set_data_dir", "path": str(tmp_path), "usable": True}
    finally:
        tc.set_data_dir("")
    assert tc.data_dir() == before


def test_engine_missing_is_an_installation_error(monkeypatch):
    monkeypatch.setattr(turbojav, "core", lambda: None)
    try:
        turbojav.engine()
    except ImportError as e:
        assert "installation error" in str(e) and "pip install ." in str(e)
    else:
        raise AssertionError("engine() returned without turbojav_core")
