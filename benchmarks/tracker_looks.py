#!/usr/bin/env python3
"""Accuracy of jav_track on rendered looks (the README's tracker table).

For each (camera, look, seed): jav_render a clip, jav_track it, compare with the truth CSV over
the frames with the whole javelin in view (truth in_view == 1): coverage (found / in view), the
centre-of-mass error (median, p95), its mean along the body axis (+ = toward the tip), the
attitude error (median, p95) and the sigma calibration (rms of error / sigma along, across,
attitude). Prints one Markdown row per clip and a pooled z line.

  python3 benchmarks/tracker_looks.py --bin build/apps --out /tmp/looks \
      --clips release:dusk:9 field:bright+bayer:9 ...
A clip is camera:look:seed[:frames] or sample:release / sample:field (the bundled footage); the field camera is the preset (1920 x 1080, whole flight)
unless --small-field (480 x 300, 30 frames, the tests' field clip) is given.

alt:camera:scene:seed renders with the second, independent renderer (benchmarks/alt_render.cpp,
its own javelin, scenes, optics, sensor, codec and trajectory; scenes overcast, bluesky, evening,
backlit, woods, crowd, modifier lens), built first if --build-alt is given:
  python3 benchmarks/tracker_looks.py --build-alt --clips alt:release:woods:61 alt:field:evening+lens:61
"""
import argparse
import csv
import math
import os
import resource
import subprocess
import sys
import time


def read_rows(path):
    with open(path) as f:
        return [r for r in csv.DictReader(line for line in f if not line.startswith("#"))]


def quantile(v, q):
    v = sorted(v)
    if not v:
        return float("nan")
    k = q * (len(v) - 1)
    i = int(k)
    j = min(i + 1, len(v) - 1)
    return v[i] + (v[j] - v[i]) * (k - i)


def rms(v):
    return math.sqrt(sum(x * x for x in v) / len(v)) if v else float("nan")


def run_clip(args, cam, look, seed, frames, alt=False):
    name = f"{'alt_' if alt else ''}{cam}_{look.replace('+', '_')}_{seed}"
    video = os.path.join(args.out, name + ".mp4")
    truth_csv = os.path.join(args.out, name + ".truth.csv")
    if alt:
        cmd = [args.alt_bin, video, "--camera", cam, "--scene", look, "--seed", str(seed)]
    elif cam == "sample":  # the bundled footage: sample:release or sample:field
        name = f"sample_{look}"
        video = os.path.join(args.data, "footage", name + ".mp4")
        truth_csv = os.path.join(args.data, "footage", name + ".truth.csv")
    else:
        cmd = [os.path.join(args.bin, "jav_render", "jav_render"), video, "--camera", cam, "--look", look,
               "--seed", str(seed)]
    if frames:
        cmd += ["--frames", str(frames)]
    if cam != "sample" and not (args.reuse and os.path.exists(video)):
        subprocess.run(cmd, check=True, stderr=subprocess.DEVNULL)
    track = os.path.join(args.out, name + args.tag + ".track.csv")
    t0 = time.time()
    ru0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    rc = subprocess.run([os.path.join(args.bin, "jav_track", "jav_track"), video, "--out", track]
                        + args.track_args.split(), stderr=subprocess.DEVNULL).returncode
    wall = time.time() - t0
    ru1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (ru1.ru_utime + ru1.ru_stime) - (ru0.ru_utime + ru0.ru_stime)
    truth = {int(r["frame"]): r for r in read_rows(truth_csv)}
    got = {int(r["frame"]): r for r in read_rows(track)} if rc in (0, 3) else {}
    in_view = [f for f, r in truth.items() if float(r["in_view"]) >= 1.0]
    com, along, phi, za, zc, zp = [], [], [], [], [], []
    for f in in_view:
        if f not in got:
            continue
        g, t = got[f], truth[f]
        ex, ey = float(g["x_m"]) - float(t["x_m"]), float(g["y_m"]) - float(t["y_m"])
        p = math.radians(float(g["phi_deg"]))
        a, c = ex * math.cos(p) + ey * math.sin(p), -ex * math.sin(p) + ey * math.cos(p)
        dphi = math.remainder(p - math.radians(float(t["phi_deg"])), 2 * math.pi)
        com.append(1000 * math.hypot(ex, ey))
        along.append(1000 * a)
        phi.append(abs(math.degrees(dphi)))
        za.append(a / float(g["sigma_along_m"]))
        zc.append(c / float(g["sigma_cross_m"]))
        zp.append(dphi / math.radians(float(g["sigma_phi_deg"])))
    n = len(truth)
    return {"name": f"{'alt ' if alt else ''}{cam} {look} seed {seed}", "found": len(com), "in_view": len(in_view),
            "com_med": quantile(com, 0.5), "com_p95": quantile(com, 0.95),
            "along_mean": sum(along) / len(along) if along else float("nan"),
            "phi_med": quantile(phi, 0.5), "phi_p95": quantile(phi, 0.95),
            "za": za, "zc": zc, "zp": zp, "fps": n / wall, "cpu_fps": n / max(cpu, 1e-9)}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bin", default="build/apps", help="folder with jav_render/ and jav_track/")
    ap.add_argument("--out", default="/tmp/turbojav_looks", help="scratch folder for the clips")
    ap.add_argument("--clips", nargs="+", required=True, help="camera:look:seed[:frames]")
    ap.add_argument("--reuse", action="store_true", help="keep clips already rendered in --out")
    ap.add_argument("--track-args", default="", help="extra jav_track arguments, e.g. --flank-ends")
    ap.add_argument("--data", default="data", help="the data folder (for sample:release, sample:field)")
    ap.add_argument("--tag", default="", help="suffix of the track CSV names (keeps runs apart)")
    ap.add_argument("--alt-bin", default="build/benchmarks/alt_render", help="the second renderer")
    ap.add_argument("--build-alt", action="store_true", help="cmake --build build --target alt_render first")
    args = ap.parse_args()
    if args.build_alt:
        subprocess.run(["cmake", "--build", os.path.dirname(os.path.dirname(args.alt_bin)) or ".",
                        "--target", "alt_render"], check=True)
    os.makedirs(args.out, exist_ok=True)
    print("| footage | found / in view | CoM median mm | CoM p95 mm | along mean mm | phi median deg "
          "| phi p95 deg | z rms along / cross / phi | frames/s wall / CPU |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    za, zc, zp = [], [], []
    for spec in args.clips:
        parts = spec.split(":")
        alt = parts[0] == "alt"
        if alt:
            parts = parts[1:]
        cam, look = parts[0], parts[1]
        seed = int(parts[2]) if len(parts) > 2 else 0
        frames = int(parts[3]) if len(parts) > 3 else 0
        r = run_clip(args, cam, look, seed, frames, alt)
        za += r["za"]
        zc += r["zc"]
        zp += r["zp"]
        print(f"| {r['name']} | {r['found']}/{r['in_view']} | {r['com_med']:.2f} | {r['com_p95']:.2f} | "
              f"{r['along_mean']:+.2f} | {r['phi_med']:.3f} | {r['phi_p95']:.3f} | "
              f"{rms(r['za']):.2f} / {rms(r['zc']):.2f} / {rms(r['zp']):.2f} | {r['fps']:.1f} / {r['cpu_fps']:.1f} |", flush=True)
    print(f"pooled over {len(za)} frames: rms z along {rms(za):.2f}, cross {rms(zc):.2f}, phi {rms(zp):.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
