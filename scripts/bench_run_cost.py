#!/usr/bin/env python3
"""What `rltui run` costs a Python loop: report 001's Taxi tutorial loop (10,000 episodes) on
its own, under `rltui run --headless`, and under `rltui run` with the screen (in a tmux of
120x40, at max pace, the Gymnasium wrapper reporting every step and the screen asking for 20
frames a second and a table twice a second), alternated run by run in one sitting. The loop
alone is the tutorial's, without the wrapper (`--plain`). Each run's figure is the loop's own training time, which it prints ("trained N episodes in X s"), so
Python's start-up is not counted against either side. Prints each run, then the medians, their
spread and the speed ratios (without rltui / with it).

    python3 scripts/bench_run_cost.py --python target/py-heavy/venv/bin/python --rounds 5
"""
import argparse
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCRIPT = os.path.join(ROOT, "examples", "python", "taxi_q.py")
TRAINED = re.compile(r"trained (\d+) episodes in ([0-9.]+) s")


def loop_time(text):
    m = TRAINED.search(text)
    if not m:
        sys.exit("no training time in the loop's output:\n" + text[-2000:])
    return float(m.group(2))


def plain(python, episodes, env, extra=()):
    out = subprocess.run([python, SCRIPT, "--episodes", str(episodes), *extra], env=env,
                         capture_output=True, text=True, check=True)
    return loop_time(out.stderr)


def headless(rltui, python, episodes, env, folder):
    run = os.path.join(folder, "headless-%d" % time.monotonic_ns())
    subprocess.run([rltui, "run", "--headless", "--out", run, "--", python, SCRIPT,
                    "--episodes", str(episodes)], env=env, capture_output=True, check=True)
    return loop_time(open(os.path.join(run, "program.log")).read())


def screen(rltui, python, episodes, env, folder):
    run = os.path.join(folder, "screen-%d" % time.monotonic_ns())
    sock = "rltui-bench-%d" % os.getpid()
    cmd = "%s run --out %s -- %s %s --episodes %d" % (rltui, run, python, SCRIPT, episodes)
    subprocess.run(["tmux", "-L", sock, "new-session", "-d", "-s", "bench", "-x", "120", "-y", "40",
                    "env PYTHONPATH=%s %s" % (env.get("PYTHONPATH", ""), cmd)], check=True)
    # The screen stays once the program has ended; q leaves it.
    summary = os.path.join(run, "summary.json")
    start = time.monotonic()
    while not os.path.exists(summary):
        if time.monotonic() - start > 600:
            sys.exit("the screen run did not finish")
        time.sleep(0.05)
    subprocess.run(["tmux", "-L", sock, "send-keys", "-t", "bench", "q"], check=True)
    # The session ends with rltui.
    while subprocess.run(["tmux", "-L", sock, "has-session", "-t", "bench"],
                         capture_output=True).returncode == 0:
        if time.monotonic() - start > 600:
            sys.exit("the screen did not leave on q")
        time.sleep(0.05)
    return loop_time(open(os.path.join(run, "program.log")).read())


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--python", default=sys.executable, help="a Python with gymnasium and numpy")
    ap.add_argument("--rltui", default=os.path.join(ROOT, "target", "release", "rltui"))
    ap.add_argument("--episodes", type=int, default=10_000)
    ap.add_argument("--rounds", type=int, default=5)
    args = ap.parse_args()
    env = dict(os.environ, PYTHONPATH=os.path.join(ROOT, "python"))
    env.pop("RLTUI_SOCKET", None)
    folder = tempfile.mkdtemp(prefix="rltui-bench-run-")
    # The tutorial's loop alone (--plain: no wrapper, no monitor), then the same script with
    # rltui's lines in it but no rltui around it (the monitor does nothing), then under rltui.
    contenders = [("without rltui", lambda: plain(args.python, args.episodes, env, ["--plain"]))]
    contenders.append(("its rltui lines, no rltui", lambda: plain(args.python, args.episodes, env)))
    contenders.append(("rltui run --headless",
                       lambda: headless(args.rltui, args.python, args.episodes, env, folder)))
    if shutil.which("tmux"):
        contenders.append(("rltui run (screen, max pace)",
                           lambda: screen(args.rltui, args.python, args.episodes, env, folder)))
    times = {name: [] for name, _ in contenders}
    for r in range(args.rounds):
        # The order turns each round, so neither side always runs on a warmer machine.
        order = contenders[r % len(contenders):] + contenders[:r % len(contenders)]
        for name, run in order:
            began = time.monotonic()
            t = run()
            times[name].append(t)
            print("round %d  %-30s %.3f s  (the whole command %.1f s)"
                  % (r + 1, name, t, time.monotonic() - began), flush=True)
    base = statistics.median(times["without rltui"])
    print("\n%d episodes of the Taxi tutorial loop, %d rounds, medians (min-max):" % (args.episodes, args.rounds))
    for name, ts in times.items():
        med = statistics.median(ts)
        print("  %-30s %.3f s (%.3f-%.3f)  speed %.3f of the loop alone" % (name, med, min(ts), max(ts), base / med))
    shutil.rmtree(folder, ignore_errors=True)


if __name__ == "__main__":
    main()
