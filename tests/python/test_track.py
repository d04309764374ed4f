"""track_video(): a TrackResult with per-frame arrays on the sample footage, equal to jav_track's CSV; calibration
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


def test_track_arrays(tc, tracked, data_dir):
    r = tracked
    assert isinstance(r, tc.TrackResult)
    n = r.n_frames
    assert r.status == "ok" and n > 10
    assert r.frame.dtype == np.int64 and r.found.dtype == np.bool_
    for k in ("t_s", "x_m", "y_m", "phi_deg", "u_px", "v_px", "quality"):
        assert getattr(r, k).shape == (n,) and getattr(r, k).dtype == np.float64, k
    assert np.all(np.isnan(r.x_m[~r.found]))
    # Per-frame 1-sigma (m, m, deg): positive where found, NaN where not.
    for k in ("sigma_along_m", "sigma_cross_m", "sigma_phi_deg"):
        v = getattr(r, k)
        assert v.shape == (n,) and v.dtype == np.float64, k
        assert np.all(v[r.found] > 0) and np.all(np.isnan(v[~r.found])), k
    # Flags are per frame; a flagged (inconsistent) frame is still a found frame with its values.
    for k in ("partial", "inconsistent"):
        assert getattr(r, k).shape == (n,) and getattr(r, k).dtype == np.bool_, k
    assert not np.any(r.inconsistent & ~r.found)
    truth = np.genfromtxt(data_dir / "footage" / "sample_release.truth.csv", delimiter=",", names=True)
    m = r.found & (np.arange(n) < len(truth))
    idx = r.frame[m]
    np.testing.assert_allclose(r.t_s[m], truth["t_s"][idx], atol=1e-9)
    err = np.hypot(r.x_m[m] - truth["x_m"][idx], r.y_m[m] - truth["y_m"][idx])
    assert np.sqrt(np.mean(err ** 2)) < POS_RMS_TOL_M


def test_track_result_is_typed_and_its_dict_is_the_old_one(tracked):
    r = tracked
    t = r.table()
    assert list(t) == ["frame", "found", "partial", "inconsistent", "t_s", "x_m", "y_m", "phi_deg", "u_px",
                       "v_px", "tip_u_px", "tip_v_px", "length_m", "quality", "sigma_along_m",
                       "sigma_cross_m", "sigma_phi_deg"]
    for k, v in t.items():
        np.testing.assert_array_equal(v, getattr(r, k), err_msg=k)
    d = r.to_dict()  # the dict track_video() returned before, key for key
    assert list(d) == ["status", "message", "warnings", "n_frames", "n_found", "container_fps", "width_px",
                       "height_px", "noise_sigma", *t, "csv", "calibration", "brief_report"]
    assert (d["status"], d["n_frames"], d["n_found"], d["csv"], d["brief_report"]) == \
        (r.status, r.n_frames, r.n_found, r.csv(), r.brief_report())
    np.testing.assert_array_equal(r["x_m"], r.x_m)
    cal = r.calibration
    assert set(cal) == set(d["calibration"]) and cal["fps"] == d["calibration"]["fps"] > 0
    np.testing.assert_array_equal(cal["homography"], d["calibration"]["homography"])
    try:
        import pandas  # noqa: F401
    except ImportError:
        with pytest.raises(ImportError, match="pandas"):
            r.to_dataframe()
        return
    df = r.to_dataframe()
    assert list(df.columns) == list(t) and len(df) == r.n_frames


def test_track_equals_cli(tracked, data_dir, tmp_path):
    exe = os.environ.get("TURBOJAV_JAV_TRACK")
    if not exe:
        pytest.skip("jav_track binary not given (TURBOJAV_JAV_TRACK)")
    out = tmp_path / "t.csv"
    subprocess.run([exe, str(data_dir / "footage" / "sample_release.mp4"), "--out", str(out)],
                   check=True, capture_output=True)
    assert out.read_text() == tracked.csv()


def test_calibration_errors(tc, tmp_path):
    if not hasattr(tc, "read_calibration"):
        pytest.skip("turbojav_core built without the OpenCV tracker")
    bad = tmp_path / "bad.calib.json"
    bad.write_text('{"camera": "field", "fps": -60, "points": []}')
    with pytest.raises(tc.DataError, match="bad.calib.json"):
        tc.read_calibration(bad)
    with pytest.raises(tc.DataError, match="calib"):
        tc.track_video(tmp_path / "clip.mp4")
