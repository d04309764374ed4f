"""Figures of the study (matplotlib, Agg backend): the paper's Fig. 2 (a) and (b), Fig. 3 (a)
and (b), Fig. 4, and the residual-diagnosis figures of ``analyze``.

Every function takes plain arrays / dicts (or objects with the same attribute names, e.g. a
turbojav_core.SimResult), writes PNG (plus SVG with ``formats=("png", "svg")``) and returns the
list of written paths. Axis labels carry units.
"""
import os
from pathlib import Path

import matplotlib

if not os.environ.get("MPLBACKEND"):
    matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

__all__ = ["save", "fig2a_coefficients_vs_re", "fig2b_coefficients_vs_alpha", "fig3_throw",
           "fig4_distance_maps", "distance_errors", "residuals_vs_time", "residual_moment",
           "dispersion_histogram", "sobol_indices"]

_COEFFS = (("cd", "$C_d$", "drag coefficient $C_d$ [-]"),
           ("cl", "$C_l$", "lift coefficient $C_l$ [-]"),
           ("cm", "$C_m$", "moment coefficient $C_m$ [-]"))
_STYLE = {"font.size": 10, "axes.grid": True, "grid.alpha": 0.3, "figure.dpi": 100,
          "savefig.bbox": "tight"}


def _get(obj, key, default=None):
    if isinstance(obj, dict):
        return obj.get(key, default)
    return getattr(obj, key, default)


def _arr(obj, key):
    v = _get(obj, key)
    if v is None:
        raise ValueError(f"plot input has no '{key}', need an array named {key}")
    return np.asarray(v, dtype=float)


