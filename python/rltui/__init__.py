"""Put your own training loop on rltui's screen, and steer it from the keyboard.

    import rltui
    mon = rltui.Monitor(env="Taxi-v3", params={"alpha": 0.1, "gamma": 0.6, "epsilon": 0.1})
    for episode in range(10_000):
        ...                                # your loop, reading mon.params["alpha"]
        mon.episode(ret, length, epsilon=epsilon)
        if mon.should_stop:
            break
    mon.close()

Run it with ``rltui run -- python train.py``. Outside ``rltui run`` the monitor does nothing
and says so once on stderr: the script runs exactly as before.

The wire protocol is docs/protocol.md in the rltui repository; this module is its reference
client, over the standard library only (numpy is touched only when you pass an array).
"""

import atexit
import json
import math
import os
import signal
import socket
import stat
import struct
import sys
import threading
import time

__all__ = ["Monitor", "wrap", "PROTOCOL", "__version__"]
__version__ = "0.1.0"
PROTOCOL = 1
_MAX_LINE = 64 * 1024
# How long a send may block before rltui counts as gone: a peer that stops reading never
# holds the loop up longer than this.
_WRITE_TIMEOUT_S = 10.0
# Paces rltui can ask for (per second): anything else is not rltui's.
_PACE_RANGE = (1e-3, 1e9)
_said = set()


class _Unusable(Exception):
    """What the peer sent cannot be used: the monitor turns into the no-op one."""


def _peer(sock):
    """(pid, uid) of the socket's other end, as the kernel recorded them."""
    raw = sock.getsockopt(socket.SOL_SOCKET, socket.SO_PEERCRED, struct.calcsize("3i"))
    pid, uid, _gid = struct.unpack("3i", raw)
    return pid, uid


def _check_peer(sock):
    """The other end must be rltui: this user's, and the pid rltui gave (RLTUI_PID)."""
    pid, uid = _peer(sock)
    if uid != os.geteuid():
        raise _Unusable("the socket's other end belongs to another user (uid %d), not to rltui" % uid)
    want = os.environ.get("RLTUI_PID")
    if want and want.isdigit() and int(want) != pid:
        raise _Unusable("the socket's other end is pid %d, not rltui (pid %s)" % (pid, want))


def _connect():
    """The connection to rltui, its other end checked to be rltui's: the inherited descriptor
    (RLTUI_FD), else the socket path (RLTUI_SOCKET). None where neither is set.

    The descriptor is taken through a copy and checked first: a process that found
    RLTUI_FD in an environment it inherited without the descriptor (a subprocess) may hold
    another socket under that number, which is neither written to nor closed."""
    fd = os.environ.pop("RLTUI_FD", None)
    if fd is not None:
        try:
            n = int(fd)
            if not stat.S_ISSOCK(os.fstat(n).st_mode):
                raise _Unusable("RLTUI_FD=%s is not a socket" % fd)
            sock = socket.socket(fileno=os.dup(n))
        except (ValueError, OSError) as e:
            sock, why = None, "RLTUI_FD=%s cannot be used (%s)" % (fd, e)
        except _Unusable as e:
            sock, why = None, str(e)
        if sock is not None:
            try:
                _check_peer(sock)
                # The copy is the connection now; the inherited number closes, so the loop's
                # own children neither hold the connection nor find it.
                os.close(n)
                return sock
            except (OSError, _Unusable) as e:
                sock.close()
                why = "RLTUI_FD=%s is not rltui's connection (%s)" % (fd, e)
        if not os.environ.get("RLTUI_SOCKET"):
            raise _Unusable(why)
    path = os.environ.get("RLTUI_SOCKET")
    if not path:
        return None
    sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    try:
        sock.settimeout(10)
        sock.connect(path)
        sock.settimeout(None)
        _check_peer(sock)
    except (OSError, _Unusable):
        sock.close()
        raise
    return sock


def _finite(x, what):
    if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
        raise _Unusable("%s is %r, not a number" % (what, x))
    return x


def _pace_of(p):
    """A pace rltui sent, checked: ("max", 0) or (unit, per_s)."""
    if not isinstance(p, dict):
        raise _Unusable("a pace that is not an object: %r" % (p,))
    unit = p.get("unit", "max")
    if unit == "max":
        return ("max", 0.0)
    if unit not in ("episodes", "steps"):
        raise _Unusable("a pace in unknown units: %r" % (unit,))
    per_s = _finite(p.get("per_s"), "the pace")
    if not _PACE_RANGE[0] <= per_s <= _PACE_RANGE[1]:
        raise _Unusable("a pace of %r per second" % (per_s,))
    return (unit, float(per_s))


