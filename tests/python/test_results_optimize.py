"""Results as data, part 2: the optimal release, the distance map, the release scatter and the
campaign's release estimates bound under their C++ names (OptimizeResult, DistanceMap,
DispersionResult, RobustResult, CampaignScatter, CampaignReleases), typed fields equal to the
entries of to_dict(), to_dict() equal to the CLI's JSON, series as numpy arrays, and
to_dataframe() with pandas optional (also FitCampaignResult's per-throw table)."""
import numpy as np
import pytest

# Quick settings (the comparisons are exact: the CLI runs the same engine code with them).
QUICK = {"starts": 1, "global_evals": 200, "local_evals": 200}
FAST = 1e-6  # rtol = atol of the flights; both sides use it


def _dataframe_or_import_error(result, columns):
    """to_dataframe() equals the columns, or (pandas missing) raises ImportError naming pandas."""
    try:
        import pandas  # noqa: F401
    except ImportError:
        with pytest.raises(ImportError, match="pandas"):
            result.to_dataframe()
        return
    df = result.to_dataframe()
    assert list(df.columns) == list(columns)
    for k, v in columns.items():
        assert list(df[k]) == list(v), k


def test_optimize_result_is_typed_and_its_dict_is_the_cli_json(tc, jav_sim):
    r = tc.optimize(16, 2.0, theta0_deg=40, rtol=FAST, **QUICK)
    assert type(r).__name__ == "OptimizeResult"
    d = r.to_dict()
    cli = jav_sim("optimize", "--json", "--theta0", "40", "--rtol", FAST, "--starts", 1,
                  "--global-evals", 200, "--local-evals", 200)
    assert d == cli and r == cli
    for k in ("status", "message", "V0_mps", "y0_m", "theta0_deg", "alpha0_deg", "phidot0_rad_s",
              "distance_m", "flight_time_s", "apex_m", "starts_agree", "spread_distance_m",
              "n_evals", "model", "fixed", "at_bound", "curvature"):
        assert getattr(r, k) == d[k], k
    assert r.status == "ok" and r.fixed["theta0"] and r.theta0_deg == 40
    s = r.starts()
    assert s["method"] == [x["method"] for x in d["starts"]]
    for k in ("theta0_deg", "alpha0_deg", "phidot0_rad_s", "distance_m", "n_evals"):
        assert isinstance(s[k], np.ndarray) and list(s[k]) == [x[k] for x in d["starts"]], k
    assert s["n_evals"].dtype == np.int64
    assert "theta0" in r.brief_report()
    _dataframe_or_import_error(r, s)


def test_distance_map_is_typed_and_its_table_is_the_cli_csv(tc, jav_sim):
    m = tc.distance_map(16, 2.0, [35, 45], grid=5, k=0.0, rtol=FAST)
    assert type(m).__name__ == "DistanceMap"
    assert m.status == "ok" and m.message == ""
    assert m.distance_m.shape == (2, 5, 5)
    np.testing.assert_array_equal(m.theta0_deg, [35.0, 45.0])
    # The dict view keeps the old dict's keys and arrays.
    assert set(m.keys()) == {"V0_mps", "y0_m", "theta0_deg", "alpha0_deg", "phidot0_rad_s",
                             "distance_m", "n_threads", "model"}
    np.testing.assert_array_equal(m["distance_m"], m.distance_m)
    t = m.table()
    csv = jav_sim("map", "--theta0", "35,45", "--grid", "5", "--k", "0", "--rtol", FAST,
                  parse_json=False)
    cli = np.genfromtxt(csv.splitlines(), delimiter=",", names=True)
    assert list(t) == list(cli.dtype.names)
    for k in t:
        np.testing.assert_array_equal(t[k], cli[k])  # the CSV is written at full precision
    np.testing.assert_array_equal(t["distance_m"], m.distance_m.ravel())
    best = m.distance_m[0].max()
    assert f"{best:.6g}" in m.brief_report()  # one line per theta0 with its longest flight
    _dataframe_or_import_error(m, t)


def test_dispersion_result_fields_equal_its_dict(tc):
    r = tc.dispersion(16.0, 42.45, -0.48, -0.458, 2.0, samples=32, marks_m=[25.0], rtol=FAST)
    d = r.to_dict()
    assert r == d
    assert r.status == d["status"] == "ok" and r.message == d["message"]
    for k in ("n_samples", "seed", "n_flights", "fraction_beyond_alpha_range", "aim", "scatter",
              "sobol", "model"):
        assert getattr(r, k) == d[k], k
    assert r.distance == d["distance_m"]
    np.testing.assert_array_equal(r.marks_m, [m["mark_m"] for m in d["marks"]])
    np.testing.assert_array_equal(r.mark_probability, [m["probability"] for m in d["marks"]])
    s = r.samples()
    assert list(s) == ["V0_mps", "theta0_deg", "alpha0_deg", "phidot0_rad_s", "y0_m", "wind_mps",
                       "distance_m", "time_beyond_table_s"]
    np.testing.assert_array_equal(np.column_stack([s[k] for k in list(s)[:6]]), r.inputs)
    np.testing.assert_array_equal(s["distance_m"], r.distance_m)
    _dataframe_or_import_error(r, s)