def save(fig, path, formats=("png",), dpi=130):
    """Write fig to path (suffix replaced per format) through a temporary file and a rename;
    close it; return the written paths."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    out = []
    for fmt in formats:
        target = path.with_suffix("." + fmt)
        tmp = target.with_name(f".{target.name}.tmp.{os.getpid()}")
        fig.savefig(tmp, format=fmt, dpi=dpi)
        os.replace(tmp, target)
        out.append(target)
    plt.close(fig)
    return out


def fig2a_coefficients_vs_re(groups, path, formats=("png",)):
    """Fig. 2 (a): Cd, Cl, Cm against the Reynolds number at fixed angles of attack.

    groups: {alpha_deg: {"Re": [...], "cd": [...], "cd_std": [...], "cl": ..., "cl_std": ...,
    "cm": ..., "cm_std": ...}} -- one point per tunnel speed (mean and one-sigma spread).
    """
    with plt.rc_context(_STYLE):
        fig, axes = plt.subplots(1, 3, figsize=(13, 4.2))
        cmap = plt.get_cmap("viridis")
        alphas = sorted(groups)
        for i, a in enumerate(alphas):
            g = groups[a]
            colour = cmap(i / max(1, len(alphas) - 1) * 0.9)
            re = _arr(g, "Re")
            for ax, (k, _sym, _lab) in zip(axes, _COEFFS):
                std = _get(g, k + "_std")
                ax.errorbar(re, _arr(g, k), yerr=None if std is None else np.asarray(std),
                            marker="o", ms=4, capsize=3, lw=1.2, color=colour,
                            label=f"$\\alpha$ = {a:g}°")
        for ax, (_k, sym, lab) in zip(axes, _COEFFS):
            ax.set_xlabel("Reynolds number Re = ρUl/μ [-]")
            ax.set_ylabel(lab)
            ax.set_title(f"{sym} vs Re")
            ax.ticklabel_format(axis="x", style="sci", scilimits=(0, 0))
        axes[0].legend(fontsize=8, loc="center right")
        fig.suptitle("Fig. 2 (a): wind-tunnel coefficients against Reynolds number "
                     "(mean ± 1σ per speed)")
        return save(fig, path, formats)


def fig2b_coefficients_vs_alpha(points, curve, path, formats=("png",), alpha_edge_deg=None):
    """Fig. 2 (b): Cd, Cl, Cm against the angle of attack: measured means with error bars
    (mirrored to negative alpha by symmetry, open markers) and the mirrored natural spline.

    points: {"alpha_deg", "cd", "cd_std", "cl", "cl_std", "cm", "cm_std"} (alpha >= 0);
    curve: {"alpha_deg", "cd", "cl", "cm"} on a fine grid (negative and positive alpha).
    alpha_edge_deg: last measured alpha; the continuation beyond it is drawn dashed.
    """
    a = _arr(points, "alpha_deg")
    ca = _arr(curve, "alpha_deg")
    sign = {"cd": 1.0, "cl": -1.0, "cm": -1.0}
    with plt.rc_context(_STYLE):
        fig, axes = plt.subplots(1, 3, figsize=(13, 4.2))
        for ax, (k, sym, lab) in zip(axes, _COEFFS):
            c = _arr(points, k)
            std = _get(points, k + "_std")
            std = None if std is None else np.asarray(std, float)
            ax.errorbar(a, c, yerr=std, fmt="o", ms=5, capsize=3, color="C0", label="measured mean ± 1σ")
            m = a > 0
            ax.errorbar(-a[m], sign[k] * c[m], yerr=None if std is None else std[m], fmt="o",
                        ms=5, capsize=3, mfc="white", color="C0", label="mirrored")
            cv = _arr(curve, k)
            if alpha_edge_deg is not None:
                inside = np.abs(ca) <= alpha_edge_deg + 1e-9
                ax.plot(ca[inside], cv[inside], "-", color="C3", lw=1.6, label="mirrored natural spline")
                for side in (ca > alpha_edge_deg, ca < -alpha_edge_deg):
                    if side.any():
                        ax.plot(ca[side], cv[side], "--", color="C3", lw=1.2)
                ax.axvspan(ca.min(), -alpha_edge_deg, color="0.9", zorder=0)
                ax.axvspan(alpha_edge_deg, ca.max(), color="0.9", zorder=0)
            else:
                ax.plot(ca, cv, "-", color="C3", lw=1.6, label="mirrored natural spline")
            ax.axhline(0, color="k", lw=0.6)
            ax.axvline(0, color="k", lw=0.6)
            ax.set_xlabel("angle of attack α [deg]")
            ax.set_ylabel(lab)
            ax.set_title(f"{sym} vs α")
        axes[0].legend(fontsize=8, loc="upper center")
        title = "Fig. 2 (b): coefficients against angle of attack"
        if alpha_edge_deg is not None:
            title += f" (grey: beyond the measured |α| ≤ {alpha_edge_deg:g}°, dashed continuation)"
        fig.suptitle(title)
        return save(fig, path, formats)


def fig3_throw(measured, simulations, path, formats=("png",), title=None):
    """Fig. 3: (a) trajectory y against x and (b) angle of attack against x of one throw:
    the measured track and any number of simulations.

    measured: {"x_m", "y_m", "alpha_deg"}; simulations: {label: obj with x_m, y_m, alpha_deg}
    (a turbojav_core.SimResult works), e.g. {"simulation A (k = 0)": ..., "simulation B": ...}.
    """
    with plt.rc_context(_STYLE):
        fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 7.5), sharex=True)
        ax1.plot(_arr(measured, "x_m"), _arr(measured, "y_m"), "o", ms=3.5, color="k",
                 mfc="none", label="measured (field camera)")
        ax2.plot(_arr(measured, "x_m"), _arr(measured, "alpha_deg"), "o", ms=3.5, color="k",
                 mfc="none", label="measured")
        styles = ["-", "--", "-.", ":"]
        for i, (label, sim) in enumerate(simulations.items()):
            ax1.plot(_arr(sim, "x_m"), _arr(sim, "y_m"), styles[i % 4], lw=1.8, color=f"C{i}", label=label)
            ax2.plot(_arr(sim, "x_m"), _arr(sim, "alpha_deg"), styles[i % 4], lw=1.8, color=f"C{i}", label=label)
        ax1.set_ylabel("height y [m]")
        ax1.set_title("(a) trajectory")
        ax1.set_ylim(bottom=0)
        ax1.legend(fontsize=9)
        ax2.axhline(0, color="k", lw=0.6)
        ax2.set_xlabel("downrange distance x [m]")
        ax2.set_ylabel("angle of attack α [deg]")
        ax2.set_title("(b) angle of attack")
        ax2.legend(fontsize=9)
        fig.suptitle(title or "Fig. 3: measured throw and simulations")
        return save(fig, path, formats)


def fig4_distance_maps(alpha0_deg, phidot0_rad_s, distance_m, theta0_deg, path,
                       formats=("png",), optima=None, fixed=None, levels=None):
    """Fig. 4: heat maps of the landing distance over (alpha0, phidot0), one panel per theta0,
    with labelled contour lines.

    alpha0_deg: (nA,) [deg]; phidot0_rad_s: (nP,) [rad/s]; distance_m: (nT, nP, nA) [m];
    theta0_deg: (nT,) [deg]; optima: optional list of (alpha0_deg, phidot0_rad_s, distance_m)
    per panel, marked with a star; fixed: text naming the fixed release values (V0, y0).
    """
    a = np.asarray(alpha0_deg, float)
    p = np.asarray(phidot0_rad_s, float)
    d = np.asarray(distance_m, float)
    th = np.atleast_1d(np.asarray(theta0_deg, float))
    if d.shape != (len(th), len(p), len(a)):
        raise ValueError(f"distance_m shape {d.shape}, need (n_theta0, n_phidot0, n_alpha0) = "
                         f"{(len(th), len(p), len(a))}")
    vmin, vmax = np.nanmin(d), np.nanmax(d)
    if levels is None:
        step = max(0.5, round((vmax - vmin) / 10.0 * 2) / 2)
        levels = np.arange(np.floor(vmin / step) * step, vmax + step, step)
    with plt.rc_context(_STYLE):
        fig, axes = plt.subplots(1, len(th), figsize=(5.0 * len(th) + 1.0, 4.6), squeeze=False)
        axes = axes[0]
        mesh = None
        for i, (ax, t) in enumerate(zip(axes, th)):
            mesh = ax.pcolormesh(a, p, d[i], shading="auto", cmap="viridis", vmin=vmin, vmax=vmax)
            cs = ax.contour(a, p, d[i], levels=levels, colors="white", linewidths=0.8)
            ax.clabel(cs, fmt="%g m", fontsize=7, inline=True)
            if optima is not None and optima[i] is not None:
                oa, op, od = optima[i]
                ax.plot([oa], [op], marker="*", ms=14, color="red", mec="k",
                        label=f"max {od:.2f} m")
                ax.legend(fontsize=8, loc="lower right")
            ax.set_title(rf"$\theta_0$ = {t:g}°")
            ax.set_xlabel(r"release angle of attack $\alpha_0$ [deg]")
            ax.grid(False)
        axes[0].set_ylabel(r"release pitch rate $\dot{\varphi}_0$ [rad/s]")
        cb = fig.colorbar(mesh, ax=list(axes), shrink=0.95, pad=0.02)
        cb.set_label("landing distance [m]")
        fig.suptitle("Fig. 4: landing distance over release angle of attack and pitch rate"
                     + (f" ({fixed})" if fixed else ""))
        return save(fig, path, formats)


def distance_errors(ids, errors_pct, path, formats=("png",), title=None):
    """Signed distance error (simulated - tape) / tape [%] per throw for several models.

    ids: (N,) throw ids; errors_pct: {label: (N,) [%]}.
    """
    ids = np.asarray(ids)
    x = np.arange(len(ids))
    n = max(1, len(errors_pct))
    w = 0.8 / n
    with plt.rc_context(_STYLE):
        fig, ax = plt.subplots(figsize=(max(8, 0.3 * len(ids) + 2), 4))
        for i, (label, e) in enumerate(errors_pct.items()):
            e = np.asarray(e, float)
            ax.bar(x + (i - (n - 1) / 2) * w, e, w, color=f"C{i}",
                   label=f"{label} (median |e| {np.nanmedian(np.abs(e)):.1f} %)")
        ax.axhline(0, color="k", lw=0.7)
        for lim in (-5, 5):
            ax.axhline(lim, color="0.5", lw=0.7, ls=":")
        ax.set_xticks(x)
        ax.set_xticklabels([str(int(i)) for i in ids], fontsize=7)
        ax.set_xlabel("throw id")
        ax.set_ylabel("distance error (sim - tape) / tape [%]")
        ax.legend(fontsize=8)
        ax.set_title(title or "Predicted landing distance against the tape")
        return save(fig, path, formats)


def residuals_vs_time(series, path, formats=("png",), title=None):
    """Residuals (measured - simulated) of the flight tracks against time, one line per throw.

    series: list of {"id", "t_s", "dx_m", "dy_m", "dphi_deg"} (dphi_deg optional).
    """
    keys = [("dx_m", "x residual [m]"), ("dy_m", "y residual [m]"), ("dphi_deg", "φ residual [deg]")]
    keys = [k for k in keys if any(_get(s, k[0]) is not None for s in series)]
    with plt.rc_context(_STYLE):
        fig, axes = plt.subplots(len(keys), 1, figsize=(9, 2.6 * len(keys) + 0.6), sharex=True,
                                 squeeze=False)
        axes = axes[:, 0]
        cmap = plt.get_cmap("tab20")
        for j, s in enumerate(series):
            t = _arr(s, "t_s")
            for ax, (k, _lab) in zip(axes, keys):
                if _get(s, k) is not None:
                    ax.plot(t, _arr(s, k), lw=0.9, alpha=0.8, color=cmap(j % 20))
        for ax, (_k, lab) in zip(axes, keys):
            ax.axhline(0, color="k", lw=0.7)
            ax.set_ylabel(lab)
        axes[-1].set_xlabel("time since release t [s]")
        fig.suptitle(title or f"Flight-track residuals (measured - simulated), {len(series)} throws")
        return save(fig, path, formats)


def _binned_median(x, y, nbins=12):
    x, y = np.asarray(x, float), np.asarray(y, float)
    ok = np.isfinite(x) & np.isfinite(y)
    x, y = x[ok], y[ok]
    if len(x) < 2 * nbins:
        return np.array([]), np.array([])
    edges = np.quantile(x, np.linspace(0, 1, nbins + 1))
    idx = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, nbins - 1)
    xc = np.array([np.median(x[idx == b]) for b in range(nbins) if (idx == b).any()])
    yc = np.array([np.median(y[idx == b]) for b in range(nbins) if (idx == b).any()])
    return xc, yc


def residual_moment(phidot_rad_s, alpha_deg, moment_residual, path, formats=("png",),
                    unit="N m", title=None, model=None):
    """Residual pitching moment (measured - model) against pitch rate and against angle of
    attack: the signature of a missing term (e.g. pitch damping ~ -phidot|phidot|).

    phidot_rad_s, alpha_deg, moment_residual: equal-length samples; unit: of the residual;
    model: optional {"phidot_rad_s": [...], "moment": [...], "label": str} curve to overlay.
    """
    w = np.asarray(phidot_rad_s, float)
    a = np.asarray(alpha_deg, float)
    r = np.asarray(moment_residual, float)
    if not (len(w) == len(a) == len(r)):
        raise ValueError(f"residual_moment: lengths {len(w)}, {len(a)}, {len(r)}, need equal")
    with plt.rc_context(_STYLE):
        fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 4.4), sharey=True)
        for ax, x, lab in ((ax1, w, r"pitch rate $\dot{\varphi}$ [rad/s]"), (ax2, a, "angle of attack α [deg]")):
            ax.plot(x, r, ".", ms=3, alpha=0.35, color="C0", label="samples")
            xc, yc = _binned_median(x, r)
            if len(xc):
                ax.plot(xc, yc, "o-", color="C3", lw=1.6, label="binned median")
            ax.axhline(0, color="k", lw=0.7)
            ax.set_xlabel(lab)
        if model is not None:
            ax1.plot(_arr(model, "phidot_rad_s"), _arr(model, "moment"), "--", color="k",
                     lw=1.4, label=_get(model, "label", "model term"))
        # Robust limits: a few outliers (track glitches) must not flatten the trend.
        fin = r[np.isfinite(r)]
        if len(fin) > 20:
            lo, hi = np.quantile(fin, [0.005, 0.995])
            pad = 0.15 * (hi - lo)
            ax1.set_ylim(lo - pad, hi + pad)
        ax1.set_ylabel(f"residual pitching moment [{unit}]")
        ax1.legend(fontsize=8)
        fig.suptitle(title or "Residual pitching moment against pitch rate and angle of attack")
        return save(fig, path, formats)


def _as_dict(result):
    """A turbojav_core.DispersionResult (its to_dict()) or the CLI's JSON dict."""
    return result.to_dict() if hasattr(result, "to_dict") else result


