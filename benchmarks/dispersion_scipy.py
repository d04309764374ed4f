#!/usr/bin/env python3
"""Release-scatter throughput: the engine's dispersion (turbojav_core.dispersion) against the same
scattered flights in scipy (the model of compare_scipy.py: solve_ivp DOP853 at rtol = atol = 1e-5,
its matched-accuracy setting, README Performance), in one run.

  PYTHONPATH=build/bindings:python python benchmarks/dispersion_scipy.py [--flights 100000]
      [--scipy-flights 200] [--threads 2] [--rtol 1e-9]

The engine flies --flights flights (a Saltelli design of N = flights / 7 draws of the five release
variables) on --threads threads; scipy flies --scipy-flights of the same scatter on one thread and
its time is scaled to --flights. Prints wall and CPU time, flights/s and flights/s per thread.
"""
import argparse
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from compare_scipy import Model, fly  # noqa: E402  (the scipy model, reused)

AIM = np.array([16.0, 42.45, -0.48, -0.458, 2.0])  # V0, theta0, alpha0, phidot0, y0
SD = np.array([0.5, 2.0, 3.0, 1.0, 0.05])          # the CLI's default scatter


def scipy_flight(model, r):
    V0, th, al, ph, y0 = r
    t, p = np.radians(th), np.radians(th + al)
    return fly(model, [0.0, y0, V0 * np.cos(t), V0 * np.sin(t), p, ph], "DOP853", 1e-5)[0]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--flights", type=int, default=100000)
    ap.add_argument("--scipy-flights", type=int, default=200)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--rtol", type=float, default=1e-9, help="engine rtol = atol (Dopri5)")
    a = ap.parse_args()
    import turbojav_core as tc

    n = max(16, a.flights // 7)
    sd = dict(zip(("sd_V0_mps", "sd_theta0_deg", "sd_alpha0_deg", "sd_phidot0_rad_s", "sd_y0_m"), SD))
    c0, t0 = time.process_time(), time.perf_counter()
    r = tc.dispersion(*AIM, samples=n, threads=a.threads, rtol=a.rtol, **sd)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    nf = r.n_flights
    print(f"engine dispersion (Dopri5 rtol {a.rtol:g}): {nf} flights ({n} draws, Sobol of 5 inputs), {a.threads} threads: "
          f"wall {wall:.2f} s, CPU {cpu:.2f} s, {nf / wall:.0f} flights/s, {nf / cpu:.0f} flights/s per thread "
          f"(CPU), {1e6 * cpu / nf:.1f} us CPU per flight")
    model = Model(0.9)
    X = AIM + np.random.default_rng(1).standard_normal((a.scipy_flights, 5)) * SD
    c0 = time.process_time()
    d = [scipy_flight(model, x) for x in X]
    cpu_s = time.process_time() - c0
    per = cpu_s / a.scipy_flights
    print(f"scipy DOP853 1e-5: {a.scipy_flights} flights in {cpu_s:.2f} s CPU, {1e3 * per:.2f} ms per flight, "
          f"{1 / per:.0f} flights/s per thread; {nf} flights would take {per * nf:.0f} s on one thread "
          f"({per * nf / a.threads:.0f} s on {a.threads}); engine speed-up per thread {per * nf / cpu:.0f}x")
    print(f"scipy median distance {np.median(d):.2f} m, engine p50 {r.to_dict()['distance_m']['p50']:.2f} m")


if __name__ == "__main__":
    main()