def _planned_of(items):
    """The welcome's planned changes, checked: {episode: [(id, name, value)]}."""
    if not isinstance(items, list):
        raise _Unusable("planned changes that are not a list: %r" % (items,))
    out = {}
    for c in items:
        if not isinstance(c, dict):
            raise _Unusable("a planned change that is not an object: %r" % (c,))
        ep, ident, name = c.get("episode"), c.get("id"), c.get("name")
        if isinstance(ep, bool) or not isinstance(ep, int) or ep < 1:
            raise _Unusable("a planned change at episode %r" % (ep,))
        if isinstance(ident, bool) or not isinstance(ident, int) or not isinstance(name, str):
            raise _Unusable("a planned change without its id and name: %r" % (c,))
        out.setdefault(ep, []).append((ident, name, _finite(c.get("value"), "a planned value")))
    return out


def _say(text):
    """One line on stderr, once per text."""
    if text not in _said:
        _said.add(text)
        print("rltui: " + text, file=sys.stderr, flush=True)


def _num(x):
    """A finite float, or None (JSON has no NaN)."""
    try:
        x = float(x)
    except (TypeError, ValueError):
        return None
    return x if math.isfinite(x) else None


_KEYS = {}


def _numbers(d):
    """A dict of names to numbers as a JSON object (not finite: null), keys encoded once."""
    parts = []
    for k, v in d.items():
        key = _KEYS.get(k)
        if key is None:
            key = _KEYS[k] = json.dumps(str(k))
        x = _num(v)
        parts.append(key + ":" + ("null" if x is None else repr(x)))
    return "{" + ",".join(parts) + "}"


def _jsonable(obs):
    """An observation as JSON: an int state, a list of floats, or None."""
    if obs is None:
        return None
    if hasattr(obs, "tolist"):
        obs = obs.tolist()
    if isinstance(obs, (bool, int)):
        return int(obs)
    if isinstance(obs, float):
        return _num(obs)
    if isinstance(obs, (list, tuple)):
        if len(obs) > 16:
            return None
        out = []
        for v in obs:
            if isinstance(v, (list, tuple)):
                return None
            out.append(_num(v) if not isinstance(v, (bool, int)) else int(v))
        return out
    return None


def _table_bytes(q):
    """(shape, little-endian float64 bytes) of an array or nested lists."""
    if hasattr(q, "shape") and hasattr(q, "astype"):
        import numpy as np

        a = np.ascontiguousarray(q, dtype="<f8")
        return list(a.shape), a.tobytes()
    import array

    shape, level = [], q
    while isinstance(level, (list, tuple)):
        shape.append(len(level))
        level = level[0] if level else None
    flat = q
    for _ in range(len(shape) - 1):
        flat = [v for row in flat for v in row]
    count = 1
    for n in shape:
        count *= n
    if not shape or len(flat) != count:
        raise ValueError("its rows are not all of one length (shape %s from the first, %d "
                         "numbers in all)" % (shape, len(flat)))
    data = array.array("d", (float(v) for v in flat))
    if sys.byteorder == "big":
        data.byteswap()
    return shape, data.tobytes()


class Params(dict):
    """The declared parameters' live values: a change made by key lands here."""