def dispersion_histogram(distance_m, path, marks_m=(), stats=None, formats=("png",), title=None):
    """Histogram of the scattered distances [m] with the marks and the percentiles.

    distance_m: (N,) distances (DispersionResult.distance_m); marks_m: distances to beat [m]
    (each labelled with the share of draws beyond it); stats: the CLI's distance_m dict
    {mean, p10, p50, p90, ...} (drawn as lines; default: computed from distance_m).
    """
    d = np.asarray(distance_m, dtype=float)
    if d.ndim != 1 or d.size < 2 or not np.all(np.isfinite(d)):
        raise ValueError("distance_m must be a 1-D array of at least 2 finite distances [m]")
    if stats is None:
        stats = {"p10": np.percentile(d, 10), "p50": np.percentile(d, 50), "p90": np.percentile(d, 90),
                 "mean": float(np.mean(d))}
    with plt.rc_context(_STYLE):
        fig, ax = plt.subplots(figsize=(7, 4))
        ax.hist(d, bins=min(80, max(10, int(np.sqrt(d.size)))), color="C0", alpha=0.75,
                label=f"{d.size} draws")
        for i, key in enumerate(("p10", "p50", "p90")):
            if key in stats:
                ax.axvline(stats[key], color="k", lw=1.0, ls=("--", "-", "--")[i])
                ax.annotate(f"{key} {stats[key]:.2f} m", (stats[key], 0.02), xycoords=("data", "axes fraction"),
                            rotation=90, va="bottom", ha="right", fontsize=8)
        for j, m in enumerate(marks_m):
            p = float(np.mean(d > m))
            ax.axvline(m, color=f"C{j + 1}", lw=1.5, label=f"mark {m:g} m: beaten by {100 * p:.1f} %")
        ax.set_xlabel("distance [m]")
        ax.set_ylabel("draws per bin")
        ax.legend(fontsize=8, loc="upper right")
        ax.set_title(title or "Distance distribution under the release scatter")
        return save(fig, path, formats)


