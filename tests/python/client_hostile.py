"""The rltui client against a peer that misbehaves (issue 41, item 8).

Each case runs in a process of its own: a fake rltui behind a socket path (RLTUI_SOCKET, as
a program that cannot inherit RLTUI_FD finds it), the user's loop of 2000 episodes,
and then the checks: the loop went on to its end, Monitor() and mon.episode() raised
nothing, close() raised nothing, and stderr holds exactly one line of the client's.
Prints 'N passed, M failed'; exits 1 on any failure.
"""

import json
import os
import socket
import subprocess
import sys
import tempfile
import threading
import time

WELCOME = {"t": "welcome", "protocol": 1, "paused": False, "pace": {"unit": "max"},
           "frames_per_s": 0, "planned": []}


def line(obj):
    return (obj if isinstance(obj, str) else json.dumps(obj)) + "\n"


# What the fake rltui sends after the hello, per case; None: reads nothing more, ever.
CASES = {
    "stops_reading": [line(WELCOME)],
    "welcome_is_a_list": ["[1, 2]\n"],
    "welcome_is_a_string": ['"hello"\n'],
    "planned_episode_not_whole": [line(dict(WELCOME, planned=[
        {"id": 1, "episode": 1.5, "name": "alpha", "value": 0.2}]))],
    "pace_not_an_object": [line(dict(WELCOME, pace="fast"))],
    "set_of_a_string": [line(WELCOME), line({"t": "set", "id": 1, "name": "alpha", "value": "x"})],
    "set_of_null": [line(WELCOME), line({"t": "set", "id": 1, "name": "alpha", "value": None})],
    "pace_of_1e-300": [line(WELCOME), line({"t": "pace", "pace": {"unit": "episodes", "per_s": 1e-300}})],
    "a_line_that_is_a_list": [line(WELCOME), "[1]\n"],
    "frames_not_a_number": [line(WELCOME), line({"t": "frames", "per_s": "many"})],
    "a_table_mon_table_refused": [line(WELCOME)],
    # RLTUI_FD names a socket that is not rltui's (a subprocess that inherited the variable
    # without the descriptor): left alone, neither written to nor closed.
    "an_inherited_number_that_is_not_rltuis": [],
}


def peer(listener, sends, case, seen):
    sock, _ = listener.accept()
    f = sock.makefile("rb")
    f.readline()  # the hello
    for s in sends:
        sock.sendall(s.encode())
        time.sleep(0.05)
    if case == "stops_reading":
        time.sleep(60)
        return
    for raw in f:
        seen.append(raw)


def not_rltuis():
    mine, other = socket.socketpair()
    os.environ["RLTUI_FD"] = str(other.fileno())
    os.environ["RLTUI_PID"] = "1"
    os.environ.pop("RLTUI_SOCKET", None)
    import rltui
    mon = rltui.Monitor(params={"alpha": 0.1})
    for _ in range(100):
        mon.episode(1.0, 1)
    mon.close()
    assert not mon.active
    os.fstat(other.fileno())  # still open
    mine.setblocking(False)
    try:
        got = mine.recv(100)
    except BlockingIOError:
        got = b""
    assert got == b"", "the client wrote to a socket not rltui's: %r" % got
    print("LOOP DONE, the socket untouched")


def run_case(case):
    if case == "an_inherited_number_that_is_not_rltuis":
        return not_rltuis()
    # A socket path, as a program that cannot inherit RLTUI_FD is given (and as every
    # version of the client reads).
    folder = tempfile.mkdtemp()
    path = os.path.join(folder, "rltui.sock")
    listener = socket.socket(socket.AF_UNIX)
    listener.bind(path)
    listener.listen(1)
    os.environ.pop("RLTUI_FD", None)
    os.environ["RLTUI_SOCKET"] = path
    os.environ["RLTUI_PID"] = str(os.getpid())
    seen = []
    threading.Thread(target=peer, args=(listener, CASES[case], case, seen), daemon=True).start()
    import rltui
    mon = rltui.Monitor(params={"alpha": 0.1}, metrics=["m" * 30])
    if case == "a_table_mon_table_refused":
        mon.table([[1.0, 2.0], [3.0]])
    t0 = time.monotonic()
    for ep in range(40000 if case == "stops_reading" else 2000):
        mon.episode(1.0, 1, **{"m" * 30: float(ep), ("x" * 39): 1.0})
        if case != "stops_reading":
            time.sleep(0.0005)
    mon.close()
    print("LOOP DONE in %.1f s" % (time.monotonic() - t0))
    if case == "a_table_mon_table_refused":
        time.sleep(0.3)
        assert any(b'"bye"' in s for s in seen), "no bye reached the peer"
        print("BYE SEEN")


def main():
    if len(sys.argv) > 1:
        run_case(sys.argv[1])
        return
    passed = failed = 0
    for case in CASES:
        try:
            out = subprocess.run([sys.executable, __file__, case], capture_output=True,
                                 text=True, timeout=60)
            said = [l for l in out.stderr.splitlines() if l.strip()]
            ok = (out.returncode == 0 and "LOOP DONE" in out.stdout and len(said) == 1
                  and said[0].startswith("rltui: "))
            why = "exit %d, stdout %r, stderr %r" % (out.returncode, out.stdout, out.stderr)
        except subprocess.TimeoutExpired:
            ok, why = False, "the loop hung for 60 s"
        if ok:
            passed += 1
            print("ok", case, "|", said[0])
        else:
            failed += 1
            print("FAILED", case, "|", why)
    print("%d passed, %d failed" % (passed, failed))
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
