"""The whole study on a campaign folder, as one Markdown page with figures.

    python -m turbojav.report OUT_DIR [--campaign DIR] [--svg]

Sections: the aero table and Fig. 2, the release conditions, Fig. 3 for a representative
throw, the closed-loop finding with before/after errors, the optimum table and Fig. 4. Each part
uses the engine (turbojav_core) where its binding exists; a part whose engine piece is missing
says so in the page instead of failing. Exit status: 0 when the page was written (parts may be
marked "not available"), 1 if a part failed with an error (the page still names it), 2 usage.
"""
import argparse
import json
import math
import os
import sys
import time
import traceback
from pathlib import Path

import numpy as np

from . import campaign as camp
from . import ENGINE_FIX, core, data_dir
from . import plotting

# Release used when nothing else is known (the paper's Fig. 3 throw, jav_sim simulate defaults).
K_SIMULATION_B = 0.9  # quadratic pitch damping of simulation B (CLI default)
FIG4_THETA0_DEG = (30.0, 40.0, 50.0)


class NotAvailable(Exception):
    """A part of the study whose engine piece does not exist yet."""


def _fmt(v, nd=3):
    if v is None or (isinstance(v, float) and not np.isfinite(v)):
        return "n/a"
    return f"{v:.{nd}f}"


def _pm(v, sd, nd):
    """value ± std with the std to two significant digits."""
    return f"{v:.{nd}f} ± {sd:.2g}"


def _table(header, rows):
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(out)


class Study:
    """State shared by the sections: engine module, campaign, formats, output folder."""

    def __init__(self, out_dir, campaign_dir, formats):
        self.out = Path(out_dir)
        self.fig_dir = self.out / "figures"
        self.formats = formats
        self.tc = core()
        self.campaign_dir = Path(campaign_dir)
        self.campaign = camp.read_campaign(self.campaign_dir)
        self.air = self.campaign["air"]
        jpath = self.campaign_dir / "javelin.json"
        self.javelin_path = jpath if jpath.is_file() else data_dir() / "javelin.json"
        # The engine's reader (units, validation); None without the engine (every section then
        # says so: there is no second implementation in Python).
        self.javelin = None
        if self.tc is not None:
            jv = self.tc.Javelin.from_json(str(self.javelin_path))
            self.javelin = {k: getattr(jv, k) for k in ("length_m", "mass_kg", "diameter_m", "area_m2",
                                                       "com_from_tip_m", "inertia_kgm2")}
        self.aero = None          # AeroTable used by the simulations
        self.aero_source = ""
        self.releases = {}        # throw id -> dict(V0_mps, theta0_deg, alpha0_deg, phidot0_rad_s, y0_m)
        self.release_method = ""
        self.sims = {}            # (throw id, label) -> SimResult
        self.notes = []

    def analysis(self):
        """The engine's closed-loop finding (turbojav_core.analyze), run once; None if not bound.
        Its CSVs (residuals, before/after) go to OUT_DIR/analyze/."""
        if not hasattr(self, "_analysis"):
            self._analysis, self.analysis_error = None, None
            if self.tc is not None and hasattr(self.tc, "analyze"):
                d = self.out / "analyze"
                try:
                    self._analysis = self.tc.analyze(str(self.campaign_dir), report_dir=str(d))
                    self.analysis_json = d / "analysis.json"
                except Exception as e:  # reported by the closed-loop section; others fall back
                    self.analysis_error = e
        return self._analysis

    def model_b(self):
        """(label, simulate kwargs) of simulation B: the analysis' selected terms when it found
        some, else the paper's k = 0.9."""
        a = self.analysis()
        if a is not None and a.selected_terms:
            eff = {t.name: list(t.params) for t in a.selected_terms}
            desc = ", ".join(f"{n}({', '.join(f'{v:.4g}' for v in ps)})" for n, ps in eff.items())
            return f"simulation B (fitted: {desc})", {"k": 0.0, "effects": eff}
        return f"simulation B (k = {K_SIMULATION_B:g})", {"k": K_SIMULATION_B}

    def need_core(self, what, *functions):
        """The engine module, with the named functions; NotAvailable (an installation error,
        with the fix) if it is missing or older than this package."""
        if self.tc is None:
            raise NotAvailable(f"{what}: the Python module turbojav_core is not built or installed; "
                               f"{ENGINE_FIX}")
        missing = [f for f in functions if not hasattr(self.tc, f)]
        if missing:
            raise NotAvailable(f"{what}: turbojav_core {getattr(self.tc, '__version__', '?')} lacks "
                               f"{', '.join(missing)} (an engine older than this package); {ENGINE_FIX}")
        return self.tc

    def fig(self, name):
        return self.fig_dir / name

    def rel(self, path):
        return os.path.relpath(path, self.out)

    def img(self, paths, alt):
        p = paths[0]
        links = " ".join(f"[{Path(q).suffix[1:]}]({self.rel(q)})" for q in paths[1:])
        return f"![{alt}]({self.rel(p)})" + (f" ({links})" if links else "")

    def sim_kwargs(self):
        return {"javelin": str(self.javelin_path), "temperature_C": self.air["temperature_C"],
                "pressure_Pa": self.air["pressure_Pa"]}