def test_dispersion_samples_equal_the_cli_csv(tc, jav_sim, tmp_path):
    r = tc.dispersion(16.0, 42.45, -0.48, -0.458, 2.0, samples=16, sobol=False, rtol=FAST)
    out = tmp_path / "samples.csv"
    jav_sim("dispersion", "--samples", 16, "--no-sobol", "--rtol", FAST, "--out", out,
            parse_json=False)
    cli = np.genfromtxt(out, delimiter=",", names=True)
    s = r.samples()
    assert list(s) == list(cli.dtype.names)
    for k in s:
        np.testing.assert_array_equal(s[k], cli[k])


def test_robust_result_is_bound_under_its_cpp_name(tc):
    zero = {"sd_V0_mps": 0.0, "sd_theta0_deg": 0.0, "sd_alpha0_deg": 0.0, "sd_phidot0_rad_s": 0.0,
            "sd_y0_m": 0.0}
    r = tc.optimize(16.0, 2.0, robust="p10", robust_samples=16, check_samples=16, rtol=FAST,
                    starts=0, global_evals=200, **zero)
    assert type(r).__name__ == "RobustResult" and tc.RobustOptimizeResult is tc.RobustResult
    d = r.to_dict()
    assert r == d and r.status == d["status"] == "ok" and r.message == d["message"]
    for k in ("V0_mps", "y0_m", "theta0_deg", "alpha0_deg", "phidot0_rad_s", "stat",
              "stat_distance_m", "gain_m", "n_samples", "seed", "n_evals", "n_flights", "model"):
        assert getattr(r, k) == d[k], k
    assert r.searched == [d["searched"][k] for k in ("theta0_deg", "alpha0_deg", "phidot0_rad_s")]
    assert (r.searched_gain_m, r.searched_gain_se_m, r.significant) == (
        d["searched"]["gain_m"], d["searched"]["gain_se_m"], d["searched"]["significant"])
    assert r.move == [d["moves"][k] for k in ("theta0_deg", "alpha0_deg", "phidot0_rad_s")]
    assert r.why == [d["moves"]["why"][k] for k in ("theta0", "alpha0", "phidot0")]
    c = d["check"]
    assert (r.n_check, r.check_seed, r.check_stat_distance_m, r.check_nominal_stat_distance_m,
            r.check_searched_stat_distance_m, r.check_holds) == (
        c["n_samples"], c["seed"], c["stat_distance_m"], c["nominal_stat_distance_m"],
        c["searched_stat_distance_m"], c["holds"])
    n = r.nominal
    assert type(n).__name__ == "OptimizeResult"
    assert (n.theta0_deg, n.distance_m, r.nominal_stat_distance_m) == (
        d["nominal"]["theta0_deg"], d["nominal"]["distance_m"], d["nominal"]["stat_distance_m"])


def test_campaign_releases_are_typed_and_equal_the_cli(tc, jav_sim, data_dir):
    c = data_dir / "campaign"
    r = tc.estimate_release(str(c))
    assert type(r).__name__ == "CampaignReleases"
    d = r.to_dict()
    assert d == jav_sim("release", str(c), "--json") and r == d
    assert r.status == "ok" and r.message == ""
    assert (r.campaign, r.aero_source, r.warnings) == (d["campaign"], d["aero"], d["warnings"])
    ids = [t["throw_id"] for t in d["throws"]]
    np.testing.assert_array_equal(r.throw_id, ids)
    assert len(r.estimates) == len(ids) == 35
    e = r.estimates[4]
    assert type(e).__name__ == "ReleaseEstimate"
    want = dict(d["throws"][4])
    want.pop("throw_id")
    assert e.to_dict() == want
    t = r.table()
    for k in ("V0_mps", "theta0_deg_std", "y0_m", "chi2_reduced"):
        assert isinstance(t[k], np.ndarray) and list(t[k]) == [x[k] for x in d["throws"]], k
    assert t["terms"] == [x["terms"] for x in d["throws"]]
    assert r.brief_report().count("\n") == len(ids) - 1
    _dataframe_or_import_error(r, t)


def test_campaign_scatter_is_typed(tc, data_dir):
    s = tc.campaign_scatter(str(data_dir / "campaign"))
    assert type(s).__name__ == "CampaignScatter"
    d = s.to_dict()
    assert s.median == d["median"] and s.sd == d["sd"]
    assert s.n_throws == d["n_throws"] == 35 and s.notes == d["notes"]
    for k in ("covariance", "sample_covariance", "estimation_covariance"):
        assert getattr(s, k).shape == (5, 5)
        np.testing.assert_array_equal(getattr(s, k), d[k])
    assert s["n_throws"] == 35  # readable as the dict it was


def test_fit_campaign_table_is_the_json_throws(tc, jav_sim, data_dir):
    c = data_dir / "campaign"
    r = tc.fit(c)
    cli = jav_sim("fit", c, "--json")
    t = r.table()
    assert list(t) == ["throw_id", "tape_m", "baseline_distance_m", "final_distance_m",
                       "baseline_error_pct", "final_error_pct", "baseline_rmse_m", "final_rmse_m",
                       "baseline_phi_rmse_deg", "final_phi_rmse_deg", "baseline_alpha_amp_ratio",
                       "final_alpha_amp_ratio", "distance_track_m", "apex_meas_m", "baseline_apex_m",
                       "final_apex_m", "baseline_alpha_rmse_deg", "final_alpha_rmse_deg"]
    assert set(t) == set(cli["throws"][0])  # every key of the JSON's rows, nothing else
    for k, v in t.items():
        assert isinstance(v, np.ndarray) and list(v) == [x[k] for x in cli["throws"]], k
    _dataframe_or_import_error(r, t)
