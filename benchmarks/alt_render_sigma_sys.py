#!/usr/bin/env python3
"""Pooled z = error / sigma of tracked clips for other floors of the sigmas' systematic parts.

jav_track's sigmas add a random part (the frame's scatter about its neighbours) and a systematic
part in quadrature. The systematic part is max(F, S_frame) [px at the frame's image scale]: F the
floor (along 0.15, across 0.05, attitude over the length 0.2), S_frame the frame's own measured
part (README, "Per-frame uncertainty"). A frame's sigma for another floor F' is therefore
sqrt(sigma^2 - (max(F, S) m)^2 + (max(F', S) m)^2), m the metres (or radians) per pixel of the
javelin at that pose (from the calibration's homography; a lens is ignored, partial and flagged
frames keep their extra terms). S comes from STEM<tag>.debug.txt (jav_track's stderr with
TURBOJAV_TRACK_DEBUG=1: the "sys A C P px" of its "meas" lines) when that file exists; without it
every frame is taken at its floor (S = 0), which is right for most jav_render frames but not for
alt_render's. This is how the attitude's floor was set. Needs numpy.

  python3 benchmarks/alt_render_sigma_sys.py --tag "" /tmp/looks/release_clean_47 ...
(each argument the stem of a clip: STEM.calib.json, STEM.truth.csv, STEM<tag>.track.csv and,
optional, STEM<tag>.debug.txt)
"""
import argparse
import csv
import json
import math
import os

import numpy as np

L, HALF = 0.696, 0.348
CURRENT = {"along": 0.15, "cross": 0.05, "phi": 0.2}


def rows(path):
    with open(path) as f:
        return list(csv.DictReader(line for line in f if not line.startswith("#")))


def homography(cal):
    a = []
    for p in cal["points"]:
        u, v = p["pixel"]
        x, y = p["world"]
        a.append([x, y, 1, 0, 0, 0, -u * x, -u * y, -u])
        a.append([0, 0, 0, x, y, 1, -v * x, -v * y, -v])
    return np.linalg.svd(np.array(a))[2][-1].reshape(3, 3)


def frames(stem, tag):
    h = homography(json.load(open(stem + ".calib.json")))

    def pix(x, y):
        q = h @ [x, y, 1]
        return np.array([q[0] / q[2], q[1] / q[2]])

    truth = {int(r["frame"]): r for r in rows(stem + ".truth.csv")}
    measured = {}  # frame -> {"along": S, "cross": S, "phi": S} [px]
    if os.path.exists(stem + tag + ".debug.txt"):
        for line in open(stem + tag + ".debug.txt"):
            t = line.split()
            if t[:1] == ["meas"] and "sys" in t:
                k = t.index("sys")
                vals = [float(v) for v in t[k + 1:k + 4]]
                measured[int(t[1])] = {q: (v if math.isfinite(v) else 0.0)
                                       for q, v in zip(("along", "cross", "phi"), vals)}
    out = []
    for g in rows(stem + tag + ".track.csv"):
        f = int(g["frame"])
        if f not in truth or float(truth[f]["in_view"]) < 1:
            continue
        t = truth[f]
        p = math.radians(float(g["phi_deg"]))
        x, y = float(g["x_m"]), float(g["y_m"])
        lpx = np.linalg.norm(pix(x + HALF * math.cos(p), y + HALF * math.sin(p)) -
                             pix(x - HALF * math.cos(p), y - HALF * math.sin(p)))
        ex, ey = x - float(t["x_m"]), y - float(t["y_m"])
        err = {"along": ex * math.cos(p) + ey * math.sin(p), "cross": -ex * math.sin(p) + ey * math.cos(p),
               "phi": math.remainder(p - math.radians(float(t["phi_deg"])), 2 * math.pi)}
        sig = {"along": float(g["sigma_along_m"]), "cross": float(g["sigma_cross_m"]),
               "phi": math.radians(float(g["sigma_phi_deg"]))}
        scale = {"along": L / lpx, "cross": L / lpx, "phi": 1 / lpx}
        out.append((err, sig, scale, measured.get(f, {"along": 0.0, "cross": 0.0, "phi": 0.0})))
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--tag", default="")
    ap.add_argument("--values", default="0.05,0.1,0.15,0.2,0.25,0.3,0.4,0.5")
    ap.add_argument("stems", nargs="+")
    a = ap.parse_args()
    data = [fr for st in a.stems for fr in frames(st, a.tag)]
    for k in ("along", "cross", "phi"):
        for s in (float(v) for v in a.values.split(",")):
            z = [e[k] / math.sqrt(max(sg[k] ** 2 - (max(CURRENT[k], ms[k]) * sc[k]) ** 2, 0) +
                                  (max(s, ms[k]) * sc[k]) ** 2)
                 for e, sg, sc, ms in data]
            print(f"{k} floor {s:.2f} px: pooled z {math.sqrt(sum(v * v for v in z) / len(z)):.3f} ({len(z)} frames)")


if __name__ == "__main__":
    main()
