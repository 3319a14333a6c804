#!/usr/bin/env python3
"""Raw stepping, rltui against Gymnasium, measured side by side in one sitting.

Runs `rltui bench --json`, then the Python reference `a_stepping.py` (gym.make + pre-generated
actions), then rltui again, and prints each env's rates and the ratio (rltui's mean of its two
runs over Python's median). With --train: `rltui bench --train` against the Python training
loops (plain and numba), shortened with --episodes where they would take minutes, and the
numba loop also at 20,000 and 50,000 episodes beside rltui at the same budgets. Needs a Python
with gymnasium==1.4.0 and numpy==2.4.6 (and numba for --train):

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


# Training workloads: label, `rltui bench --train` arguments (a preset and its budget),
# Python script and arguments, Python figure's key, target, and rltui's figure to set beside
# it. The plain loops time training alone; the numba loop times its training and 200
# test episodes together, so it meets rltui's rate over training and evaluation together (the
# preset's same 200 test episodes). The numba loop runs at the preset's 2000 episodes (about
# 20 ms, where the machine's moods weigh as much as the code), at 20,000 and at rltui's long
# budget of 50,000 (about a second).
TRAIN = [
    ("plain", ["--preset", "cartpole_q", "--budget", "own"],
     ["b_cartpole_tabular.py", "--algo", "qlearning", "--variant", "natural", "--episodes",
      "300"], "train_steps_per_s", 300, "train_steps_per_s_median"),
    ("numba 2000 ep", ["--preset", "cartpole_q", "--budget", "own"], ["b_cartpole_numba.py"],
     "total_steps_per_s", 1.2, "with_eval_steps_per_s_median"),
    ("numba 20000 ep",
     ["--preset", "cartpole_q", "--budget", "long", "--long-episodes", "20000"],
     ["b_cartpole_numba.py", "--episodes", "20000", "--repeats", "5"],
     "total_steps_per_s", 1.2, "with_eval_steps_per_s_median"),
    ("numba 50000 ep", ["--preset", "cartpole_q", "--budget", "long"],
     ["b_cartpole_numba.py", "--episodes", "50000", "--repeats", "3"],
     "total_steps_per_s", 1.2, "with_eval_steps_per_s_median"),
    ("plain", ["--preset", "mountaincar_q", "--budget", "own"],
     ["c_mountaincar_tabular.py", "--algo", "qlearning", "--episodes", "300",
      "--test-episodes", "10"], "train_steps_per_s", 300, "train_steps_per_s_median"),
    ("plain", ["--preset", "taxi_q", "--budget", "own"],
     ["e_taxi_tutorial.py", "--episodes", "3000"],
     "train_steps_per_s", 300, "train_steps_per_s_median"),
]


def python_json(args, python, cwd):
    out = subprocess.run([python, *args], cwd=cwd, check=True, capture_output=True, text=True)
    return json.loads([l for l in out.stdout.splitlines() if l.strip().startswith("{")][-1])


def train_main(args):
    """Interleaves the contenders run by run: for each workload, rltui, its Python loop,
    rltui again, --rounds times. Each Python figure is set against the mean of the two rltui
    runs on either side of it (seconds apart, so a change in the machine's speed falls on
    both sides), and the median of those ratios over the rounds is printed with their
    range."""
    def ours(extra):
        out = subprocess.run(
            [args.rltui, "bench", "--train", "--json", "--repeats", str(args.repeats), *extra],
            check=True, capture_output=True, text=True).stdout
        return json.loads(out)[0]

    def median(xs):
        xs = sorted(xs)
        return xs[len(xs) // 2]

    print(f"{'preset':<14} {'python loop':<16} {'rltui ep':>8} {'python/s':>10} "
          f"{'rltui/s':>10} {'ratio':>8} {'range':>13} {'target':>7} {'/floor':>6}")
    ok = True
    for label, extra, script, py_key, target, ours_key in TRAIN:
        ratios, pys, oursv, floors = [], [], [], []
        for _ in range(args.rounds):
            before = ours(extra)
            py = python_json(script, args.python, args.bench_dir)[py_key]
            after = ours(extra)
            side = (before[ours_key] + after[ours_key]) / 2
            ratios.append(side / py)
            pys.append(py)
            oursv.append(side)
            floors += [r.get("ratio_to_floor") for r in (before, after)]
        floor = f"{median(floors):.2f}" if None not in floors else "-"
        ok &= median(ratios) >= target
        print(f"{before['preset']:<14} {label:<16} {before['episodes']:>8} {median(pys):>10.3e} "
              f"{median(oursv):>10.3e} {median(ratios):>7.2f}x "
              f"{min(ratios):>6.2f}-{max(ratios):<6.2f} {target:>6}x {floor:>6}", flush=True)
    return 0 if ok else 1


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--python", default=sys.executable, help="a Python with gymnasium 1.4.0")
    ap.add_argument("--bench-dir", default=os.path.join(ROOT, "benches", "python"))
    ap.add_argument("--rltui", default=os.path.join(ROOT, "target", "release", "rltui"))
    ap.add_argument("--repeats", type=int, default=5,
                    help="timed runs per figure (rltui's and the stepping script's)")
    ap.add_argument("--envs", nargs="*", default=list(TARGETS))
    ap.add_argument("--rounds", type=int, default=3,
                    help="with --train: rounds of rltui and the Python loops, alternating")
    ap.add_argument("--train", action="store_true",
                    help="compare headless training with the reports' Python loops instead")
    args = ap.parse_args()
    # The loops run in --bench-dir: a relative path to the interpreter is the caller's.
    if os.sep in args.python:
        args.python = os.path.abspath(args.python)
    if args.train:
        return train_main(args)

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
