"""Results as data: the engine's result structs bound under their C++ names, typed fields that
agree with to_dict(), and to_dict() equal to the CLI's JSON."""
import numpy as np
import pytest

FIG3 = (14.4, 37.2, 13.8, -5.35, 2.21)


def test_sim_result_to_dict_is_the_cli_json(tc, jav_sim):
    r = tc.simulate(*FIG3, k=0.9, method="dopri5")
    cli = jav_sim("simulate", "--json", "--method", "dopri5")
    assert r.to_dict() == r.summary()
    assert r.to_dict() == cli  # same engine code, same JSON writer (sim_result_json)
    assert r.status == cli["status"] == "landed"


def test_release_estimate_is_typed(tc, jav_sim, data_dir):
    p = data_dir / "campaign" / "tracks" / "release" / "throw_05.csv"
    e = tc.estimate_release(p)
    assert type(e).__name__ == "ReleaseEstimate"
    d = e.to_dict()
    assert d == jav_sim("release", p, "--json")
    assert e == d and e["V0_mps"] == d["V0_mps"] and "theta0_deg" in e and set(e.keys()) == set(d)
    # Typed fields are the same numbers as the JSON (written at full precision).
    for k in ("V0_mps", "theta0_deg", "phi0_deg", "alpha0_deg", "phidot0_rad_s", "y0_m",
              "V0_mps_std", "theta0_deg_std", "alpha0_deg_std", "phidot0_rad_s_std", "y0_m_std",
              "n_samples", "n_outliers", "chi2_reduced", "terms", "method", "message"):
        assert getattr(e, k) == d[k], k
    assert e.status == "ok"
    cov = e.covariance
    assert cov.shape == (5, 5)
    np.testing.assert_allclose(cov, cov.T, rtol=0, atol=1e-12 * np.abs(cov).max())  # rounding
    assert e.V0_mps_std == pytest.approx(np.sqrt(cov[0, 0]), rel=1e-12)
    assert "V0" in e.brief_report()


def test_aero_reduction_is_typed(tc, jav_sim, data_dir):
    wt = data_dir / "campaign" / "wind_tunnel.csv"
    r = tc.reduce_wind_tunnel(wt)
    assert type(r).__name__ == "AeroReduction"
    d = r.to_dict()
    assert d == jav_sim("aero", wt, "--json") and r == d
    assert (r.re_min, r.re_max, r.re_ref, r.slope_rule) == (d["re_min"], d["re_max"], d["re_ref"],
                                                           d["slope_rule"])
    assert r.checks == d["checks"] and r.warnings == d["warnings"]
    failed = [w for w in d["warnings"] if w.startswith("check failed: ")]
    assert r.status == ("warnings" if failed else "ok")
    assert (r.message == "") == (not failed)
    t = r.table()
    assert list(t["alpha_deg"]) == [a["alpha_deg"] for a in d["alphas"]]
    assert list(t["Cm"]) == [a["Cm"] for a in d["alphas"]]
    assert list(t["n"]) == [a["n"] for a in d["alphas"]]
    np.testing.assert_array_equal(r.aero_table.alpha_deg, tc.aero_table_from_wind_tunnel(wt).alpha_deg)
    try:
        import pandas  # noqa: F401
    except ImportError:
        with pytest.raises(ImportError, match="pandas"):
            r.to_dataframe()
    else:
        assert list(r.to_dataframe()["Cd"]) == list(t["Cd"])
