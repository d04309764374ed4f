"""analyze(): the typed AnalysisResult against the CLI -- every typed field equals the number of
`jav_sim analyze --json` it stands for (JSON doubles round-trip exactly, so the comparisons are
exact), the tables equal the JSON's rows and the report folder's CSVs, and the Python defaults
are the CLI's."""
import re

import numpy as np
import pytest

# A reduced candidate list keeps the run short (about 2 s); the default run is the report's.
ARGS = dict(candidates=["pitch_damping_quadratic", "wind"], max_effects=1, cv_folds=3)
CLI_ARGS = ("--candidates", "pitch_damping_quadratic,wind", "--max-effects", "1", "--cv-folds", "3")


@pytest.fixture(scope="module")
def run(tc, jav_sim, data_dir, tmp_path_factory):
    c = data_dir / "campaign"
    rep = tmp_path_factory.mktemp("analyze_report")
    a = tc.analyze(c, report_dir=rep, **ARGS)
    cli = jav_sim("analyze", c, "--json", "--quiet", *CLI_ARGS)
    return a, cli, rep


def _csv(path):
    return np.genfromtxt(path, delimiter=",", names=True, dtype=None, encoding="utf-8")


def test_to_dict_and_scalars(tc, run):
    a, cli, _ = run
    assert isinstance(a, tc.AnalysisResult)
    assert a.to_dict() == cli and a == cli  # the dict view
    assert a.status == cli["status"] and a.explanation == cli["explanation"]
    assert a.release_camera_suspect == cli["release_camera_suspect"]
    assert a.context.n_throws == cli["n_throws"] == 35
    assert a.context.campaign_dir == cli["campaign"]
    assert a.context.noise.pos_m == cli["noise"]["flight_pos_m"]
    assert a.context.noise.phi_deg == cli["noise"]["flight_phi_deg"]
    assert a.baseline.to_dict() == cli["baseline"] and a.final_metrics.to_dict() == cli["final"]
    for k in ("rms_normalised", "bic", "cv_rmse_m", "chi2", "n_residuals", "cv_tape_rmse_m"):
        assert getattr(a.nominal_fit, k) == cli["nominal_fit"][k], k
    for k in ("rms_normalised", "bic", "cv_rmse_m"):
        assert getattr(a.final_fit, k) == cli["final_fit"][k], k
    assert a.instrument_correction.neutral() == ("instrument_correction" not in cli)
    sig = cli["signatures"]
    assert a.signatures.amp_ratio == sig["alpha_amplitude_ratio_sim_over_meas"]
    assert a.signatures.phase_drift_s == sig["pitch_phase_drift_s"]
    assert a.signatures.decay_meas_1_s == sig["alpha_decay_rate_measured_1_s"]


def test_checks_terms_candidates_evidence(run):
    a, cli, _ = run
    assert len(a.data_checks) == len(cli["data_checks"]) > 0
    for c, j in zip(a.data_checks, cli["data_checks"]):
        assert (c.name, c.value, c.expected, c.tolerance, c.verdict, c.basis, c.points_to) == \
            (j["name"], j["value"], j["expected"], j["tolerance"], j["verdict"], j["basis"], j["points_to"])
    assert len(a.selected_terms) == len(cli["selected"]) == 1
    for t, j in zip(a.selected_terms, cli["selected"]):
        assert (t.name, t.kind) == (j["effect"], j["kind"])
        assert dict(zip(t.param_names, t.params)) == j["params"]
        assert dict(zip(t.param_names, t.params_std)) == j["params_std"]
        assert a.candidates[t.candidate].accepted
    assert a.selected == [j["effect"] for j in cli["selected"]]
    # The typed list is in the order tried; the JSON sorts by BIC (stable).
    ranked = sorted(a.candidates, key=lambda c: c.bic)
    assert len(ranked) == len(cli["candidates"]) >= 2
    for c, j in zip(ranked, cli["candidates"]):
        assert (c.effect, c.kind, c.bic, c.delta_bic, c.rms_normalised, c.distance_shift_m) == \
            (j["effect"], j["kind"], j["bic"], j["delta_bic"], j["rms_normalised"], j["distance_shift_m"])
        assert 100 * c.rms_reduction == j["rms_reduction_pct"]
        assert (c.cv_rmse_m, c.cv_tape_rmse_m) == (j["cv_rmse_m"], j["cv_tape_rmse_m"])  # None = null
        assert (c.plausible, c.accepted, c.reason) == (j["plausible"], j["accepted"], j["reason"])
        assert dict(zip(c.param_names, c.params)) == j["params"]
    assert any(c.cv_rmse_m is None for c in a.candidates)  # the rejected one is not cross-validated
    assert [e.effect for e in a.evidence] == [j["effect"] for j in cli["evidence"]]
    for e, j in zip(a.evidence, cli["evidence"]):
        assert (e.r_moment, e.r_force, e.r_total, e.implied) == \
            (j["r_moment"], j["r_force"], j["r_total"], j["implied_param_change"])


