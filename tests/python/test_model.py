"""AeroTable and Javelin from Python; the wind-tunnel reduction, release estimation, optimize,
distance_map, fit and analyze equal to the CLI's JSON/CSV."""
import ast
import inspect
from pathlib import Path

import numpy as np
import pytest

from conftest import REPO

SYM_TOL = 1e-12  # mirrored spline: exact symmetry up to rounding


def test_aero_table_evaluate(tc, data_dir):
    t = tc.AeroTable.from_csv(data_dir / "aero_coefficients.csv")
    a = np.array([[0.0, 10.0, 25.0], [-10.0, 45.0, 70.0]])
    cd, cl, cm = t.evaluate(a)
    for c in (cd, cl, cm):
        assert c.shape == a.shape and c.dtype == np.float64 and np.all(np.isfinite(c))
    # Symmetry of the mirrored table: Cd even, Cl and Cm odd.
    g = np.linspace(-80, 80, 161)
    cd, cl, cm = t(g)
    np.testing.assert_allclose(cd, cd[::-1], atol=SYM_TOL)
    np.testing.assert_allclose(cl, -cl[::-1], atol=SYM_TOL)
    np.testing.assert_allclose(cm, -cm[::-1], atol=SYM_TOL)
    # Interpolating spline: the table rows are reproduced (alpha > 0; Cl, Cm at 0 are offsets).
    cd_k, cl_k, cm_k = t.evaluate(t.alpha_deg)
    np.testing.assert_allclose(cd_k, t.cd, atol=1e-12)
    np.testing.assert_allclose(cl_k[1:], t.cl[1:], atol=1e-12)
    np.testing.assert_allclose(cm_k[1:], t.cm[1:], atol=1e-12)
    assert cl_k[0] == 0.0 and cm_k[0] == 0.0 and t.cl0_offset == t.cl[0]
    assert t.alpha_edge_deg == t.alpha_deg[-1]
    assert t.beyond_range(t.alpha_edge_deg + 1) and not t.beyond_range(t.alpha_edge_deg - 1)
    s = t.evaluate(12.5)
    assert all(np.ndim(x) == 0 for x in s)


def test_aero_table_from_arrays(tc):
    t = tc.AeroTable.default()
    u = tc.AeroTable(t.alpha_deg, t.cd, t.cl, t.cm)
    v = tc.AeroTable.from_arrays(list(t.alpha_deg), list(t.cd), list(t.cl), list(t.cm))
    g = np.linspace(-60, 60, 121)
    for x, y in zip(t(g), u(g)):
        np.testing.assert_array_equal(x, y)
    for x, y in zip(t(g), v(g)):
        np.testing.assert_array_equal(x, y)
    with pytest.raises(ValueError, match=r"alpha_deg\[2\] = 5, need > previous alpha"):
        tc.AeroTable([0, 10, 5], [1, 1, 1], [0, 1, 2], [0, -1, -2])
    with pytest.raises(ValueError, match=r"column Cl size"):
        tc.AeroTable([0, 5, 10], [1, 1, 1], [0, 1], [0, -1, -2])
    with pytest.raises(ValueError, match=r"re\[0\]"):
        t.evaluate([1.0], re=-5.0)


def test_javelin(tc, data_dir):
    j = tc.Javelin.default()
    assert (j.length_m, j.mass_kg, j.inertia_kgm2) == (0.696, 0.307, 0.0134)
    k = tc.Javelin.from_json(data_dir / "javelin.json")
    assert k.area_m2 == j.area_m2
    heavy = tc.Javelin(mass_kg=0.4)
    r1 = tc.simulate(14.4, 37.2, 13.8, -5.35, 2.21, javelin=heavy).distance_m
    r0 = tc.simulate(14.4, 37.2, 13.8, -5.35, 2.21).distance_m
    assert r1 != r0
    with pytest.raises(ValueError, match=r"JavelinModel::mass_kg = -1, need > 0"):
        tc.Javelin(mass_kg=-1)


def test_air(tc):
    a = tc.air()
    assert isinstance(a, tc.Air)
    assert a.rho_kgm3 == pytest.approx(101325 / (287.05 * 293.15), rel=1e-12)
    assert tc.reynolds(14.4) == pytest.approx(a.rho_kgm3 * 14.4 * 0.696 / a.mu_Pas, rel=1e-12)
    assert a.to_dict() == {"temperature_C": 20.0, "pressure_Pa": 101325.0, "rho_kgm3": a.rho_kgm3,
                           "mu_Pas": a.mu_Pas}
    assert a["rho_kgm3"] == a.rho_kgm3  # readable as the dict air() returned before
    with pytest.raises(ValueError, match="temperature"):
        tc.air(-300.0)


def test_reduction_equals_cli(tc, jav_sim, data_dir, tmp_path):
    wt = data_dir / "campaign" / "wind_tunnel.csv"
    assert tc.reduce_wind_tunnel(wt) == jav_sim("aero", wt, "--json")
    assert tc.reduce_wind_tunnel(wt, run_offsets=False, confidence=0.9) == \
        jav_sim("aero", wt, "--json", "--no-run-offsets", "--confidence", "0.9")
    out = tmp_path / "aero.csv"
    red = tmp_path / "reduced"
    jav_sim("aero", wt, "-o", out, "--reduced", red, parse_json=False)
    t_cli = tc.AeroTable.from_csv(out)
    t_py = tc.aero_table_from_wind_tunnel(wt)
    g = np.linspace(-70, 70, 141)
    for x, y in zip(t_cli(g, 8e5), t_py(g, 8e5)):
        np.testing.assert_array_equal(x, y)
    f2 = tc.fig2_data(wt)
    for name, cols in f2.items():
        cli = np.genfromtxt(red / f"{name}.csv", delimiter=",", names=True, dtype=None, encoding="utf-8")
        assert list(cli.dtype.names) == list(cols), name
        for c in cols:
            if isinstance(cols[c], np.ndarray):
                np.testing.assert_array_equal(cols[c], cli[c].astype(float), err_msg=f"{name}.{c}")
            else:
                assert list(cols[c]) == list(cli[c]), f"{name}.{c}"
    with pytest.raises(tc.DataError, match="nope.csv"):
        tc.reduce_wind_tunnel(tmp_path / "nope.csv")


