"""simulate() and simulate_batch(): equal to the CLI, arrays with the right shapes/dtypes/units,
errors as Python exceptions with the engine's messages."""
import math
import threading

import numpy as np
import pytest

FIG3 = (14.4, 37.2, 13.8, -5.35, 2.21)  # the CLI's default release
# Same engine code in the module and in jav_sim: results agree to rounding (format_double JSON
# round-trips exactly); 1e-9 m leaves room for compiler-flag differences (LTO) only.
CLI_TOL_M = 1e-9
BATCH_TOL_M = 1e-6  # the requirement for simulate_batch vs simulate


def test_simulate_summary_equals_cli_defaults(tc, jav_sim):
    r = tc.simulate(*FIG3)
    cli = jav_sim("simulate", "--json")
    py = r.summary()
    assert set(py) == set(cli)
    assert py["status"] == cli["status"] == "landed"
    for key in ("n_steps", "n_rhs"):
        assert py[key] == cli[key], key
    for key, v in cli.items():
        if isinstance(v, float):
            assert py[key] == pytest.approx(v, rel=0, abs=CLI_TOL_M), key
    assert r.distance_m == py["distance_m"]


@pytest.mark.parametrize("args,kwargs", [
    (["--k", "0"], {"k": 0.0}),
    (["--V0", "17", "--theta0", "30", "--alpha0", "-5", "--phidot0", "2", "--y0", "1.9"],
     {"release": (17.0, 30.0, -5.0, 2.0, 1.9)}),
    (["--temperature", "5", "--pressure", "95000", "--k", "0.5"],
     {"temperature_C": 5.0, "pressure_Pa": 95000.0, "k": 0.5}),
    (["--method", "bdf", "--rtol", "1e-8", "--atol", "1e-8"], {"method": "bdf", "rtol": 1e-8, "atol": 1e-8}),
    (["--ground", "tip"], {"ground": "tip"}),
    (["--method", "dopri5", "--rtol", "1e-10", "--atol", "1e-10"],
     {"method": "dopri5", "rtol": 1e-10, "atol": 1e-10}),
])
def test_simulate_options_equal_cli(tc, jav_sim, args, kwargs):
    kwargs = dict(kwargs)
    rel = kwargs.pop("release", FIG3)
    r = tc.simulate(*rel, **kwargs)
    cli = jav_sim("simulate", "--json", *args)
    assert r.distance_m == pytest.approx(cli["distance_m"], rel=0, abs=CLI_TOL_M)
    assert r.flight_time_s == pytest.approx(cli["flight_time_s"], rel=0, abs=1e-12)
    assert r.n_steps == cli["n_steps"]


def test_aero_argument_forms_agree(tc, data_dir, jav_sim):
    path = data_dir / "aero_coefficients.csv"
    d_default = tc.simulate(*FIG3).distance_m
    d_str = tc.simulate(*FIG3, aero=str(path)).distance_m
    d_path = tc.simulate(*FIG3, aero=path).distance_m
    d_obj = tc.simulate(*FIG3, aero=tc.AeroTable.from_csv(path)).distance_m
    assert d_default == d_str == d_path == d_obj
    assert jav_sim("simulate", "--json", "--aero", path)["distance_m"] == pytest.approx(d_str, abs=CLI_TOL_M)


def test_trajectory_equals_cli_csv(tc, jav_sim, tmp_path):
    out = tmp_path / "traj.csv"
    jav_sim("simulate", "--out", out, "--rate", "100", parse_json=False)
    cli = np.genfromtxt(out, delimiter=",", names=True)
    r = tc.simulate(*FIG3)  # rate_hz=None: the CLI's --out default of 100 Hz
    assert list(cli.dtype.names) == r.columns
    assert r.samples.shape == (len(cli), 8)
    for name in r.columns:
        np.testing.assert_allclose(getattr(r, name), cli[name], rtol=0, atol=1e-9, err_msg=name)


def test_arrays_shapes_dtypes_units(tc):
    V0, th, al, w0, y0 = FIG3
    r = tc.simulate(*FIG3, rate_hz=50)
    n = len(r.t_s)
    for name in r.columns:
        a = getattr(r, name)
        assert isinstance(a, np.ndarray) and a.dtype == np.float64 and a.shape == (n,), name
    assert r.samples.shape == (n, 8) and r.samples.dtype == np.float64
    np.testing.assert_array_equal(r.samples[:, r.columns.index("alpha_deg")], r.alpha_deg)
    # Units at t = 0: degrees for angles, SI for the rest.
    assert r.t_s[0] == 0.0 and r.x_m[0] == 0.0 and r.y_m[0] == pytest.approx(y0, abs=1e-15)
    assert r.phi_deg[0] == pytest.approx(th + al, abs=1e-12)
    assert r.alpha_deg[0] == pytest.approx(al, abs=1e-12)
    assert r.vx_mps[0] == pytest.approx(V0 * math.cos(math.radians(th)), abs=1e-12)
    assert r.vy_mps[0] == pytest.approx(V0 * math.sin(math.radians(th)), abs=1e-12)
    assert r.phidot_rad_s[0] == pytest.approx(w0, abs=1e-15)
    # 50 Hz samples, then the landing sample at y = 0.
    np.testing.assert_allclose(np.diff(r.t_s[:-1]), 0.02, atol=1e-12)
    assert r.t_s[-1] == pytest.approx(r.flight_time_s, abs=1e-12)
    assert abs(r.y_m[-1]) < 1e-6
    assert r.x_m[-1] == pytest.approx(r.distance_m, abs=1e-12)
    assert r.alpha_min_deg <= r.alpha_deg.min() + 1e-9 and r.alpha_max_deg >= r.alpha_deg.max() - 1e-9
    assert tc.simulate(*FIG3, rate_hz=0).t_s.shape == (1,)  # landing sample only