class Monitor:
    """The link between your loop and ``rltui run``.

    env: a Gymnasium id (optional); rltui draws the environments it knows.
    params: the settings the keys may change, ``{"alpha": 0.1}``, each value optionally
        with a range: ``{"alpha": (0.1, 0.0, 1.0)}`` or ``{"alpha": {"value": 0.1, "min": 0,
        "max": 1}}``.
    name: the run's name on screen and in its folder's name.
    episodes: how many episodes the loop means to run (a progress bar), if known.
    metrics: the names of metrics ``episode()`` will report (others found in the first
        episode get columns too).
    on_change: ``f(name, old, new)``, called in your loop's thread when a change arrives.
    apply: when a change made by key lands in ``params``: ``"episode"`` (the default) at the
        end of the episode in progress, so it holds from the next episode on, as for rltui's
        own agents; ``"step"`` at the next ``step()`` too (the SB3 callback's: an update in
        the middle of a long episode uses it).
    """

    def __init__(self, env=None, params=None, name=None, episodes=None, metrics=None,
                 seed=None, on_change=None, apply="episode"):
        self.params = Params()
        decl = []
        for key, v in (params or {}).items():
            lo = hi = None
            if isinstance(v, dict):
                lo, hi, v = v.get("min"), v.get("max"), v["value"]
            elif isinstance(v, (tuple, list)):
                v, lo, hi = (list(v) + [None, None])[:3]
            self.params[key] = v
            decl.append({"name": key, "value": float(v), "min": _num(lo) if lo is not None else None,
                         "max": _num(hi) if hi is not None else None,
                         "int": isinstance(v, int) and not isinstance(v, bool)})
        self.on_change = on_change
        if apply not in ("episode", "step"):
            raise ValueError('apply is "episode" or "step", not %r' % (apply,))
        self._apply_in_step = apply == "step"
        self.episodes = 0
        self.active = False
        # The one attribute step() looks at: true when anything needs the loop's thread (a
        # frame due, a change, a pause, a pace, a table wanted, a stop).
        self._gate = False
        self._stop = False
        self._paused = False
        self._pause_after = False
        self._pending = []
        self._planned = {}
        self._changed = set()
        self._table = None
        self._table_want = None
        self._pace = ("max", 0.0)
        self._pace_t = time.monotonic()
        self._frames = 0.0
        self._frame_due = False
        self._steps_seen = False
        self._wake = threading.Event()
        self._lock = threading.Lock()
        self._sock = None
        self._closed = False
        self._out = []
        self._sent_values = None
        try:
            sock = _connect()
        except (OSError, _Unusable) as e:
            _say("cannot reach rltui ({}); the loop runs without it".format(e))
            return
        if sock is None:
            _say("not under `rltui run`, so this monitor does nothing "
                 "(run `rltui run -- python ...` to watch and steer this loop)")
            return
        hello = {"t": "hello", "protocol": PROTOCOL, "client": "rltui-python " + __version__,
                 "pid": os.getpid(), "env": env, "name": name, "params": decl,
                 "episodes": int(episodes) if episodes else None,
                 "metrics": list(metrics or []), "seed": seed}
        try:
            sock.settimeout(10)
            sock.sendall((json.dumps(hello) + "\n").encode())
            self._rfile = sock.makefile("rb")
            welcome = json.loads(self._rfile.readline(_MAX_LINE) or b"{}")
            sock.settimeout(None)
            # A send blocks at most this long (the kernel's timer: the reader thread's
            # blocking reads are not affected).
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_SNDTIMEO,
                            struct.pack("ll", int(_WRITE_TIMEOUT_S), 0))
            if not isinstance(welcome, dict):
                raise _Unusable("a welcome that is not an object: %r" % (welcome,))
            if welcome.get("t") == "error":
                raise _Unusable("rltui refused this monitor: {}".format(welcome.get("text")))
            if welcome.get("t") != "welcome":
                raise _Unusable("rltui answered %r, not a welcome" % (welcome.get("t"),))
            # Changes planned on rltui's command line (--change EPISODE:NAME=VALUE): applied
            # at the end of their episode exactly.
            planned = _planned_of(welcome.get("planned") or [])
            pace = _pace_of(welcome.get("pace") or {})
            frames = _finite(welcome.get("frames_per_s") or 0.0, "frames_per_s")
        except (OSError, ValueError, _Unusable) as e:
            _say("cannot use rltui's connection ({}); the loop runs without it".format(e))
            sock.close()
            return
        self._sock = sock
        self.active = True
        self._paused = bool(welcome.get("paused"))
        self._planned = planned
        self._pace = pace
        self._pace_t = time.monotonic()
        self._frames = max(0.0, float(frames))
        self._regate()
        threading.Thread(target=self._read, name="rltui-reader", daemon=True).start()
        threading.Thread(target=self._ticker, name="rltui-ticker", daemon=True).start()
        atexit.register(self.close)

    # -- what the loop calls ---------------------------------------------------------------

    def episode(self, ret, length=None, **metrics):
        """An episode has ended with return ``ret`` after ``length`` steps. Returns quickly;
        blocks while rltui is paused, waits as its pace asks, and applies changes."""
        self.episodes += 1
        if not self.active:
            return
        # Built by hand, not by json.dumps: this runs once an episode, in the user's loop.
        r = _num(ret)
        line = '{"t":"episode","ret":%s,"len":%d' % ("null" if r is None else repr(r), int(length or 0))
        if metrics:
            line += ',"metrics":' + _numbers(metrics)
        values = tuple(self.params.values())
        if values != self._sent_values:
            # Only when they changed (by key, or by the loop itself): rltui keeps the last.
            self._sent_values = values
            line += ',"params":' + _numbers(self.params)
        self._queue((line + "}\n").encode())
        if self._planned and self.episodes in self._planned:
            self._pending.extend(self._planned.pop(self.episodes))
        if self._pause_after:
            self._pause_after = False
            self._paused = True
            self._gate = True
        unit, per_s = self._pace
        if unit == "episodes":
            self._wait(1.0 / per_s)
        elif unit == "steps" and not self._steps_seen:
            self._wait(max(int(length or 0), 1) / per_s)
        # The gate, and what it stands for: a change that came while the gate was being
        # recomputed is never left waiting.
        if self._gate or self._pending or self._table_want:
            self._service()

    def step(self, obs=None, action=None, reward=None, done=False, ret=None, t=None):
        """One step (optional): how the environment panel moves. Costs one attribute test
        unless the screen wants a frame, a change waits, or the run is paused or paced."""
        if self._gate:
            self._on_step(obs, action, reward, done, ret, t)

    def table(self, q):
        """Registers the table the heatmap shows and ``s`` saves (a numpy array, or nested
        lists, the actions on the last axis). It is read only when rltui asks for it; one
        that cannot be sent is said once on stderr and not registered."""
        if self.active:
            try:
                _table_bytes(q)
            except Exception as e:  # noqa: BLE001 - whatever the object, the loop goes on
                _say("mon.table: cannot send this table ({}: {}); give a numpy array or "
                     "nested lists of numbers, the actions last".format(type(e).__name__, e))
                return
        self._table = q
        if self.active:
            self._send_table("snapshot")

    @property
    def should_stop(self):
        """True once ``q`` (or Ctrl-C) asked the program to stop."""
        return self._stop

    @property
    def changed(self):
        """The names of the parameters changed since the last look (reading clears it)."""
        c, self._changed = self._changed, set()
        return c

    def close(self):
        """Ends the run cleanly: the final table, then goodbye. Safe to call twice."""
        if self._closed:
            return
        self._closed = True
        if not self.active:
            return
        try:
            if self._table is not None:
                self._send_table("final")
            self._queue(b'{"t": "bye"}\n', flush=True)
            self._sock.shutdown(socket.SHUT_WR)
        except Exception:  # noqa: BLE001 - close() never raises into the user's loop
            pass
        self.active = False
        self._gate = False

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    # -- inside ----------------------------------------------------------------------------

    def _queue(self, data, flush=False):
        """Messages go out in batches: at most every 20 ms (the ticker thread), at once when
        `flush` (a frame, an ack, a table, before a wait), or when 256 are waiting. A syscall
        and a wake-up of rltui per episode would cost a fast loop more than its messages."""
        with self._lock:
            self._out.append(data)
            if flush or len(self._out) >= 256:
                self._flush_locked()

    def _flush(self):
        with self._lock:
            self._flush_locked()

    def _flush_locked(self):
        if not self._out or self._sock is None:
            return
        data = b"".join(self._out)
        self._out = []
        try:
            self._sock.sendall(data)
        except OSError:
            self._lost("the connection to rltui ended; the loop goes on without it")

    def _send_table(self, why):
        if self._table is None:
            return
        try:
            shape, data = _table_bytes(self._table)
        except Exception as e:  # noqa: BLE001 - the table changed into something unsendable
            _say("cannot send the registered table any more ({}); it was dropped".format(e))
            self._table = None
            return
        head = {"t": "table", "shape": shape, "dtype": "<f8", "nbytes": len(data), "why": why}
        self._queue(json.dumps(head).encode() + b"\n" + data, flush=True)

    def _lost(self, why):
        if self.active:
            self.active = False
            self._gate = False
            self._paused = False
            self._wake.set()
            _say(why)

    def _regate(self):
        self._gate = bool((self._pending and self._apply_in_step) or self._table_want
                          or self._paused or self._stop or self._frame_due
                          or self._pace[0] == "steps")

    def _on_step(self, obs, action, reward, done, ret, t):
        if not self.active:
            self._gate = False
            return
        if self._frame_due:
            self._frame_due = False
            msg = {"t": "step", "obs": _jsonable(obs), "done": bool(done)}
            if action is not None:
                msg["action"] = int(action) if not hasattr(action, "tolist") else _jsonable(action)
            if reward is not None:
                msg["reward"] = _num(reward)
            if ret is not None:
                msg["ret"] = _num(ret)
            if t is not None:
                msg["k"] = int(t)
            self._queue(json.dumps(msg).encode() + b"\n", flush=True)
        if self._pace[0] == "steps":
            self._steps_seen = True
            self._wait(1.0 / self._pace[1])
        self._service(self._apply_in_step)

    def _wait(self, dt):
        now = time.monotonic()
        # No bursts to catch up after a pause or a slow stretch: at most a quarter second.
        self._pace_t = max(self._pace_t + dt, now - 0.25)
        delay = self._pace_t - now
        if delay > 0:
            self._flush()
            self._wake.wait(delay)
            self._wake.clear()

    def _service(self, apply=True):
        """Changes applied (at an episode's end, or a step's with apply="step"), a table
        sent, and the pause kept, in the loop's own thread."""
        while True:
            while apply and self._pending:
                self._apply(*self._pending.pop(0))
            why = self._table_want
            if why:
                self._table_want = None
                self._send_table(why)
            if not (self._paused and self.active and not self._stop):
                break
            self._flush()
            self._wake.wait(0.1)
            self._wake.clear()
        self._regate()

    def _apply(self, ident, name, value):
        if name not in self.params:
            return
        old = self.params[name]
        if isinstance(old, int) and not isinstance(old, bool):
            value = int(round(value))
        self.params[name] = value
        self._changed.add(name)
        if self.on_change is not None:
            self.on_change(name, old, value)
        ack = {"t": "ack", "id": ident, "name": name, "value": float(value)}
        self._queue(json.dumps(ack).encode() + b"\n", flush=True)

    def _ticker(self):
        """Sends what waits every 20 ms, and marks a frame due as often as the screen asks."""
        next_frame = time.monotonic()
        while self.active:
            time.sleep(0.02)
            if self._out:
                self._flush()
            if self._frames > 0 and time.monotonic() >= next_frame:
                next_frame = time.monotonic() + 1.0 / self._frames
                self._frame_due = True
                self._gate = True

    def _read(self):
        while True:
            try:
                line = self._rfile.readline(_MAX_LINE)
            except (OSError, ValueError):
                line = b""
            if not line:
                if self._closed:
                    return  # the end of a connection this monitor closed itself
                if self.active and not self._stop:
                    self._rltui_gone()
                self._lost("rltui closed the connection; the loop goes on without it")
                return
            try:
                self._take(json.loads(line))
            except (ValueError, _Unusable) as e:
                # Anything rltui would never send: the peer is not rltui, or is broken.
                self._lost("rltui sent what this monitor cannot use ({}); the loop goes on "
                           "without it".format(e))
                return
            self._regate()
            self._wake.set()

    def _take(self, m):
        """One message of rltui's, checked before anything of it is used."""
        if not isinstance(m, dict):
            raise _Unusable("a message that is not an object: %r" % (m,))
        kind = m.get("t")
        if kind == "set":
            ident, name = m.get("id"), m.get("name")
            if isinstance(ident, bool) or not isinstance(ident, int) or not isinstance(name, str):
                raise _Unusable("a set without its id and name")
            self._pending.append((ident, name, _finite(m.get("value"), "a set's value")))
        elif kind == "pause":
            self._paused = True
        elif kind == "resume":
            self._paused = False
            self._pause_after = False
        elif kind == "step_episode":
            self._paused = False
            self._pause_after = True
        elif kind == "pace":
            self._pace = _pace_of(m.get("pace"))
            self._pace_t = time.monotonic()
            self._steps_seen = False
        elif kind == "table":
            why = m.get("why", "snapshot")
            if why not in ("snapshot", "save"):
                raise _Unusable("a table asked for as %r" % (why,))
            # A save outranks a snapshot asked for before it.
            if self._table_want != "save":
                self._table_want = why
        elif kind == "frames":
            per_s = _finite(m.get("per_s"), "frames per second")
            self._frames = max(0.0, min(float(per_s), 1000.0))
        elif kind == "stop":
            self._stop = True
            self._paused = False
        elif kind == "error":
            _say(str(m.get("text"))[:400])
        else:
            raise _Unusable("a message of type %r" % (kind,))

    def _rltui_gone(self):
        """The connection ended without a stop: if rltui itself has gone (a kill -9), the
        loop stops as rltui's death signal would have stopped it, also where a wrapper
        (`bash run.sh`, `uv run`) stood between them and the signal could not reach."""
        pid = os.environ.get("RLTUI_PID", "")
        if not pid.isdigit():
            return
        try:
            os.kill(int(pid), 0)
            return
        except ProcessLookupError:
            pass
        except OSError:
            return
        _say("rltui (pid %s) has gone; stopping this loop as it would have (SIGTERM)" % pid)
        os.kill(os.getpid(), signal.SIGTERM)


def wrap(env, monitor=None, **monitor_kwargs):
    """A Gymnasium env that reports its episodes and steps to a Monitor by itself (made from
    ``monitor_kwargs`` and the env's id when none is given): ``env.monitor`` is it."""
    from .gym import RltuiWrapper

    return RltuiWrapper(env, monitor=monitor, **monitor_kwargs)
