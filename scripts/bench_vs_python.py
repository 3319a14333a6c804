#!/usr/bin/env python3
"""Raw stepping, rltui against Gymnasium, measured side by side in one sitting.

Runs `rltui bench --json`, then the Python reference `a_stepping.py` (gym.make + pre-generated
actions), then rltui again, and prints each env's rates and the ratio (rltui's mean of its two
runs over Python's median). Needs a Python with gymnasium==1.4.0 and numpy==2.4.6:

    python3 -m venv .venv-bench && .venv-bench/bin/pip install gymnasium==1.4.0 numpy==2.4.6
    python3 scripts/bench_vs_python.py --python .venv-bench/bin/python

Only the standard library is used here; the project itself never needs Python.
"""
import argparse
import json
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
TARGETS = {  # issue 2's ratios
    "CartPole-v1": 200, "MountainCar-v0": 300, "Acrobot-v1": 80, "Taxi-v4": 1000,
    "FrozenLake-v1": 1000, "FrozenLake8x8-v1": 1000, "CliffWalking-v1": 1000,
}


def rltui(binary, envs):
    args = [binary, "bench", "--json"] + [a for e in envs for a in ("--env", e)]
    return json.loads(subprocess.run(args, check=True, capture_output=True, text=True).stdout)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--python", default=sys.executable, help="a Python with gymnasium 1.4.0")
    ap.add_argument("--bench-dir", default=os.path.join(ROOT, "..", "shared", "bench", "python"))
    ap.add_argument("--rltui", default=os.path.join(ROOT, "target", "release", "rltui"))
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--envs", nargs="*", default=list(TARGETS))
    args = ap.parse_args()

    first = rltui(args.rltui, args.envs)
    py = subprocess.run(
        [args.python, "a_stepping.py", "--repeats", str(args.repeats), "--envs", *args.envs],
        cwd=args.bench_dir, check=True, capture_output=True, text=True)
    line = [l for l in py.stdout.splitlines() if l.strip().startswith("{")][-1]
    python = {k: v["make+pregen"]["steps_per_s_median"]
              for k, v in json.loads(line)["results"].items() if k in args.envs}
    second = rltui(args.rltui, args.envs)

    print(f"{'env':<18} {'python':>10} {'rltui run 1':>12} {'rltui run 2':>12} {'ratio':>8} {'target':>7}")
    ok = True
    for env in args.envs:
        mean = (first[env] + second[env]) / 2
        ratio = mean / python[env]
        target = TARGETS.get(env)
        ok &= target is None or ratio >= target
        print(f"{env:<18} {python[env]:>10.0f} {first[env]:>12.3e} {second[env]:>12.3e} "
              f"{ratio:>7.0f}x {target or '':>6}x")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