def test_sample_times(tc):
    t = [0.0, 0.1, 0.25, 1.0]
    r = tc.simulate(*FIG3, sample_times_s=t, continue_past_ground=True)
    np.testing.assert_array_equal(r.t_s[:4], t)


def _random_releases(n, seed=7):
    rng = np.random.default_rng(seed)
    return np.column_stack([rng.uniform(12, 20, n), rng.uniform(20, 55, n), rng.uniform(-15, 20, n),
                            rng.uniform(-8, 4, n), rng.uniform(1.7, 2.3, n)])


@pytest.mark.parametrize("k", [0.0, 0.9])
def test_batch_equals_simulate(tc, k):
    rel = _random_releases(40)
    d = tc.simulate_batch(rel, k=k)
    assert d.shape == (40,) and d.dtype == np.float64
    ref = np.array([tc.simulate(*row, k=k, rate_hz=0).distance_m for row in rel])
    np.testing.assert_allclose(d, ref, rtol=0, atol=BATCH_TOL_M)
    np.testing.assert_allclose(tc.simulate_batch(rel, k=k, threads=1), ref, rtol=0, atol=BATCH_TOL_M)
    np.testing.assert_allclose(tc.simulate_batch(rel, k=k, threads=3), ref, rtol=0, atol=BATCH_TOL_M)


def test_batch_from_python_threads(tc):
    """Two Python threads in simulate_batch at once (the GIL is released) give the serial results."""
    rel = _random_releases(60, seed=3)
    ref = tc.simulate_batch(rel, threads=1)
    out = [None, None]

    def work(i):
        out[i] = tc.simulate_batch(rel, threads=1)

    ths = [threading.Thread(target=work, args=(i,)) for i in range(2)]
    for t in ths:
        t.start()
    for t in ths:
        t.join()
    for o in out:
        np.testing.assert_array_equal(o, ref)


def test_batch_empty_and_list_input(tc):
    assert tc.simulate_batch(np.zeros((0, 5))).shape == (0,)
    assert tc.simulate_batch([list(FIG3)])[0] == pytest.approx(tc.simulate(*FIG3).distance_m, abs=BATCH_TOL_M)


def test_errors_carry_messages(tc, tmp_path):
    with pytest.raises(ValueError, match=r"Release::V0_mps = -1, need 0 < V0 <= 60"):
        tc.simulate(-1, 37.2, 13.8, -5.35, 2.21)
    with pytest.raises(ValueError, match=r"k = -0.5"):
        tc.simulate(*FIG3, k=-0.5)
    with pytest.raises(ValueError, match=r"method = 'rk4', need 'adams', 'bdf' or 'dopri5'"):
        tc.simulate(*FIG3, method="rk4")
    with pytest.raises(ValueError, match=r"SimOptions::rtol"):
        tc.simulate(*FIG3, rtol=-1e-6)
    with pytest.raises(ValueError, match=r"temperature_C"):
        tc.simulate(*FIG3, temperature_C=500)
    with pytest.raises(ValueError, match=r"unknown|effect"):
        tc.simulate(*FIG3, effects={"no_such_term": [1.0]})
    with pytest.raises(ValueError, match=r"need \(N, 5\)"):
        tc.simulate_batch(np.zeros((3, 4)))
    bad = _random_releases(5)
    bad[3, 0] = -2.0
    with pytest.raises(ValueError, match=r"releases\[3\]: Release::V0_mps = -2"):
        tc.simulate_batch(bad)
    missing = tmp_path / "nope.csv"
    with pytest.raises(tc.DataError, match="nope.csv") as e:
        tc.simulate(*FIG3, aero=missing)
    assert e.value.file == str(missing)
    broken = tmp_path / "broken.csv"
    broken.write_text("alpha_deg,Cd,Cl,Cm\n0,0.8,0,0\n5,abc,0.9,-0.4\n10,1.2,1.8,-0.8\n")
    with pytest.raises(tc.DataError, match=r"broken.csv:3") as e:
        tc.AeroTable.from_csv(broken)
    assert e.value.line == 3
    assert issubclass(tc.DataError, RuntimeError) and issubclass(tc.SolverError, RuntimeError)


def test_not_landed(tc):
    with pytest.warns(RuntimeWarning, match="still airborne"):
        r = tc.simulate(*FIG3, t_max_s=0.5)
    assert r.status == "time_limit" and math.isnan(r.distance_m)
    with pytest.raises(tc.SolverError, match=r"releases\[0\]: still airborne") as e:
        tc.simulate_batch([list(FIG3)], t_max_s=0.5)
    assert e.value.t_s == pytest.approx(0.5)


def test_effects_equal_k(tc):
    a = tc.simulate(*FIG3, k=0.9).distance_m
    b = tc.simulate(*FIG3, k=0.0, effects={"pitch_damping_quadratic": [0.9]}).distance_m
    assert a == b
    with pytest.raises(ValueError, match="need k = 0"):
        tc.simulate(*FIG3, k=0.9, effects={"pitch_damping_quadratic": 0.9})
    # A tail wind carries the javelin further.
    assert tc.simulate(*FIG3, effects={"wind": 3.0}).distance_m > a
