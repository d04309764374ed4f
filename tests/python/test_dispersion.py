"""Release scatter from Python: turbojav_core.dispersion / optimize(robust=...) equal the CLI,
the samples are the engine's flights, and the ecosystem checks of issue 17: Sobol indices against
SALib (same samples, and SALib's own sampler through simulate_batch), percentiles against a plain
Monte Carlo of simulate, zero scatter -> robust aim = nominal optimum."""
import math

import numpy as np
import pytest

SCATTER = {"sd_V0_mps": 0.5, "sd_theta0_deg": 2.0, "sd_alpha0_deg": 3.0, "sd_phidot0_rad_s": 1.0,
           "sd_y0_m": 0.05}
AIM = (16.0, 42.45, -0.48, -0.458, 2.0)  # V0, theta0, alpha0, phidot0, y0: the nominal optimum
NAMES = ["V0", "theta0", "alpha0", "phidot0", "y0"]
# Quick nominal search for the robust tests (the full default is the CLI's).
QUICK = {"starts": 0, "global_evals": 300}
# Looser integration where only statistics are compared: distances within 1.1e-5 m of the 1e-9
# default (README "Release scatter"), far below every sampling tolerance here, at a quarter of the cost.
FAST = 1e-6


@pytest.fixture(scope="module")
def disp(tc):
    return tc.dispersion(*AIM, samples=512, marks_m=[25.0, 27.0], **SCATTER)


def test_dispersion_to_dict_equals_the_cli_json(tc, jav_sim, disp):
    cli = jav_sim("dispersion", "--V0", AIM[0], "--theta0", AIM[1], "--alpha0", AIM[2], "--phidot0", AIM[3],
                  "--y0", AIM[4], "--samples", 512, "--mark", "25,27", "--sd-V0", 0.5, "--sd-theta0", 2,
                  "--sd-alpha0", 3, "--sd-phidot0", 1, "--sd-y0", 0.05, "--json")
    assert disp.to_dict() == cli


def test_samples_are_numpy_arrays_of_the_engines_flights(tc, disp):
    n = 512
    assert disp.distance_m.shape == (n,)
    assert disp.inputs.shape == (n, 6)
    assert disp.f_B.shape == (n,)
    assert disp.f_AB.shape == (n, 5)
    assert disp.active_inputs == NAMES
    assert disp.n_flights == n * 7
    # The first draws flown one by one with simulate (same integrator): identical to rounding.
    for i in range(3):
        V0, th, al, ph, y0, w = disp.inputs[i]
        assert w == 0.0
        r = tc.simulate(V0, th, al, ph, y0, k=0.9, method="dopri5", rtol=1e-9, atol=1e-9)
        assert disp.distance_m[i] == pytest.approx(r.distance_m, abs=1e-9)
    d = disp.to_dict()
    # The CLI's percentiles are numpy's (linear interpolation) of the samples.
    for key, q in (("p05", 5), ("p10", 10), ("p50", 50), ("p90", 90), ("p95", 95)):
        assert d["distance_m"][key] == pytest.approx(np.percentile(disp.distance_m, q), abs=1e-12)
    assert d["marks"][0]["probability"] == pytest.approx(np.mean(disp.distance_m > 25.0), abs=1e-15)


def test_sobol_indices_equal_salib_on_the_same_samples(disp):
    salib = pytest.importorskip("SALib.analyze.sobol")
    # SALib's layout without second order: per row A, AB_1..AB_D, B.
    D, N = 5, disp.distance_m.size
    Y = np.empty(N * (D + 2))
    Y[0::D + 2] = disp.distance_m
    for j in range(D):
        Y[j + 1::D + 2] = disp.f_AB[:, j]
    Y[D + 1::D + 2] = disp.f_B
    problem = {"num_vars": D, "names": NAMES, "bounds": [[0, 1]] * D}
    si = salib.analyze(problem, Y, calc_second_order=False, num_resamples=100, seed=3)
    so = disp.to_dict()["sobol"]
    for j, n in enumerate(NAMES):
        # Same estimators on the same numbers: equal to rounding; and inside SALib's interval.
        assert so["first"][n] == pytest.approx(si["S1"][j], abs=1e-10)
        assert so["total"][n] == pytest.approx(si["ST"][j], abs=1e-10)
        assert abs(so["first"][n] - si["S1"][j]) <= si["S1_conf"][j]
        # Bootstrap half-widths from different resamples: within a factor 2 of each other
        # (100 resamples estimate a standard deviation to about 7 %).
        assert 0.5 <= so["first_conf"][n] / si["S1_conf"][j] <= 2.0
        assert 0.5 <= so["total_conf"][n] / si["ST_conf"][j] <= 2.0