def test_release_equals_cli(tc, jav_sim, data_dir):
    p = data_dir / "campaign" / "tracks" / "release" / "throw_03.csv"
    d = tc.estimate_release(p)
    assert d == jav_sim("release", p, "--json")
    assert tc.estimate_release(p, method="poly") == jav_sim("release", p, "--json", "--method", "poly")
    arr = np.genfromtxt(p, delimiter=",", names=True)
    d2 = tc.estimate_release({k: arr[k] for k in ("t_s", "x_m", "y_m", "phi_deg")})
    assert d2["V0_mps"] == d["V0_mps"] and d2["phidot0_rad_s"] == d["phidot0_rad_s"]
    with pytest.raises(ValueError, match="method = 'x'"):
        tc.estimate_release(p, method="x")
    with pytest.raises(ValueError, match="track has no 'phi_deg'"):
        tc.estimate_release({"t_s": [0, 1], "x_m": [0, 1], "y_m": [0, 1]})


def test_release_campaign_equals_cli(tc, jav_sim, data_dir):
    c = data_dir / "campaign"
    d = tc.estimate_release(str(c))
    cli = jav_sim("release", str(c), "--json")
    assert d == cli and len(d["throws"]) == 35


def test_optimize_and_map_equal_cli(tc, jav_sim):
    o = tc.optimize(16, 2.0, theta0_deg=40, starts=1)
    assert o == jav_sim("optimize", "--json", "--theta0", "40", "--starts", "1")
    assert o["fixed"]["theta0"] and o["theta0_deg"] == 40
    m = tc.distance_map(16, 2.0, [35, 45], grid=9, k=0.0)
    assert m["distance_m"].shape == (2, 9, 9)
    csv = jav_sim("map", "--theta0", "35,45", "--grid", "9", "--k", "0", parse_json=False)
    cli = np.genfromtxt(csv.splitlines(), delimiter=",", names=True)
    np.testing.assert_array_equal(m["distance_m"].ravel(), cli["distance_m"])
    np.testing.assert_array_equal(np.unique(cli["alpha0_deg"]), m["alpha0_deg"])
    with pytest.raises(ValueError, match="global_algorithm"):
        tc.optimize(global_algorithm="none")


def test_fit_and_analyze_equal_cli(tc, jav_sim, data_dir):
    c = data_dir / "campaign"
    f = tc.fit(c, throw_id=17)
    assert isinstance(f, tc.FitCampaignResult)
    fig3 = f.fig3_series  # a typed field, not a key of the JSON's dict
    assert f.to_dict() == jav_sim("fit", c, "--json", "--throw", "17", "--fig3-out", "/dev/null")
    assert "fig3_series" not in f
    assert set(fig3) == {"measured", "simulation_A", "simulation_B"}
    for s in fig3.values():
        assert {"t_s", "x_m", "y_m", "phi_deg", "alpha_deg"} <= set(s)
        assert len(s["t_s"]) > 50
    # A reduced candidate list keeps the test short; the default run is the report's.
    a = tc.analyze(c, candidates=["pitch_damping_quadratic", "wind"], max_effects=1, cv_folds=3)
    assert isinstance(a, tc.AnalysisResult)
    assert a.to_dict() == jav_sim("analyze", c, "--json", "--quiet", "--candidates",
                                  "pitch_damping_quadratic,wind", "--max-effects", "1", "--cv-folds", "3")
    assert [e["effect"] for e in a["selected"]] == ["pitch_damping_quadratic"]
    assert [t.name for t in a.selected_terms] == ["pitch_damping_quadratic"]
    with pytest.raises(tc.DataError):
        tc.analyze(data_dir / "no_such_campaign")


def test_stub_lists_every_public_name(tc):
    stub = REPO / "bindings" / "turbojav_core.pyi"
    tree = ast.parse(stub.read_text())
    names = {n.name for n in tree.body if isinstance(n, (ast.FunctionDef, ast.ClassDef))}
    names |= {t.id for n in tree.body if isinstance(n, (ast.Assign, ast.AnnAssign))
              for t in (n.targets if isinstance(n, ast.Assign) else [n.target]) if isinstance(t, ast.Name)}
    public = {n for n in dir(tc) if not n.startswith("_")}
    assert public - names == set(), "names missing from the .pyi stub"


def test_every_function_documented(tc):
    for name in dir(tc):
        obj = getattr(tc, name)
        if name.startswith("_") or not callable(obj) or inspect.isclass(obj) and issubclass(obj, Exception):
            continue
        assert obj.__doc__ and len(obj.__doc__) > 30, name
        if inspect.isclass(obj):
            for m, f in vars(obj).items():
                if not m.startswith("_") and callable(getattr(f, "__get__", None)):
                    assert getattr(obj, m).__doc__, f"{name}.{m}"