def test_tables_equal_the_json_and_the_report_csvs(run):
    a, cli, rep = run
    t = a.table()
    assert list(t) == ["throw_id", "tape_m", "baseline_distance_m", "final_distance_m",
                       "baseline_error_pct", "final_error_pct", "baseline_rmse_m", "final_rmse_m",
                       "baseline_phi_rmse_deg", "final_phi_rmse_deg"]
    assert set(t) == set(cli["throws"][0])
    for k, v in t.items():
        assert isinstance(v, np.ndarray) and list(v) == [x[k] for x in cli["throws"]], k
    np.testing.assert_array_equal(a.throw_id, t["throw_id"])
    assert [e.id for e in a.final_throws] == list(t["throw_id"])
    assert [e.distance_error_pct for e in a.final_throws] == list(t["final_error_pct"])
    cand = a.table("candidates")
    assert list(cand["effect"]) == [c.effect for c in a.candidates]
    assert list(cand["accepted"]) == [c.accepted for c in a.candidates] and cand["accepted"].dtype == np.bool_
    np.testing.assert_array_equal(cand["cv_rmse_m"], [np.nan if c.cv_rmse_m is None else c.cv_rmse_m
                                                      for c in a.candidates])
    # The report folder's CSVs hold the same numbers (format_double round-trips exactly).
    res, csv = a.table("residuals"), _csv(rep / "residuals_nominal.csv")
    assert list(res) == list(csv.dtype.names) and len(res["t_s"]) == len(csv) > 1000
    for k, v in res.items():
        np.testing.assert_array_equal(v, csv[k], err_msg=k)
    per = _csv(rep / "throws_before_after.csv")
    for k, v in t.items():
        np.testing.assert_array_equal(v, per[k], err_msg=k)
    ov = _csv(rep / "fig3_overlay.csv")
    assert a.overlay_throw_id == ov["throw_id"][0] and set(a.overlay_series) == {"measured", "nominal", "final"}
    cols = {"measured": ("x_meas_m", "y_meas_m", "alpha_meas_deg"), "nominal": ("x_nominal_m", "y_nominal_m",
            "alpha_nominal_deg"), "final": ("x_final_m", "y_final_m", "alpha_final_deg")}
    for name, (x, y, al) in cols.items():
        s = a.overlay_series[name]
        np.testing.assert_array_equal(s["x_m"], ov[x], err_msg=name)
        np.testing.assert_array_equal(s["y_m"], ov[y], err_msg=name)
        np.testing.assert_array_equal(s["alpha_deg"], ov[al], err_msg=name)
    np.testing.assert_array_equal(a.overlay_series["measured"]["phi_deg"], ov["phi_meas_deg"])
    with pytest.raises(ValueError, match="table = 'nope', need 'throws', 'candidates' or 'residuals'"):
        a.table("nope")


def test_to_dataframe_or_import_error(run):
    a, _, _ = run
    try:
        import pandas  # noqa: F401
    except ImportError:
        with pytest.raises(ImportError, match="pandas"):
            a.to_dataframe()
        return
    for name in ("throws", "candidates", "residuals"):
        cols = a.table(name)
        df = a.to_dataframe(name)
        assert list(df.columns) == list(cols), name
        assert len(df) == len(next(iter(cols.values()))), name


def test_defaults_are_the_cli_defaults(tc, jav_sim, data_dir):
    """analyze()'s defaults are AnalyzeOptions' and `jav_sim analyze`'s (its --help)."""
    helptext = jav_sim("analyze", "--help", parse_json=False)
    sig = tc.analyze.__doc__.splitlines()[0]
    for flag, kw in (("max-effects", "max_effects"), ("bic-threshold", "bic_threshold"),
                     ("min-rms-reduction", "min_rms_reduction"),
                     ("min-distance-shift", "min_distance_shift_m"), ("cv-folds", "cv_folds")):
        cli = re.search(rf"--{flag} \S+ .*\(default ([^)]+)\)", helptext)
        py = re.search(rf"{kw}: [^=]+= ([^,)]+)", sig)
        assert cli and py, flag
        assert float(cli.group(1)) == float(py.group(1)), f"{kw}: CLI {cli.group(1)}, Python {py.group(1)}"
    assert tc.analyze_campaign is tc.analyze  # the older name of the same function