def test_sobol_indices_agree_with_salibs_own_sampling(tc, disp):
    salib = pytest.importorskip("SALib.analyze.sobol")
    from SALib.sample import sobol as sobol_sample

    # SALib's scrambled Sobol sample of the same Gaussian inputs, flown by simulate_batch.
    sds = [SCATTER[k] for k in ("sd_V0_mps", "sd_theta0_deg", "sd_alpha0_deg", "sd_phidot0_rad_s", "sd_y0_m")]
    problem = {"num_vars": 5, "names": NAMES, "bounds": [[m, s] for m, s in zip(AIM, sds)],
               "dists": ["norm"] * 5}
    X = sobol_sample.sample(problem, 512, calc_second_order=False, seed=5)
    Y = tc.simulate_batch(X, k=0.9, method="dopri5", rtol=FAST, atol=FAST, threads=2)
    si = salib.analyze(problem, Y, calc_second_order=False, num_resamples=100, seed=3)
    so = disp.to_dict()["sobol"]
    for j, n in enumerate(NAMES):
        # Two independent estimates, each with a 95 % half-width: they agree within the sum.
        assert abs(so["first"][n] - si["S1"][j]) <= so["first_conf"][n] + si["S1_conf"][j], n
        assert abs(so["total"][n] - si["ST"][j]) <= so["total_conf"][n] + si["ST_conf"][j], n


def test_percentiles_agree_with_a_plain_monte_carlo_of_simulate(tc):
    # 2000 pseudo-random Gaussian releases flown by simulate_batch: the share of them below the
    # dispersion's p-quantile is p within 3 binomial standard deviations sqrt(p (1 - p) / n)
    # (the quasi-random quantile's own error is far smaller).
    r = tc.dispersion(*AIM, samples=4096, sobol=False, rtol=FAST, **SCATTER).to_dict()["distance_m"]
    rng = np.random.default_rng(17)
    sds = np.array([SCATTER[k] for k in ("sd_V0_mps", "sd_theta0_deg", "sd_alpha0_deg", "sd_phidot0_rad_s",
                                         "sd_y0_m")])
    n = 2000
    X = np.array(AIM) + rng.standard_normal((n, 5)) * sds
    mc = tc.simulate_batch(X, k=0.9, method="dopri5", rtol=FAST, atol=FAST, threads=2)
    for key, p in (("p05", 0.05), ("p10", 0.10), ("p50", 0.50), ("p90", 0.90), ("p95", 0.95)):
        share = float(np.mean(mc < r[key]))
        assert abs(share - p) <= 3 * math.sqrt(p * (1 - p) / n), (key, share)
    assert abs(np.mean(mc) - r["mean"]) <= 3 * np.std(mc) / math.sqrt(n)


def test_dispersion_is_deterministic_and_thread_independent(tc):
    a = tc.dispersion(*AIM, samples=64, threads=1, wind_sd_mps=1.0, rtol=FAST, **SCATTER)
    b = tc.dispersion(*AIM, samples=64, threads=2, wind_sd_mps=1.0, rtol=FAST, **SCATTER)
    assert a.to_dict() == b.to_dict()
    np.testing.assert_array_equal(a.distance_m, b.distance_m)
    assert "wind" in a.active_inputs
    assert a.to_dict()["sobol"]["active"]["wind"]


