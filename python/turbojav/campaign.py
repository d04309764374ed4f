"""Plain readers of a campaign folder (see data/campaign/README.md) into numpy arrays, and the
few derived quantities the plots need when the engine's own routines are not at hand.

Every function takes plain paths and returns plain numpy arrays / dicts with unit-suffixed keys.
"""
import csv
import json
from pathlib import Path

import numpy as np

# Air constants of include/turbojav/units.hpp (used only when turbojav_core is not importable).
_R_AIR = 287.05
_MU0, _T0, _S = 1.716e-5, 273.15, 110.4


def read_csv_columns(path):
    """Numeric CSV with a header -> dict name -> float64 array. Raises ValueError naming file,
    line and column on a bad cell."""
    path = Path(path)
    with path.open(newline="") as f:
        rows = list(csv.reader(f))
    if not rows:
        raise ValueError(f"{path}: empty file, need a header line")
    header = [h.strip() for h in rows[0]]
    cols = {h: [] for h in header}
    for ln, row in enumerate(rows[1:], start=2):
        if not row or all(not c.strip() for c in row):
            continue
        if len(row) != len(header):
            raise ValueError(f"{path}:{ln}: {len(row)} cells, need {len(header)} ({','.join(header)})")
        for h, c in zip(header, row):
            try:
                cols[h].append(float(c))
            except ValueError:
                raise ValueError(f"{path}:{ln}: column {h} = '{c}', need a number") from None
    return {h: np.asarray(v, dtype=float) for h, v in cols.items()}


def air(temperature_C, pressure_Pa):
    """(rho [kg/m^3], mu [Pa s]) of dry air: ideal gas and Sutherland's law."""
    T = np.asarray(temperature_C, dtype=float) + 273.15
    rho = np.asarray(pressure_Pa, dtype=float) / (_R_AIR * T)
    mu = _MU0 * (T / _T0) ** 1.5 * (_T0 + _S) / (T + _S)
    return rho, mu


def read_javelin(path):
    """javelin.json -> dict (length_m, mass_kg, diameter_m, area_m2, com_from_tip_m, inertia_kgm2)."""
    j = {"length_m": 0.696, "mass_kg": 0.307, "diameter_m": 0.0372, "area_m2": 1.09e-3,
         "com_from_tip_m": 0.376, "inertia_kgm2": 1.34e-2}
    p = Path(path)
    if p.is_file():
        d = json.loads(p.read_text())
        j.update({k: float(v) for k, v in d.items() if k in j})
    return j


def tunnel_coefficients(wind_tunnel_csv, javelin):
    """Per-sample coefficients of a wind_tunnel.csv: dict with alpha_deg, U_mps, Re, cd, cl, cm,
    run (arrays). C = F / (q S), Cm = M / (q S l), q = rho U^2 / 2, Re = rho U l / mu."""
    w = read_csv_columns(wind_tunnel_csv)
    rho, mu = air(w["temperature_C"], w["pressure_Pa"])
    S, L = javelin["area_m2"], javelin["length_m"]
    q = 0.5 * rho * w["U_mps"] ** 2
    return {"run": w["run"], "alpha_deg": w["alpha_deg"], "U_mps": w["U_mps"],
            "Re": rho * w["U_mps"] * L / mu, "cd": w["drag_N"] / (q * S),
            "cl": w["lift_N"] / (q * S), "cm": w["moment_Nm"] / (q * S * L)}


def group_mean_std(keys, values):
    """Mean and sample std (ddof 1; 0 for a single sample) of values per distinct key.
    Returns (unique_keys, mean, std, count)."""
    keys = np.asarray(keys)
    uk = np.unique(keys)
    mean = np.array([values[keys == k].mean() for k in uk])
    std = np.array([values[keys == k].std(ddof=1) if (keys == k).sum() > 1 else 0.0 for k in uk])
    cnt = np.array([(keys == k).sum() for k in uk])
    return uk, mean, std, cnt


def read_track(path):
    """Track CSV t_s,x_m,y_m,phi_deg -> dict of arrays."""
    c = read_csv_columns(path)
    for k in ("t_s", "x_m", "y_m", "phi_deg"):
        if k not in c:
            raise ValueError(f"{path}: missing column {k}, need t_s,x_m,y_m,phi_deg")
    return {k: c[k] for k in ("t_s", "x_m", "y_m", "phi_deg")}


def read_campaign(folder):
    """Campaign folder -> dict: throws (list of {id, tape_m, release, flight}), air
    (temperature_C, pressure_Pa), wind_tunnel_csv (path)."""
    folder = Path(folder)
    t = read_csv_columns(folder / "throws.csv")
    cond = json.loads((folder / "field_conditions.json").read_text())
    throws = []
    for tid, dist in zip(t["throw_id"].astype(int), t["landing_distance_m"]):
        name = f"throw_{tid:02d}.csv"
        throws.append({"id": int(tid), "tape_m": float(dist),
                       "release": read_track(folder / "tracks" / "release" / name),
                       "flight": read_track(folder / "tracks" / "flight" / name)})
    return {"dir": str(folder), "throws": throws,
            "air": {"temperature_C": float(cond["temperature_C"]),
                    "pressure_Pa": float(cond["pressure_Pa"])},
            "wind_tunnel_csv": str(folder / "wind_tunnel.csv")}


def local_poly_derivative(t, v, half_window=4, degree=2):
    """First derivative of v(t) at every sample by a local least-squares polynomial over
    +-half_window samples (fewer at the ends). Units: [v]/s."""
    t = np.asarray(t, float)
    v = np.asarray(v, float)
    n = len(t)
    out = np.empty(n)
    for i in range(n):
        lo, hi = max(0, i - half_window), min(n, i + half_window + 1)
        deg = min(degree, hi - lo - 1)
        c = np.polyfit(t[lo:hi] - t[i], v[lo:hi], deg)
        out[i] = c[-2] if deg >= 1 else 0.0
    return out


def track_alpha_deg(track, half_window=4):
    """Angle of attack of a measured track [deg]: phi minus the flight-path angle of the
    locally fitted velocity, wrapped to (-180, 180]."""
    vx = local_poly_derivative(track["t_s"], track["x_m"], half_window)
    vy = local_poly_derivative(track["t_s"], track["y_m"], half_window)
    a = track["phi_deg"] - np.degrees(np.arctan2(vy, vx))
    return (a + 180.0) % 360.0 - 180.0


def release_from_track(track, g_mps2=9.80665):
    """Model-free release estimate from a release-camera track (used only when the engine's
    estimator is not available): x linear, y with gravity, phi quadratic in t, all at t = 0.
    Returns dict V0_mps, theta0_deg, alpha0_deg, phidot0_rad_s, y0_m."""
    t, x, y = track["t_s"], track["x_m"], track["y_m"]
    phi = np.radians(track["phi_deg"])
    cx = np.polyfit(t, x, 2)
    cy = np.polyfit(t, y + 0.5 * g_mps2 * t ** 2, 2)
    cp = np.polyfit(t, phi, 2)
    vx, vy = cx[1], cy[1]
    theta = np.arctan2(vy, vx)
    return {"V0_mps": float(np.hypot(vx, vy)), "theta0_deg": float(np.degrees(theta)),
            "alpha0_deg": float(np.degrees(cp[2] - theta)), "phidot0_rad_s": float(cp[1]),
            "y0_m": float(cy[2])}
