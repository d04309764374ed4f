#!/usr/bin/env python3
"""The Fig. 3 flight as a Python user would write it, timed against the engine in one run.

The same equations as include/turbojav/dynamics.hpp (eqs. 2-6: drag, lift, moment from the
bundled aero table with its Reynolds slopes, quadratic pitch damping k = 0.9, ideal-gas air at
20 C and 101325 Pa with Sutherland viscosity), the same table as AeroTable (scipy CubicSpline
bc_type='natural' through the mirrored rows, a row at alpha = 0 used once with its odd
coefficients set to 0, c(a, Re) = c(a) + dc/dlnRe(a) ln(Re / Re_ref), the cross-flow
continuation beyond the last row), integrated by scipy.integrate.solve_ivp (DOP853, LSODA) with
a terminal landing event (y = 0, direction -1) and an apex event (vy = 0).

For each integrator and rtol (= atol) it reports the median wall time over repeats and the
distance error against the engine's CVODE rtol = atol = 1e-12 reference; "matched accuracy"
takes for each integrator the loosest rtol of the ladder from which on every tighter rtol has
|error| <= 1e-5 m, and the ratio
is the scipy time over the engine's time at its own matched rtol.

  python benchmarks/compare_scipy.py --engine-json FILE [--out FILE] [--repeats N]

FILE is the output of turbojav_bench_table (benchmarks/run.sh runs both).
"""
import argparse
import csv
import json
import math
import os
import statistics
import sys
import time

import numpy as np
from scipy.integrate import solve_ivp
from scipy.interpolate import CubicSpline

HERE = os.path.dirname(os.path.abspath(__file__))
DATA = os.path.join(HERE, "..", "data")
MATCH_TOL_M = 1e-5  # distance accuracy of the comparison (the goal)
LADDER = [1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11]