# --------------------------------------------------------------------------- sections

def section_aero(s):
    tc = s.need_core("aero table", "reduce_wind_tunnel", "aero_table_from_wind_tunnel", "fig2_data")
    wt = s.campaign["wind_tunnel_csv"]
    lines = ["## 1. Aerodynamic coefficients (wind tunnel) and Fig. 2", ""]
    red = tc.reduce_wind_tunnel(wt, javelin=str(s.javelin_path))
    s.aero = tc.aero_table_from_wind_tunnel(wt, javelin=str(s.javelin_path))
    s.aero_source = f"reduced from `{Path(wt).name}` by the engine (jav_sim aero)"
    f2 = tc.fig2_data(wt, javelin=str(s.javelin_path))
    rows = []
    for a in red["alphas"]:
        rows.append([f"{a['alpha_deg']:g}", a["n"],
                     f"{a['Cd']:.3f} ± {a['Cd_std']:.3f}", f"{a['Cl']:.3f} ± {a['Cl_std']:.3f}",
                     f"{a['Cm']:.3f} ± {a['Cm_std']:.3f}"])
    lines += [f"Table: {s.aero_source}; Re {red['re_min']:.3g} .. {red['re_max']:.3g} "
              f"(reference {red['re_ref']:.3g}). Mean ± sample std over all runs and speeds.", "",
              _table(["α [deg]", "n", "Cd [-]", "Cl [-]", "Cm [-]"], rows), "",
              f"Reynolds dependence: {red['slope_rule']}; slopes in the table: "
              f"{'yes' if red['slopes_in_table'] else 'no'}.", ""]
    ch = red["checks"]
    lines += [f"Checks: Cd rising with α: {ch['cd_monotone']}; |Cl| peak at "
              f"{ch['cl_peak_alpha_deg']:g}°, |Cm| peak at {ch['cm_peak_alpha_deg']:g}°; Cm < 0 "
              f"for α > 0: {ch['cm_negative']}."]
    for w in red["warnings"]:
        lines.append(f"- warning: {w}")
    lines.append("")
    vr = f2["coefficients_vs_re"]
    groups = {}
    for a in np.unique(vr["alpha_deg"]):
        m = vr["alpha_deg"] == a
        groups[float(a)] = {"Re": vr["Re"][m], "cd": vr["Cd"][m], "cd_std": vr["Cd_std"][m],
                            "cl": vr["Cl"][m], "cl_std": vr["Cl_std"][m],
                            "cm": vr["Cm"][m], "cm_std": vr["Cm_std"][m]}
    pts = f2["coefficients_vs_alpha_points"]
    m = pts["alpha_deg"] >= 0
    points = {"alpha_deg": pts["alpha_deg"][m], "cd": pts["Cd"][m], "cd_std": pts["Cd_std"][m],
              "cl": pts["Cl"][m], "cl_std": pts["Cl_std"][m], "cm": pts["Cm"][m],
              "cm_std": pts["Cm_std"][m]}
    edge = s.aero.alpha_edge_deg
    grid = np.linspace(-min(90.0, edge + 15.0), min(90.0, edge + 15.0), 481)
    cd, cl, cm = s.aero.evaluate(grid)
    curve = {"alpha_deg": grid, "cd": cd, "cl": cl, "cm": cm}
    pa = plotting.fig2a_coefficients_vs_re(groups, s.fig("fig2a_coefficients_vs_re"), s.formats)
    pb = plotting.fig2b_coefficients_vs_alpha(points, curve, s.fig("fig2b_coefficients_vs_alpha"),
                                              s.formats, alpha_edge_deg=edge)
    lines += [s.img(pa, "Fig. 2 (a)"), "", s.img(pb, "Fig. 2 (b)"), ""]
    return lines


