#!/usr/bin/env python3
"""How visible the javelin is in each frame a tracker found or missed (rendered clips with truth).

For every frame with the whole javelin in view (truth in_view == 1): the colour distance of the
frame to the clip's background (the per-pixel median of every 2nd frame: the javelin moves
about a length per frame, so it covers a pixel in few of them) at 25
points along the true axis (5-95 % of the way from tail to tip: the truth's CoM and attitude,
the javelin's 0.376 m from tip to CoM, through the calibration's plane homography; a lens
model in the calibration is ignored), averaged and divided by the frame's noise, the upper-tail
scale (q97.5 - median) / 1.96 of the distance image (jav_track's tail_scale(): the MAD of H.264
footage sees only the unchanged blocks). Prints, per clip, the median and 10-90 % range of that
ratio over the frames found and over those missed. A ratio near 1 means the javelin is not in
the image: "not found" is then the right answer. Needs numpy and OpenCV's Python package
(pip install numpy opencv-python-headless).

  python3 benchmarks/contrast_along_truth.py --tag _new /tmp/ho101/alt_field_evening_101 ...
(each argument the stem of a clip: STEM.mp4, STEM.truth.csv, STEM.calib.json, STEM<tag>.track.csv)
"""
import argparse
import csv
import json
import sys

import numpy as np

try:
    import cv2
except ImportError:
    sys.exit("contrast_along_truth.py needs OpenCV's Python package: "
             "pip install opencv-python-headless")

L_M, COM_FROM_TIP_M = 0.696, 0.376


def rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(line for line in f if not line.startswith("#")))


def homography(calib_path):
    c = json.load(open(calib_path))
    pix = np.array([p["pixel"] for p in c["points"]], float)
    wld = np.array([p["world"] for p in c["points"]], float)
    H, _ = cv2.findHomography(wld, pix)
    return H


def frames(video):
    cap = cv2.VideoCapture(video)
    out = []
    while True:
        ok, f = cap.read()
        if not ok:
            break
        out.append(f.astype(np.float32))
    if not out:
        sys.exit(f"{video}: no frames read")
    return np.array(out)


def contrast(img, bg, H, x, y, phi):
    def to_px(wx, wy):
        v = H @ np.array([wx, wy, 1.0])
        return v[:2] / v[2]
    c, s = np.cos(phi), np.sin(phi)
    tip = to_px(x + COM_FROM_TIP_M * c, y + COM_FROM_TIP_M * s)
    tail = to_px(x - (L_M - COM_FROM_TIP_M) * c, y - (L_M - COM_FROM_TIP_M) * s)
    D = np.linalg.norm(img - bg, axis=2)
    sample = D[::3, ::3].ravel()
    noise = (np.quantile(sample, 0.975) - np.median(sample)) / 1.96
    vals = []
    for t in np.linspace(0.05, 0.95, 25):
        u, v = tail + (tip - tail) * t
        if 0 <= round(v) < D.shape[0] and 0 <= round(u) < D.shape[1]:
            vals.append(D[int(round(v)), int(round(u))])
    return np.mean(vals) / max(noise, 1e-6) if vals else float("nan")


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("stems", nargs="+", help="clip stems (STEM.mp4, STEM.truth.csv, ...)")
    ap.add_argument("--tag", default="", help="the track's tag: STEM<tag>.track.csv")
    args = ap.parse_args()
    for stem in args.stems:
        truth = {int(r["frame"]): r for r in rows(stem + ".truth.csv")}
        found = {int(r["frame"]) for r in rows(stem + args.tag + ".track.csv")}
        H = homography(stem + ".calib.json")
        imgs = frames(stem + ".mp4")
        bg = np.median(imgs[::2], axis=0)
        got = {True: [], False: []}
        for k, r in sorted(truth.items()):
            if float(r["in_view"]) < 1 or k >= len(imgs):
                continue
            got[k in found].append(contrast(imgs[k], bg, H, float(r["x_m"]), float(r["y_m"]),
                                            np.radians(float(r["phi_deg"]))))
        for f in (True, False):
            a = np.array([v for v in got[f] if np.isfinite(v)])
            what = "found " if f else "missed"
            if len(a):
                print(f"{stem}: {what} {len(a):4d} frames, contrast / noise median "
                      f"{np.median(a):.2f} (10-90 %: {np.quantile(a, 0.1):.2f}-"
                      f"{np.quantile(a, 0.9):.2f})")
            else:
                print(f"{stem}: {what}    0 frames")


if __name__ == "__main__":
    main()