def test_zero_scatter_robust_aim_is_the_nominal_optimum(tc):
    zero = {k: 0.0 for k in SCATTER}
    r = tc.optimize(16.0, 2.0, robust="p10", robust_samples=16, check_samples=16, rtol=FAST, **zero, **QUICK)
    d = r.to_dict()
    n = d["nominal"]
    # The polish starts at the nominal optimum of the very same objective; it stops at steps of
    # 1e-7 of the bound widths.
    assert d["theta0_deg"] == pytest.approx(n["theta0_deg"], abs=1e-4)
    assert d["alpha0_deg"] == pytest.approx(n["alpha0_deg"], abs=1e-4)
    assert d["phidot0_rad_s"] == pytest.approx(n["phidot0_rad_s"], abs=1e-5)
    assert d["stat_distance_m"] == pytest.approx(n["distance_m"], abs=1e-9)
    assert d["gain_m"] == pytest.approx(0.0, abs=1e-9)
    assert d["check"]["holds"]


def test_robust_aim_beats_the_nominal_on_an_independent_sample_and_equals_the_cli(tc, jav_sim):
    kw = {"robust_samples": 64, "check_samples": 1024, "sd_theta0_deg": 4.0, "sd_V0_mps": 0.5,
          "sd_alpha0_deg": 3.0, "sd_phidot0_rad_s": 1.0, "sd_y0_m": 0.05}
    r = tc.optimize(16.0, 2.0, robust="p10", rtol=FAST, **kw, **QUICK)
    d = r.to_dict()
    for key in ("theta0_deg", "alpha0_deg", "phidot0_rad_s", "stat", "stat_distance_m", "nominal"):
        assert key in d
    assert d["stat"] == "p10"
    assert d["gain_m"] >= 0.0
    # The searched aim replaces the nominal only with a gain beyond 2 standard errors.
    s = d["searched"]
    assert s["significant"] == (s["gain_m"] > 2 * s["gain_se_m"] and s["gain_m"] > 0)
    if not s["significant"]:
        assert d["theta0_deg"] == d["nominal"]["theta0_deg"]
    assert d["check"]["holds"]
    assert d["check"]["stat_distance_m"] >= d["check"]["nominal_stat_distance_m"]
    assert set(d["moves"]["why"]) == {"theta0", "alpha0", "phidot0"}
    cli = jav_sim("optimize", "--V0", 16, "--y0", 2, "--robust", "p10", "--robust-samples", 64,
                  "--check-samples", 1024, "--sd-theta0", 4, "--starts", 0, "--global-evals", 300,
                  "--rtol", FAST, "--json")
    assert d == cli


def test_plots_of_the_dispersion(tmp_path, disp):
    from turbojav import plotting

    p1 = plotting.dispersion_histogram(disp.distance_m, tmp_path / "hist", marks_m=[25, 27],
                                       stats=disp.to_dict()["distance_m"])
    p2 = plotting.sobol_indices(disp, tmp_path / "sobol")
    assert p1[0].stat().st_size > 1000 and p2[0].stat().st_size > 1000
    with pytest.raises(ValueError, match="distance_m"):
        plotting.dispersion_histogram([1.0], tmp_path / "bad")


def test_bad_scatter_arguments_raise_value_error(tc):
    with pytest.raises(ValueError, match="sd_theta0"):
        tc.dispersion(*AIM, samples=16, sd_theta0_deg=-1.0)
    with pytest.raises(ValueError, match="p10"):
        tc.optimize(16.0, 2.0, robust="p90")
    with pytest.raises(ValueError, match="exclude"):
        tc.dispersion(*AIM, samples=16, cov=np.eye(5), scatter_from="x")
    c = np.diag([0.25, 4.0, 9.0, 1.0, 0.0025])
    r = tc.dispersion(*AIM, samples=16, cov=c, sobol=False).to_dict()
    assert r["scatter"]["sd"]["theta0_deg"] == pytest.approx(2.0, abs=1e-15)
