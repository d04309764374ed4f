"""track_video(): per-frame arrays on the sample footage, equal to jav_track's CSV; calibration
errors as DataError."""
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

# The sample release clip is rendered with a known truth; the tracker's README-level accuracy
# is a few mm at this camera's ~0.6 mm/px scale: 5 mm bounds the RMS CoM error.
POS_RMS_TOL_M = 0.005


@pytest.fixture(scope="module")
def tracked(tc, data_dir):
    if not hasattr(tc, "track_video"):
        pytest.skip("turbojav_core built without the OpenCV tracker")
    return tc.track_video(data_dir / "footage" / "sample_release.mp4")


def test_track_arrays(tracked, data_dir):
    r = tracked
    n = r["n_frames"]
    assert r["status"] == "ok" and n > 10
    assert r["frame"].dtype == np.int64 and r["found"].dtype == np.bool_
    for k in ("t_s", "x_m", "y_m", "phi_deg", "u_px", "v_px", "quality"):
        assert r[k].shape == (n,) and r[k].dtype == np.float64, k
    assert np.all(np.isnan(r["x_m"][~r["found"]]))
    # Per-frame 1-sigma (m, m, deg): positive where found, NaN where not.
    for k in ("sigma_along_m", "sigma_cross_m", "sigma_phi_deg"):
        assert r[k].shape == (n,) and r[k].dtype == np.float64, k
        assert np.all(r[k][r["found"]] > 0) and np.all(np.isnan(r[k][~r["found"]])), k
    # Flags are per frame; a flagged (inconsistent) frame is still a found frame with its values.
    for k in ("partial", "inconsistent"):
        assert r[k].shape == (n,) and r[k].dtype == np.bool_, k
    assert not np.any(r["inconsistent"] & ~r["found"])
    truth = np.genfromtxt(data_dir / "footage" / "sample_release.truth.csv", delimiter=",", names=True)
    m = r["found"] & (np.arange(n) < len(truth))
    idx = r["frame"][m]
    np.testing.assert_allclose(r["t_s"][m], truth["t_s"][idx], atol=1e-9)
    err = np.hypot(r["x_m"][m] - truth["x_m"][idx], r["y_m"][m] - truth["y_m"][idx])
    assert np.sqrt(np.mean(err ** 2)) < POS_RMS_TOL_M


def test_track_equals_cli(tracked, data_dir, tmp_path):
    exe = os.environ.get("TURBOJAV_JAV_TRACK")
    if not exe:
        pytest.skip("jav_track binary not given (TURBOJAV_JAV_TRACK)")
    out = tmp_path / "t.csv"
    subprocess.run([exe, str(data_dir / "footage" / "sample_release.mp4"), "--out", str(out)],
                   check=True, capture_output=True)
    assert out.read_text() == tracked["csv"]


def test_calibration_errors(tc, tmp_path):
    if not hasattr(tc, "read_calibration"):
        pytest.skip("turbojav_core built without the OpenCV tracker")
    bad = tmp_path / "bad.calib.json"
    bad.write_text('{"camera": "field", "fps": -60, "points": []}')
    with pytest.raises(tc.DataError, match="bad.calib.json"):
        tc.read_calibration(bad)
    with pytest.raises(tc.DataError, match="calib"):
        tc.track_video(tmp_path / "clip.mp4")