def read_table(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    a = np.array([float(r["alpha_deg"]) for r in rows])
    col = lambda k: np.array([float(r[k]) for r in rows])
    cd, cl, cm = col("Cd"), col("Cl"), col("Cm")
    has_re = "dCd_dlnRe" in rows[0]
    if has_re:
        dcd, dcl, dcm = col("dCd_dlnRe"), col("dCl_dlnRe"), col("dCm_dlnRe")
        re_ref = float(rows[0]["Re_ref"])
    else:
        dcd = dcl = dcm = np.zeros_like(a)
        re_ref = 1.0
    vals = np.column_stack([cd, cl, cm, dcd, dcl, dcm])
    odd = np.array([1.0, -1.0, -1.0, 1.0, -1.0, -1.0])
    has_zero = a[0] == 0.0
    start = 1 if has_zero else 0
    xs = list(-np.radians(a[start:][::-1]))
    ys = [vals[j] * odd for j in range(len(a) - 1, start - 1, -1)]
    if has_zero:
        r0 = vals[0].copy()
        r0[[1, 2, 4, 5]] = 0.0
        xs.append(0.0)
        ys.append(r0)
    xs += list(np.radians(a[start:]))
    ys += [vals[j] for j in range(start, len(a))]
    return CubicSpline(np.array(xs), np.array(ys), bc_type="natural"), math.radians(a[-1]), has_re, re_ref


class Model:
    def __init__(self, k=0.9):
        with open(os.path.join(DATA, "javelin.json")) as f:
            j = json.load(f)
        self.L, self.m, self.d = j["length_m"], j["mass_kg"], j["diameter_m"]
        self.S, self.I = j["area_m2"], j["inertia_kgm2"]
        self.k = k
        self.spline, self.edge, self.has_re, self.re_ref = read_table(os.path.join(DATA, "aero_coefficients.csv"))
        T = 20.0 + 273.15
        self.rho = 101325.0 / (287.05 * T)
        self.mu = 1.716e-5 * (T / 273.15) ** 1.5 * (273.15 + 110.4) / (T + 110.4)
        self.g = 9.80665

    def coeffs(self, a, re):
        def at(x):
            v = self.spline(x)
            cd, cl, cm = v[0], v[1], v[2]
            if self.has_re and re > 0.0:
                lr = math.log(re / self.re_ref)
                cd, cl, cm = cd + v[3] * lr, cl + v[4] * lr, cm + v[5] * lr
            return cd, cl, cm

        aa = abs(a)
        if aa <= self.edge:
            return at(a)
        s = -1.0 if a < 0 else 1.0
        cd_e, cl_e, cm_e = at(self.edge)
        se, ce = math.sin(self.edge), math.cos(self.edge)
        cn_e, ca_e = cl_e * ce + cd_e * se, cd_e * ce - cl_e * se
        sa, ca = math.sin(aa), math.cos(aa)
        cn = cn_e * sa * sa / (se * se)
        cax = ca_e * ca / ce
        cm = cm_e * cn / cn_e if cn_e != 0.0 else cm_e
        return cn * sa + cax * ca, s * (cn * ca - cax * sa), s * cm

    def rhs(self, t, y):
        x, h, vx, vy, phi, w = y
        V = math.hypot(vx, vy)
        theta = math.atan2(vy, vx)
        alpha = math.remainder(phi - theta, 2.0 * math.pi)
        if alpha <= -math.pi:
            alpha += 2.0 * math.pi
        q = 0.5 * self.rho * V * V
        re = self.rho * V * self.L / self.mu
        cd, cl, cm = self.coeffs(alpha, re)
        D, Lf = q * self.S * cd, q * self.S * cl
        st, ct = math.sin(theta), math.cos(theta)
        M = q * self.S * self.L * cm - 0.5 * self.k * self.rho * self.L ** 3 * (self.d * self.L) * w * abs(w)
        return [vx, vy, (-Lf * st - D * ct) / self.m, (Lf * ct - D * st) / self.m - self.g, w, M / self.I]


def landing(t, y):
    return y[1]


landing.terminal = True
landing.direction = -1


def apex(t, y):
    return y[3]


apex.direction = -1


def fly(model, y0, method, tol):
    sol = solve_ivp(model.rhs, (0.0, 60.0), y0, method=method, rtol=tol, atol=tol, events=[landing, apex])
    if sol.status != 1 or len(sol.t_events[0]) == 0:
        raise RuntimeError(f"{method} rtol {tol}: no landing ({sol.message})")
    return float(sol.y_events[0][0][0]), int(sol.nfev)


def timed(fn, repeats, budget_s=3.0):
    v = []
    t_start = time.perf_counter()
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        v.append(time.perf_counter() - t0)
        if time.perf_counter() - t_start > budget_s and len(v) >= 3:
            break
    return statistics.median(v), min(v), len(v)


def matched(rows):
    """Loosest rtol whose error and that of every tighter rtol of the ladder are <= MATCH_TOL_M."""
    best = None
    for r in sorted(rows, key=lambda r: r["rtol"]):
        if abs(r["distance_error_m"]) > MATCH_TOL_M:
            break
        best = r
    return best


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--engine-json", required=True, help="output of turbojav_bench_table")
    ap.add_argument("--out", help="write the comparison as JSON here")
    ap.add_argument("--repeats", type=int, default=7)
    a = ap.parse_args()
    with open(a.engine_json) as f:
        eng = json.load(f)
    d_ref = eng["reference"]["distance_m"]
    r = eng["release"]
    th, ph = math.radians(r["theta0_deg"]), math.radians(r["theta0_deg"] + r["alpha0_deg"])
    y0 = [0.0, r["y0_m"], r["V0_mps"] * math.cos(th), r["V0_mps"] * math.sin(th), ph, r["phidot0_rad_s"]]
    model = Model(r["k"])

    # Same equations: scipy at its tightest against the engine's reference.
    d_tight, _ = fly(model, y0, "DOP853", 1e-13)
    out = {"engine_reference_m": d_ref, "scipy_dop853_1e-13_m": d_tight, "equations_diff_m": d_tight - d_ref,
           "scipy": []}
    for method in ("DOP853", "LSODA"):
        for tol in LADDER:
            d, nfev = fly(model, y0, method, tol)
            med, mn, n = timed(lambda: fly(model, y0, method, tol), a.repeats)
            out["scipy"].append({"method": method, "rtol": tol, "median_s": med, "min_s": mn, "repeats": n,
                                 "n_rhs": nfev, "distance_error_m": d - d_ref})
            print(f"  scipy {method} rtol {tol:g}: {med * 1e3:.2f} ms, {nfev} RHS, error {d - d_ref:+.2e} m",
                  file=sys.stderr)

    eng_rows = {}
    for row in eng["trajectory"]:
        eng_rows.setdefault(row["method"], []).append(row)
    out["matched"] = {}
    for name, rows in list(eng_rows.items()) + [(m, [x for x in out["scipy"] if x["method"] == m])
                                                for m in ("DOP853", "LSODA")]:
        mr = matched(rows)
        out["matched"][name] = mr
    eng_best = {k: out["matched"][k] for k in eng_rows}
    print(f"\nSame equations: scipy DOP853 rtol 1e-13 lands {d_tight - d_ref:+.1e} m from the engine's 1e-12 "
          f"reference ({d_ref:.9f} m).\n")
    print(f"Matched accuracy (loosest rtol of {', '.join(f'{t:g}' for t in LADDER)} at and below which every "
          f"|distance error| <= {MATCH_TOL_M:g} m), median of repeats:\n")
    print("| integrator | rtol = atol | median time | RHS evals | distance error | scipy / cvode_adams | scipy / dopri5 |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for name in list(eng_rows) + ["DOP853", "LSODA"]:
        mr = out["matched"][name]
        if mr is None:
            print(f"| {name} | none reached {MATCH_TOL_M:g} m | | | | | |")
            continue
        label = name if name in eng_rows else f"scipy {name}"
        ratios = ""
        for e in ("cvode_adams", "dopri5"):
            eb = eng_best.get(e)
            ratios += f" {mr['median_s'] / eb['median_s']:.0f}x |" if (name not in eng_rows and eb) else " |"
        print(f"| {label} | {mr['rtol']:g} | {mr['median_s'] * 1e3:.3f} ms | {mr['n_rhs']} | "
              f"{mr['distance_error_m']:+.1e} m |{ratios}")
    if a.out:
        with open(a.out, "w") as f:
            json.dump(out, f, indent=1)


if __name__ == "__main__":
    main()
