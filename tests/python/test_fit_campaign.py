"""fit(): the typed FitCampaignResult against the CLI (`jav_sim fit --json`, --fig3-out)."""
import numpy as np


def test_fit_campaign_to_dict_equals_cli(tc, jav_sim, data_dir, tmp_path):
    c = data_dir / "campaign"
    fig3_csv = tmp_path / "fig3.csv"
    cli = jav_sim("fit", c, "--json", "--throw", "17", "--fig3-out", fig3_csv)
    r = tc.fit(c, throw_id=17)
    assert isinstance(r, tc.FitCampaignResult)
    assert tc.fit_campaign is tc.fit  # the older name of the same function
    assert r.to_dict() == cli  # the same JSON text, parsed
    assert r == cli and r["k"] == cli["k"]  # the dict view
    # Typed fields are the JSON's numbers exactly (JSON doubles round-trip).
    assert r.effect == cli["effect"] and r.param_name == "k"
    assert r.param == cli["k"] and r.param_std == cli["k_std"]
    assert r.rms_normalised == cli["rms_normalised"] and r.message == cli["fit_message"]
    assert r.status in ("converged", "not_converged")
    n = len(cli["throws"])
    for name in ("tape_m", "baseline_distance_m", "final_distance_m", "baseline_error_pct", "final_error_pct"):
        a = getattr(r, name)
        assert isinstance(a, np.ndarray) and a.shape == (n,), name
        np.testing.assert_array_equal(a, [t[name] for t in cli["throws"]], err_msg=name)
    np.testing.assert_array_equal(r.throw_id, [t["throw_id"] for t in cli["throws"]])
    # Fig. 3 arrays equal the CSV the CLI writes (format_double round-trips exactly).
    rows = np.genfromtxt(fig3_csv, delimiter=",", names=True, dtype=None, encoding="utf-8")
    assert set(r.fig3_series) == {"measured", "simulation_A", "simulation_B"}
    for series, cols in r.fig3_series.items():
        sel = rows[rows["series"] == series]
        assert len(sel) > 50, series
        for col in ("t_s", "x_m", "y_m", "phi_deg", "alpha_deg"):
            np.testing.assert_array_equal(cols[col], sel[col], err_msg=f"{series}.{col}")
    # Metrics and per-throw errors as typed objects, equal to the JSON's numbers.
    assert r.baseline.to_dict() == cli["baseline"] and r.final_metrics.to_dict() == cli["final"]
    assert r.final_metrics.median_abs_distance_error_pct == cli["final"]["distance_error_pct"]["median"]
    assert [e.id for e in r.baseline_throws] == [t["throw_id"] for t in cli["throws"]]
    for e, t in zip(r.final_throws, cli["throws"]):
        assert (e.distance_sim_m, e.distance_error_pct, e.rmse_pos_m) == \
            (t["final_distance_m"], t["final_error_pct"], t["final_rmse_m"]), e.id
    assert r.noise.pos_m == cli["sigma_pos_m"] and r.noise.phi_deg == cli["sigma_phi_deg"]
    assert (r.fig3_throw_id, r.fig3_k_simulation_B) == (17, cli["fig3"]["k_simulation_B"])
    assert r.full_param_name == "pitch_damping_quadratic.k"
    assert "k = " in r.brief_report()