def section_releases(s):
    tc = s.need_core("release conditions", "estimate_release")
    lines = ["## 2. Release conditions (release camera, 1000 frames/s)", ""]
    rows = []
    tape = {th["id"]: th["tape_m"] for th in s.campaign["throws"]}
    res = tc.estimate_release(str(s.campaign_dir), javelin=str(s.javelin_path))
    for w in res["warnings"]:
        lines.append(f"- warning: {w}")
    for r in res["throws"]:
        tid = int(r["throw_id"])
        s.releases[tid] = r
        rows.append([tid, _pm(r["V0_mps"], r["V0_mps_std"], 2), _pm(r["theta0_deg"], r["theta0_deg_std"], 2),
                     _pm(r["alpha0_deg"], r["alpha0_deg_std"], 2),
                     _pm(r["phidot0_rad_s"], r["phidot0_rad_s_std"], 2),
                     _pm(r["y0_m"], r["y0_m_std"], 3), r["terms"], f"{tape[tid]:.2f}"])
    s.release_method = "the engine's release estimator (turbojav_core.estimate_release)"
    lines.append(f"Estimated by {s.release_method}: a Levenberg-Marquardt fit of the engine's "
                 "flight (simulation A, reduced table, field air) to the first 0.1 s, with the "
                 "BIC-selected model terms shown; ± one sigma.")
    lines += ["", _table(["throw", "V0 [m/s]", "θ0 [deg]", "α0 [deg]", "φ̇0 [rad/s]", "y0 [m]", "terms", "tape [m]"],
                         rows), ""]
    v = np.array([[r["V0_mps"], r["theta0_deg"], r["alpha0_deg"], r["phidot0_rad_s"], r["y0_m"]]
                  for r in s.releases.values()])
    med = np.median(v, axis=0)
    lines.append(f"Medians: V0 {med[0]:.2f} m/s, θ0 {med[1]:.1f}°, α0 {med[2]:.1f}°, "
                 f"φ̇0 {med[3]:.2f} rad/s, y0 {med[4]:.2f} m.")
    lines.append("")
    return lines


def _simulate(s, tid, k, effects=None, **extra):
    key = (tid, k, repr(effects), repr(sorted(extra.items())))
    if key not in s.sims:
        r = s.releases[tid]
        s.sims[key] = s.tc.simulate(r["V0_mps"], r["theta0_deg"], r["alpha0_deg"], r["phidot0_rad_s"],
                                    r["y0_m"], k=k, aero=s.aero, effects=effects, **s.sim_kwargs(),
                                    **extra)
    return s.sims[key]


