"""Slow check (CTest `python_pip_install`, label slow): `pip install .` builds the module with
scikit-build-core and installs it with the turbojav package and the bundled data; the installed
copy imports from a foreign folder with TURBOJAV_DATA_DIR unset and reproduces the CLI.

usage: python pip_install_check.py SOURCE_DIR JAV_SIM
Uses the running interpreter's scikit-build-core and pybind11 (--no-build-isolation: no download).
"""
import json
import os
import subprocess
import sys
import tempfile


def main(src, jav_sim):
    with tempfile.TemporaryDirectory() as tmp:
        target = os.path.join(tmp, "site")
        env = dict(os.environ, CMAKE_BUILD_PARALLEL_LEVEL=os.environ.get("CMAKE_BUILD_PARALLEL_LEVEL", "2"))
        subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-build-isolation", "--no-deps",
                        "--target", target, "--config-settings=build-dir=" + os.path.join(tmp, "build"), src],
                       check=True, env=env)
        env = {k: v for k, v in os.environ.items() if k not in ("TURBOJAV_DATA_DIR", "PYTHONPATH")}
        env["PYTHONPATH"] = target
        code = ("import json, turbojav, turbojav_core as tc, os\n"
                "r = tc.simulate(14.4, 37.2, 13.8, -5.35, 2.21)\n"
                "print(json.dumps({'d': r.distance_m, 'data': tc.default_data_dir(),"
                " 'pkg': turbojav.__file__, 'mod': tc.__file__}))\n")
        out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True,
                             env=env, cwd=tmp).stdout
        got = json.loads(out)
        cli = json.loads(subprocess.run([jav_sim, "simulate", "--json"], check=True, capture_output=True,
                                        text=True).stdout)
        assert got["mod"].startswith(target) and got["pkg"].startswith(target), got
        assert got["data"] == os.path.join(target, "turbojav", "data"), got
        assert abs(got["d"] - cli["distance_m"]) < 1e-9, (got, cli["distance_m"])
        for f in ("aero_coefficients.csv", "javelin.json", "campaign/throws.csv"):
            assert os.path.isfile(os.path.join(got["data"], f)), f
        assert os.path.isfile(os.path.join(target, "turbojav_core.pyi"))
        print(f"pip install check: 1 passed, 0 failed (distance {got['d']:.6f} m, data {got['data']})")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