def sobol_indices(result, path, formats=("png",), title=None):
    """Sobol first-order and total indices per input with their intervals (bars + error bars).

    result: a turbojav_core.DispersionResult or the dict of `jav_sim dispersion --json` (its
    "sobol" entry: first, total, first_conf, total_conf keyed V0, theta0, alpha0, phidot0, y0, wind).
    """
    so = _as_dict(result).get("sobol")
    if not so:
        raise ValueError("the dispersion result has no Sobol indices (run it with sobol on and some scatter)")
    names = [n for n in ("V0", "theta0", "alpha0", "phidot0", "y0", "wind") if so["active"].get(n)]
    x = np.arange(len(names))
    with plt.rc_context(_STYLE):
        fig, ax = plt.subplots(figsize=(7, 4))
        for off, key, label in ((-0.2, "first", "first order $S_i$"), (0.2, "total", "total $S_{Ti}$")):
            v = [so[key][n] for n in names]
            e = [so[key + "_conf"][n] for n in names]
            ax.bar(x + off, v, 0.4, yerr=e, capsize=3, label=label)
        ax.set_xticks(x)
        ax.set_xticklabels(names)
        ax.set_ylabel("share of the distance variance [-]")
        ax.set_ylim(min(0.0, ax.get_ylim()[0]), max(1.05, ax.get_ylim()[1]))
        ax.axhline(0, color="k", lw=0.7)
        ax.legend(fontsize=8)
        ax.set_title(title or f"Sobol indices ({100 * so.get('conf_level', 0.95):.0f} % intervals)")
        return save(fig, path, formats)