def representative_throw(s):
    """The throw whose tape distance is the median of the campaign."""
    throws = s.campaign["throws"]
    tape = np.array([t["tape_m"] for t in throws])
    return throws[int(np.argsort(tape)[len(tape) // 2])]


def section_fig3(s):
    s.need_core("Fig. 3")
    if not s.releases:
        raise NotAvailable("Fig. 3: no release conditions (section 2 did not run)")
    th = representative_throw(s)
    tid = th["id"]
    fl = th["flight"]
    measured = {"x_m": fl["x_m"], "y_m": fl["y_m"], "alpha_deg": camp.track_alpha_deg(fl)}
    label_b, kw_b = s.model_b()
    a = _simulate(s, tid, 0.0)
    b = _simulate(s, tid, **kw_b)
    r = s.releases[tid]
    p = plotting.fig3_throw(measured, {"simulation A (k = 0)": a, label_b: b},
                            s.fig(f"fig3_throw_{tid:02d}"), s.formats,
                            title=f"Fig. 3: throw {tid} (tape {th['tape_m']:.2f} m)")
    lines = ["## 3. Fig. 3: a representative throw", "",
             f"Throw {tid} (median tape distance of the campaign, {th['tape_m']:.2f} m). Release "
             f"V0 {r['V0_mps']:.2f} m/s, θ0 {r['theta0_deg']:.1f}°, α0 {r['alpha0_deg']:.1f}°, "
             f"φ̇0 {r['phidot0_rad_s']:.2f} rad/s, y0 {r['y0_m']:.2f} m; field air "
             f"{s.air['temperature_C']:g} °C, {s.air['pressure_Pa']:g} Pa; aero table "
             f"{s.aero_source}. Both simulations start from the release-camera estimate of "
             "section 2 (no use of the flight track).", "",
             _table(["model", "distance [m]", "error vs tape [%]", "apex [m]", "α range [deg]"],
                    [[name, f"{x.distance_m:.2f}", f"{100 * (x.distance_m - th['tape_m']) / th['tape_m']:+.1f}",
                      f"{x.apex_m:.2f}", f"{x.alpha_min_deg:.1f} .. {x.alpha_max_deg:.1f}"]
                     for name, x in (("simulation A (k = 0)", a), (label_b, b))]),
             "", s.img(p, "Fig. 3"), ""]
    return lines


def _residual_series(s, k):
    """Per-throw flight-track residuals (measured - simulated) at the track times."""
    series, w_all, a_all, m_all = [], [], [], []
    for th in s.campaign["throws"]:
        fl = th["flight"]
        t = fl["t_s"]
        sim = _simulate(s, th["id"], k, sample_times_s=tuple(t), continue_past_ground=True)
        if len(sim.t_s) < len(t):
            continue
        series.append({"id": th["id"], "t_s": t, "dx_m": fl["x_m"] - sim.x_m[:len(t)],
                       "dy_m": fl["y_m"] - sim.y_m[:len(t)],
                       "dphi_deg": fl["phi_deg"] - sim.phi_deg[:len(t)]})
    return series


def _moment_residual(s):
    """Pitching moment the track needs (I phi'') minus the table's aerodynamic moment at the
    measured state (simulation A model): samples of (phidot [rad/s], alpha [deg], dM [N m])."""
    j = s.javelin
    rho = s.tc.air(s.air["temperature_C"], s.air["pressure_Pa"]).rho_kgm3
    W, A, M = [], [], []
    for th in s.campaign["throws"]:
        fl = th["flight"]
        t = fl["t_s"]
        if len(t) < 15:
            continue
        phi = np.radians(fl["phi_deg"])
        hw = 6
        w = camp.local_poly_derivative(t, phi, hw)
        wd = camp.local_poly_derivative(t, w, hw)
        vx = camp.local_poly_derivative(t, fl["x_m"], hw)
        vy = camp.local_poly_derivative(t, fl["y_m"], hw)
        alpha = np.degrees(phi - np.arctan2(vy, vx))
        alpha = (alpha + 180) % 360 - 180
        _cd, _cl, cm = s.aero.evaluate(alpha)
        q = 0.5 * rho * (vx ** 2 + vy ** 2)
        dm = j["inertia_kgm2"] * wd - q * j["area_m2"] * j["length_m"] * cm
        sl = slice(hw, len(t) - hw)  # ends of a local fit are the least reliable
        W.append(w[sl]); A.append(alpha[sl]); M.append(dm[sl])
    return np.concatenate(W), np.concatenate(A), np.concatenate(M)


def _damping_curve(s, k, w_rad_s):
    """Eq. (6) moment -1/2 k rho l^3 S' w|w| [N m], S' = d l, in the field air."""
    rho = s.tc.air(s.air["temperature_C"], s.air["pressure_Pa"]).rho_kgm3
    j = s.javelin
    return -0.5 * k * rho * j["length_m"] ** 3 * j["diameter_m"] * j["length_m"] * w_rad_s * np.abs(w_rad_s)


def _metrics_rows(before, after, label_before, label_after):
    def g(d, *path):
        for p in path:
            d = d.get(p) if isinstance(d, dict) else None
        return d
    spec = [("median abs distance error [%]", ("distance_error_pct", "median"), 2),
            ("max abs distance error [%]", ("distance_error_pct", "max"), 2),
            ("median signed distance error [%]", ("distance_error_pct", "median_signed"), 2),
            ("throws within 5 % [fraction]", ("distance_error_pct", "within_5pct_fraction"), 2),
            ("trajectory RMSE [m]", ("trajectory_rmse_m",), 3),
            ("attitude φ RMSE [deg]", ("phi_rmse_deg",), 2),
            ("median apex error [m]", ("apex_error_m",), 3)]
    rows = [[name, _fmt(g(before, *path), nd), _fmt(g(after, *path), nd)] for name, path, nd in spec]
    return _table(["metric", label_before, label_after], rows)


def section_closed_loop(s):
    s.need_core("closed loop")
    lines = ["## 4. Closing the loop: model against the measured throws", ""]
    a = s.analysis()
    if s.analysis_error is not None:
        raise s.analysis_error
    if a is not None:
        lines += [f"**Finding** (turbojav_core.analyze, the same as `jav_sim analyze`): {a.explanation}", ""]
        checks = a.data_checks
        if checks:
            crows = [[c.name, _fmt(c.value, 6), _fmt(c.expected, 6), _fmt(c.tolerance, 3), c.verdict]
                     for c in checks]
            lines += ["Data checks before any modelling (tolerances from the data's own scatter):", "",
                      _table(["check", "value", "expected", "tolerance", "verdict"], crows), ""]
        if a.selected_terms:
            rows = [[t.name, t.kind, name, f"{v:.6g}", _fmt(sd, 4)]
                    for t in a.selected_terms for name, v, sd in zip(t.param_names, t.params, t.params_std)]
            lines += ["Selected term(s):", "", _table(["term", "kind", "parameter", "value", "std"], rows), ""]
        else:
            lines += ["Selected terms: none (the nominal model is not improved significantly).", ""]
        lines += ["Before (simulation A: reduced tunnel table, field air, no extra term) and after "
                  "(with the selected terms), over all throws:", "",
                  _metrics_rows(a.baseline.to_dict(), a.final_metrics.to_dict(), "before (simulation A)",
                                "after (selected model)"), ""]
        # Largest BIC decrease first; ties keep the JSON's order (by BIC).
        cands = sorted(sorted(a.candidates, key=lambda c: c.bic), key=lambda c: c.delta_bic)[:8]
        crow = [[c.effect, _fmt(c.delta_bic, 1), _fmt(100 * c.rms_reduction, 2), _fmt(c.distance_shift_m, 3),
                 _fmt(c.cv_rmse_m, 3) if c.cv_rmse_m is not None else "-", "yes" if c.accepted else "no",
                 c.reason] for c in cands]
        lines += ["Candidates tried (largest BIC decrease first; ΔBIC < 0 is an improvement):", "",
                  _table(["terms", "ΔBIC", "RMS fall [%]", "distance shift [m]", "CV RMSE [m]", "accepted", "reason"], crow),
                  "", "Full finding: [analyze/analysis.json](analyze/analysis.json), the engine's own page "
                  "[analyze/report.md](analyze/report.md).", ""]
        per = a.table("throws")
        p = plotting.distance_errors(per["throw_id"], {"before (simulation A)": per["baseline_error_pct"],
                                                       "after (selected model)": per["final_error_pct"]},
                                     s.fig("distance_errors"), s.formats)
        lines += [s.img(p, "distance errors"), ""]
        r = a.table("residuals")  # the columns of analyze/residuals_nominal.csv
        if len(r["t_s"]):
            series = []
            for tid in np.unique(r["throw_id"]):
                m = r["throw_id"] == tid
                series.append({"id": int(tid), "t_s": r["t_s"][m], "dx_m": r["dx_m"][m],
                               "dy_m": r["dy_m"][m], "dphi_deg": r["dphi_deg"][m]})
            pr = plotting.residuals_vs_time(series, s.fig("residuals_vs_time_nominal"), s.formats,
                                            title="Flight-track residuals of the nominal model (measured - simulated)")
            model = None
            k_sel = [t for t in a.selected_terms if t.name == "pitch_damping_quadratic"]
            if k_sel:
                k = k_sel[0].params[0]
                wg = np.linspace(np.nanmin(r["phidot_rad_s"]), np.nanmax(r["phidot_rad_s"]), 100)
                model = {"phidot_rad_s": wg, "moment": _damping_curve(s, k, wg), "label": f"eq. (6), fitted k = {k:.3g}"}
            pm = plotting.residual_moment(r["phidot_rad_s"], r["alpha_deg"], r["residual_moment_Nm"],
                                          s.fig("residual_moment_nominal"), s.formats, model=model)
            lines += ["Residual diagnosis of the nominal model (from analyze's residuals): track residuals "
                      "against time, and the residual pitching moment against pitch rate and angle of "
                      "attack. A trend opposite in sign to φ̇ is the signature of missing pitch damping.", "",
                      s.img(pr, "residuals vs time"), "", s.img(pm, "residual moment"), ""]
        rows = [[b.id, f"{b.distance_tape_m:.2f}", f"{b.distance_sim_m:.2f}", f"{b.distance_error_pct:+.2f}",
                 f"{f.distance_sim_m:.2f}", f"{f.distance_error_pct:+.2f}"]
                for b, f in zip(a.baseline_throws, a.final_throws)]
        lines += ["<details><summary>per-throw distances</summary>", "",
                  _table(["throw", "tape [m]", "before [m]", "before error [%]", "after [m]", "after error [%]"], rows),
                  "", "</details>", ""]
        return lines
    # Without the engine's analysis: simulation A against simulation B from the release estimates.
    if not s.releases:
        raise NotAvailable("closed loop: no release conditions (section 2 did not run)")
    lines += ["> Not available yet: the engine's closed-loop analysis (turbojav_core.analyze); "
              "below, simulation A (no extra term) against simulation B (quadratic pitch "
              f"damping k = {K_SIMULATION_B:g}) per throw, from the release conditions of "
              "section 2.", ""]
    ids, ea, eb, rows = [], [], [], []
    for th in s.campaign["throws"]:
        sa = _simulate(s, th["id"], 0.0)
        sb = _simulate(s, th["id"], K_SIMULATION_B)
        e1 = 100 * (sa.distance_m - th["tape_m"]) / th["tape_m"]
        e2 = 100 * (sb.distance_m - th["tape_m"]) / th["tape_m"]
        ids.append(th["id"]); ea.append(e1); eb.append(e2)
        rows.append([th["id"], f"{th['tape_m']:.2f}", f"{sa.distance_m:.2f}", f"{e1:+.1f}",
                     f"{sb.distance_m:.2f}", f"{e2:+.1f}"])
    ea, eb = np.array(ea), np.array(eb)
    summ = lambda e: {"distance_error_pct": {"median": float(np.median(np.abs(e))), "max": float(np.max(np.abs(e))),
                                             "median_signed": float(np.median(e)),
                                             "within_5pct_fraction": float(np.mean(np.abs(e) <= 5))}}
    lines += [_metrics_rows(summ(ea), summ(eb), "simulation A", f"simulation B (k = {K_SIMULATION_B:g})"), ""]
    p = plotting.distance_errors(ids, {"simulation A (k = 0)": ea, f"simulation B (k = {K_SIMULATION_B:g})": eb},
                                 s.fig("distance_errors"), s.formats)
    lines += [s.img(p, "distance errors"), ""]
    series = _residual_series(s, 0.0)
    pr = plotting.residuals_vs_time(series, s.fig("residuals_vs_time_simA"), s.formats,
                                    title="Flight-track residuals of simulation A (measured - simulated)")
    w, al, dm = _moment_residual(s)
    wg = np.linspace(np.nanmin(w), np.nanmax(w), 100)
    pm = plotting.residual_moment(w, al, dm, s.fig("residual_moment"), s.formats, model={
        "phidot_rad_s": wg, "moment": _damping_curve(s, K_SIMULATION_B, wg), "label": f"eq. (6), k = {K_SIMULATION_B:g}"})
    lines += ["Residual diagnosis of simulation A: the pitching moment the measured attitude needs "
              "(I φ̈ from a local fit) minus the table's moment at the measured state.", "",
              s.img(pr, "residuals vs time"), "", s.img(pm, "residual moment"), "",
              "<details><summary>per-throw distances</summary>", "",
              _table(["throw", "tape [m]", "A [m]", "A error [%]", "B [m]", "B error [%]"], rows),
              "", "</details>", ""]
    return lines


def _distance_map(s, V0, y0, theta, alphas, phidots, k):
    A, P = np.meshgrid(alphas, phidots)
    rel = np.column_stack([np.full(A.size, V0), np.full(A.size, theta), A.ravel(), P.ravel(),
                           np.full(A.size, y0)])
    d = s.tc.simulate_batch(rel, k=k, aero=s.aero, **s.sim_kwargs())
    return d.reshape(P.shape)


def section_optimum(s):
    tc = s.need_core("optimum")
    lines = ["## 5. Optimal release and Fig. 4", ""]
    if s.releases:
        v = np.array([[r["V0_mps"], r["y0_m"]] for r in s.releases.values()])
        V0, y0 = float(np.median(v[:, 0])), float(np.median(v[:, 1]))
        where = "median release speed and height of the campaign"
    else:
        V0, y0 = 14.4, 2.21
        where = "the paper's Fig. 3 release speed and height"
    k = K_SIMULATION_B
    an = s.analysis() if hasattr(tc, "analyze") else None
    if an is not None and an.selected_terms:
        mkw = {"model": str(s.analysis_json)}
        model_label = "the closed loop's selected model (" + s.model_b()[0].split("(", 1)[1]
    else:
        mkw = {"k": k}
        model_label = f"simulation B (k = {k:g})"
    rows = []
    if hasattr(tc, "distance_map"):
        dm = tc.distance_map(V0, y0, list(FIG4_THETA0_DEG), aero=s.aero, grid=41, **mkw, **s.sim_kwargs())
        alphas, phidots = dm["alpha0_deg"], dm["phidot0_rad_s"]
        maps = np.transpose(dm["distance_m"], (0, 2, 1))  # (theta, phidot, alpha) for the plot
        map_note = f"engine distance_map, {dm['distance_m'].size} flights"
    else:
        alphas, phidots = np.linspace(-20, 20, 41), np.linspace(-10, 10, 41)
        maps = np.array([_distance_map(s, V0, y0, th, alphas, phidots, k) for th in FIG4_THETA0_DEG])
        map_note = f"simulate_batch grid, {maps.size} flights"
    optima = []
    if hasattr(tc, "optimize"):
        for th in FIG4_THETA0_DEG:
            o = tc.optimize(V0, y0, aero=s.aero, theta0_deg=th, starts=0, **mkw, **s.sim_kwargs())
            optima.append((o["alpha0_deg"], o["phidot0_rad_s"], o["distance_m"]))
            rows.append([f"{th:g} (fixed)", f"{o['alpha0_deg']:.2f}", f"{o['phidot0_rad_s']:.3f}",
                         f"{o['distance_m']:.3f}", f"{o['loss_per_1deg_alpha0_m']:.3f}",
                         f"{o['loss_per_0.1rad_s_phidot0_m']:.3f}", "n/a", "-"])
        o = tc.optimize(V0, y0, aero=s.aero, **mkw, **s.sim_kwargs())
        rows.append([f"{o['theta0_deg']:.2f} (free)", f"{o['alpha0_deg']:.2f}", f"{o['phidot0_rad_s']:.3f}",
                     f"{o['distance_m']:.3f}", f"{o['loss_per_1deg_alpha0_m']:.3f}",
                     f"{o['loss_per_0.1rad_s_phidot0_m']:.3f}", f"{o['loss_per_1deg_theta0_m']:.3f}",
                     "yes" if o["starts_agree"] else "NO"])
        (s.out / "optimum.json").write_text(json.dumps(o.to_dict(), indent=2))
        lines.append("Optimum by the engine's optimizer (turbojav_core.optimize: DIRECT-L + BOBYQA, "
                     "with 3 extra CRS2 starts checking that the free search finds the same optimum); the loss columns are the "
                     "distance lost for a release error of 1° (α0, θ0) or 0.1 rad/s (φ̇0). Full result "
                     "of the free search: [optimum.json](optimum.json).")
        header = ["θ0 [deg]", "α0* [deg]", "φ̇0* [rad/s]", "distance [m]", "loss 1° α0 [m]",
                  "loss 0.1 rad/s φ̇0 [m]", "loss 1° θ0 [m]", "starts agree"]
    else:
        for i in range(len(FIG4_THETA0_DEG)):
            j = np.unravel_index(np.nanargmax(maps[i]), maps[i].shape)
            optima.append((alphas[j[1]], phidots[j[0]], maps[i][j]))
            rows.append([f"{FIG4_THETA0_DEG[i]:g} (fixed)", f"{optima[-1][0]:.1f}",
                         f"{optima[-1][1]:.2f}", f"{optima[-1][2]:.2f}"])
        header = ["θ0 [deg]", "α0* [deg]", "φ̇0* [rad/s]", "distance [m]"]
        lines.append("> Not available yet: the engine's optimizer binding (turbojav_core.optimize); "
                     "the table gives the best grid point per θ0.")
    lines += ["", f"Model: {model_label}, aero table {s.aero_source}; V0 = {V0:.2f} m/s and "
              f"y0 = {y0:.2f} m ({where}); field air.", "",
              _table(header, rows), "", f"Fig. 4 grid: {map_note}.", ""]
    p = plotting.fig4_distance_maps(alphas, phidots, np.array(maps), FIG4_THETA0_DEG,
                                    s.fig("fig4_distance_maps"), s.formats, optima=optima,
                                    fixed=f"V0 = {V0:.1f} m/s, y0 = {y0:.2f} m")
    lines += [s.img(p, "Fig. 4"), ""]
    return lines


# --------------------------------------------------------------------------- release scatter
# Stated default scatter of the report's dispersion section (one sigma; the CLI's defaults):
# an illustrative club athlete, not measured (`jav_sim dispersion --scatter-from` measures one).
DEFAULT_SCATTER = {"sd_V0_mps": 0.5, "sd_theta0_deg": 2.0, "sd_alpha0_deg": 3.0,
                   "sd_phidot0_rad_s": 1.0, "sd_y0_m": 0.05}
DISPERSION_SAMPLES = 1024  # draws; the Sobol indices add 6 x 1024 flights (about a second)
_SOBOL_LABEL = {"V0": "release speed V0", "theta0": "flight-path angle θ0",
                "alpha0": "angle of attack α0", "phidot0": "pitch rate φ̇0", "y0": "release height y0",
                "wind": "wind"}


def section_dispersion(s):
    tc = s.need_core("release scatter")
    if not hasattr(tc, "dispersion"):
        raise NotAvailable("release scatter: turbojav_core.dispersion is not bound")
    if not s.releases:
        raise NotAvailable("release scatter: no release conditions (section 2 did not run)")
    keys = ("V0_mps", "theta0_deg", "alpha0_deg", "phidot0_rad_s", "y0_m")
    med = {k: float(np.median([r[k] for r in s.releases.values()])) for k in keys}
    an = s.analysis() if hasattr(tc, "analyze") else None
    mkw = {"model": str(s.analysis_json)} if an is not None and an.selected_terms else {"k": K_SIMULATION_B}
    r = tc.dispersion(med["V0_mps"], med["theta0_deg"], med["alpha0_deg"], med["phidot0_rad_s"],
                      med["y0_m"], aero=s.aero, samples=DISPERSION_SAMPLES, **DEFAULT_SCATTER, **mkw,
                      **s.sim_kwargs())
    d = r.to_dict()
    (s.out / "dispersion.json").write_text(json.dumps(d, indent=2))
    dist, so = d["distance_m"], d["sobol"]
    marks = sorted({math.ceil(dist["p50"]), math.ceil(dist["p90"])})  # round marks a coach would set
    lines = ["## 6. Release scatter at the campaign's median release", "",
             f"Aim: the campaign's median release (V0 {med['V0_mps']:.2f} m/s, θ0 {med['theta0_deg']:.2f}°, "
             f"α0 {med['alpha0_deg']:.2f}°, φ̇0 {med['phidot0_rad_s']:.3f} rad/s, y0 {med['y0_m']:.2f} m). "
             "Stated default scatter (one sigma, illustrative, not measured): V0 "
             f"{DEFAULT_SCATTER['sd_V0_mps']:g} m/s, θ0 {DEFAULT_SCATTER['sd_theta0_deg']:g}°, "
             f"α0 {DEFAULT_SCATTER['sd_alpha0_deg']:g}°, φ̇0 {DEFAULT_SCATTER['sd_phidot0_rad_s']:g} rad/s, "
             f"y0 {DEFAULT_SCATTER['sd_y0_m']:g} m; {d['n_samples']} quasi-random draws, "
             f"{d['n_flights']} flights (turbojav_core.dispersion, as `jav_sim dispersion`). "
             "Full result: [dispersion.json](dispersion.json).", "",
             _table(["mean [m]", "sd [m]", "p10 [m]", "p50 [m]", "p90 [m]", "beyond the alpha table"],
                    [[f"{dist['mean']:.2f}", f"{dist['std']:.2f}", f"{dist['p10']:.2f}", f"{dist['p50']:.2f}",
                      f"{dist['p90']:.2f}", f"{100 * d['fraction_beyond_alpha_range']:.1f} %"]]), ""]
    names = [n for n in ("V0", "theta0", "alpha0", "phidot0", "y0", "wind") if so["active"][n]]
    rows = [[_SOBOL_LABEL[n], f"{so['first'][n]:.3f} ± {so['first_conf'][n]:.3f}",
             f"{so['total'][n]:.3f} ± {so['total_conf'][n]:.3f}"] for n in names]
    top = max(names, key=lambda n: so["total"][n])
    lines += [_table(["input", "first-order index", "total index"], rows), "",
              f"**The variable that matters most is the {_SOBOL_LABEL[top]}**: its total Sobol index is "
              f"{so['total'][top]:.2f}, i.e. fixing it alone would remove about {100 * so['total'][top]:.0f} % "
              "of the distance variance under this scatter (Saltelli/Jansen estimators, "
              f"{100 * so['conf_level']:.0f} % bootstrap intervals).", ""]
    p1 = plotting.dispersion_histogram(r.distance_m, s.fig("dispersion_histogram"), marks_m=marks,
                                       stats=dist, formats=s.formats)
    p2 = plotting.sobol_indices(d, s.fig("sobol_indices"), formats=s.formats)
    lines += [s.img(p1, "distance histogram"), "", s.img(p2, "Sobol indices"), ""]
    return lines


def section_run_analysis(s):
    """Run the engine's closed loop first (its result feeds Fig. 3, section 4 and the optimum);
    it writes no text of its own."""
    if s.tc is not None:
        s.analysis()
    return []


SECTIONS = [("aero table and Fig. 2", section_aero), ("release conditions", section_releases),
            ("closed-loop analysis (engine)", section_run_analysis),
            ("Fig. 3", section_fig3), ("closed loop", section_closed_loop),
            ("optimum and Fig. 4", section_optimum), ("release scatter", section_dispersion)]


def write_report(out_dir, campaign_dir=None, formats=("png",), log=sys.stderr):
    """Run every section; write OUT_DIR/report.md. Returns (path, failures: list of str)."""
    t_start = time.time()
    s = Study(out_dir, campaign_dir or data_dir() / "campaign", formats)
    s.out.mkdir(parents=True, exist_ok=True)
    body, failures, timings = [], [], []
    for name, fn in SECTIONS:
        t0 = time.time()
        try:
            body += fn(s)
        except NotAvailable as e:
            body += [f"## {name}", "", f"> Not available yet: {e}", ""]
        except Exception as e:  # keep going: the page says which part failed and why
            failures.append(f"{name}: {type(e).__name__}: {e}")
            body += [f"## {name}", "", f"> **Failed**: `{type(e).__name__}: {e}`", ""]
            traceback.print_exc(file=log)
        timings.append((name, time.time() - t0))
        print(f"report: {name}: {timings[-1][1]:.1f} s", file=log)
    head = ["# turbo-jav study report", "",
            f"Campaign: `{s.campaign_dir}` ({len(s.campaign['throws'])} throws); field air "
            f"{s.air['temperature_C']:g} °C, {s.air['pressure_Pa']:g} Pa; javelin `{s.javelin_path}`.",
            f"Engine: {'turbojav_core ' + s.tc.__version__ if s.tc else 'not available'}. "
            f"Generated in {time.time() - t_start:.1f} s.", ""]
    if failures:
        head += ["**Parts that failed:** " + "; ".join(failures), ""]
    text = "\n".join(head + body + ["---", "Timings: " + ", ".join(f"{n} {t:.1f} s" for n, t in timings), ""])
    path = s.out / "report.md"
    tmp = path.with_name(f".report.md.tmp.{os.getpid()}")
    tmp.write_text(text)
    os.replace(tmp, path)
    return path, failures


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m turbojav.report",
                                 description="Run the whole study on a campaign folder and write "
                                             "OUT_DIR/report.md with its figures.")
    ap.add_argument("out_dir", help="output folder (created)")
    ap.add_argument("--campaign", help="campaign folder (default: the bundled data/campaign)")
    ap.add_argument("--svg", action="store_true", help="also write every figure as SVG")
    a = ap.parse_args(argv)
    try:
        path, failures = write_report(a.out_dir, a.campaign, ("png", "svg") if a.svg else ("png",))
    except (OSError, ValueError, KeyError) as e:  # unreadable campaign folder: nothing written
        print(f"error: {e}", file=sys.stderr)
        return 1
    print(f"report written to {path}")
    for f in failures:
        print(f"error: {f}", file=sys.stderr)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
