"""Plain readers of a campaign folder's CSV files (see data/campaign/README.md) into numpy
arrays for the plots, and the measured angle of attack of a track for Fig. 3.

No physics lives here: the tunnel coefficients, the javelin, the air and the release conditions
come from the engine (turbojav_core: reduce_wind_tunnel, Javelin.from_json, air,
estimate_release), and without the engine the report says it is an installation error (no numpy
stand-in that could silently disagree with it).

Every function takes plain paths and returns plain numpy arrays / dicts with unit-suffixed keys.
"""
import csv
import json
from pathlib import Path

import numpy as np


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
