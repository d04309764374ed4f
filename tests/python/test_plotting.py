"""The plotting layer: every figure is written, is a real image (not blank), labelled; bad input
gives a clear ValueError."""
import numpy as np
import pytest
from matplotlib import image as mpimg

from turbojav import campaign as camp
from turbojav import plotting

MIN_STD = 0.03       # pixel standard deviation (0..1 scale) of a figure with content
MIN_COLOURS = 64     # distinct RGB colours: lines, markers, text antialiasing, colour maps


def assert_nontrivial_png(path):
    img = mpimg.imread(path)
    assert img.ndim == 3 and img.shape[0] > 200 and img.shape[1] > 300, img.shape
    rgb = img[..., :3]
    assert float(rgb.std()) > MIN_STD, f"{path}: nearly uniform image (std {rgb.std():.4f})"
    colours = np.unique((rgb.reshape(-1, 3) * 255).astype(np.uint8), axis=0)
    assert len(colours) >= MIN_COLOURS, f"{path}: only {len(colours)} colours"


def test_fig2_from_engine_data(tc, data_dir, tmp_path):
    f2 = tc.fig2_data(data_dir / "campaign" / "wind_tunnel.csv")
    vr = f2["coefficients_vs_re"]
    groups = {}
    for a in np.unique(vr["alpha_deg"]):
        m = vr["alpha_deg"] == a
        groups[a] = {"Re": vr["Re"][m], **{k.lower(): vr[k][m] for k in ("Cd", "Cl", "Cm", "Cd_std", "Cl_std", "Cm_std")}}
    (pa,) = plotting.fig2a_coefficients_vs_re(groups, tmp_path / "f2a.png")
    assert_nontrivial_png(pa)
    pts = f2["coefficients_vs_alpha_points"]
    m = pts["alpha_deg"] >= 0
    points = {k.lower(): pts[k][m] for k in ("Cd", "Cl", "Cm", "Cd_std", "Cl_std", "Cm_std")}
    points["alpha_deg"] = pts["alpha_deg"][m]
    t = tc.AeroTable.default()
    g = np.linspace(-60, 60, 241)
    cd, cl, cm = t(g)
    paths = plotting.fig2b_coefficients_vs_alpha(points, {"alpha_deg": g, "cd": cd, "cl": cl, "cm": cm},
                                                 tmp_path / "f2b", formats=("png", "svg"),
                                                 alpha_edge_deg=t.alpha_edge_deg)
    assert [p.suffix for p in paths] == [".png", ".svg"]
    assert_nontrivial_png(paths[0])
    svg = paths[1].read_text()
    assert svg.lstrip().startswith("<?xml") and "<svg" in svg
    # Units appear in the axis labels (text is kept as text in the SVG).
    assert "deg" in svg


def test_fig3_any_throw(tc, data_dir, tmp_path):
    c = camp.read_campaign(data_dir / "campaign")
    th = c["throws"][4]
    rel = tc.estimate_release(data_dir / "campaign" / "tracks" / "release" / f"throw_{th['id']:02d}.csv")
    args = (rel["V0_mps"], rel["theta0_deg"], rel["alpha0_deg"], rel["phidot0_rad_s"], rel["y0_m"])
    fl = th["flight"]
    measured = {"x_m": fl["x_m"], "y_m": fl["y_m"], "alpha_deg": camp.track_alpha_deg(fl)}
    (p,) = plotting.fig3_throw(measured, {"A": tc.simulate(*args, k=0), "B": tc.simulate(*args)},
                               tmp_path / "f3.png")
    assert_nontrivial_png(p)
    with pytest.raises(ValueError, match="no 'alpha_deg'"):
        plotting.fig3_throw({"x_m": [0, 1], "y_m": [0, 1]}, {}, tmp_path / "bad.png")


def test_fig4_heat_maps(tc, tmp_path):
    m = tc.distance_map(16, 2.0, [30, 40, 50], grid=11)
    d = np.transpose(m["distance_m"], (0, 2, 1))
    (p,) = plotting.fig4_distance_maps(m["alpha0_deg"], m["phidot0_rad_s"], d, m["theta0_deg"],
                                       tmp_path / "f4.png", optima=[(0, 0, 25.0)] * 3)
    assert_nontrivial_png(p)
    with pytest.raises(ValueError, match=r"distance_m shape"):
        plotting.fig4_distance_maps(m["alpha0_deg"], m["phidot0_rad_s"], d[:, :, :5], m["theta0_deg"],
                                    tmp_path / "bad.png")


def test_residual_figures(tmp_path):
    rng = np.random.default_rng(1)
    t = np.linspace(0, 2, 120)
    series = [{"id": i, "t_s": t, "dx_m": 0.02 * rng.standard_normal(120) + 0.05 * i * t,
               "dy_m": 0.02 * rng.standard_normal(120), "dphi_deg": rng.standard_normal(120)} for i in range(5)]
    (p,) = plotting.residuals_vs_time(series, tmp_path / "res.png")
    assert_nontrivial_png(p)
    w = rng.uniform(-4, 3, 800)
    a = rng.uniform(-30, 30, 800)
    dm = -0.005 * w * np.abs(w) + 0.01 * rng.standard_normal(800)
    (p,) = plotting.residual_moment(w, a, dm, tmp_path / "mom.png",
                                    model={"phidot_rad_s": np.sort(w), "moment": -0.005 * np.sort(w) * np.abs(np.sort(w))})
    assert_nontrivial_png(p)
    (p,) = plotting.distance_errors([1, 2, 3], {"A": [-1.0, 2.0, 0.5], "B": [0.1, -0.2, 0.0]}, tmp_path / "err.png")
    assert_nontrivial_png(p)
    with pytest.raises(ValueError, match="lengths"):
        plotting.residual_moment(w, a[:10], dm, tmp_path / "bad.png")


def test_blank_image_is_detected(tmp_path):
    """The non-blank check itself can fail: a white figure does not pass it."""
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(5, 4))
    (p,) = plotting.save(fig, tmp_path / "blank.png")
    with pytest.raises(AssertionError):
        assert_nontrivial_png(p)
