"""A planner process: :func:`flexarm_core.trajectory.design_move` off the sample path.

The trajectory server must not stop publishing its reference while a goal is designed
(0.2-2 s of Python, by rule): a thread would hold the GIL that the node's executor needs
every sample, so the design runs in a child interpreter, started (and warmed up) when the
server starts, fed requests and read for replies through pipes::

    request  (id, platform, payload, vt, theta_f, t_f, rule)
    reply    (id, 'ok', alphaM, deltaM, seconds) | (id, 'refused', reason, 0.0, seconds)

one pickle each (the child is ours: nothing else writes to those pipes).  The child exits
when its input closes (its parent ended, however it ended).
"""

from __future__ import annotations

import os
import pickle
import queue
import subprocess
import sys
import threading
import time
from typing import Any, NamedTuple


class Reply(NamedTuple):
    """A planner's answer to request ``id``."""

    id: int
    kind: str          # 'ok' | 'refused' | 'died'
    alpha: Any         # alphaM (rad/s^2), or the reason when refused
    delta: float       # deltaM (rad/s^4)
    seconds: float     # design time in the child (s)


class PlannerProcess:
    """A warm child process designing moves one request at a time, in order.

    ``submit`` returns at once; ``poll`` returns the replies that have arrived (never
    blocks).  If the child dies, ``poll`` reports each request in flight as
    ``Reply(id, 'died', reason, 0, 0)`` and the next ``submit`` starts a new child.
    """

    def __init__(self) -> None:
        self._replies: queue.SimpleQueue[Reply] = queue.SimpleQueue()
        self._in_flight: set[int] = set()
        self._lock = threading.Lock()
        self._proc: subprocess.Popen | None = None
        self._start()

    def _start(self) -> None:
        env = dict(os.environ)
        env.pop('ROS_DOMAIN_ID', None)            # the child is no ROS participant
        self._proc = subprocess.Popen([sys.executable, '-m', 'flexarm_core.planner'],
                                      stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                      env=env)
        threading.Thread(target=self._read, args=(self._proc,), daemon=True).start()

    def _read(self, proc: subprocess.Popen) -> None:
        while True:
            try:
                reply = Reply(*pickle.load(proc.stdout))
            except (EOFError, OSError, pickle.UnpicklingError, TypeError):
                break
            with self._lock:
                self._in_flight.discard(reply.id)
            self._replies.put(reply)
        rc = proc.wait()
        with self._lock:
            lost, self._in_flight = self._in_flight, set()
        for i in sorted(lost):
            self._replies.put(Reply(i, 'died', f'the planner process exited (rc {rc})', 0.0,
                                    0.0))

    @property
    def alive(self) -> bool:
        """Whether the child runs."""
        return self._proc is not None and self._proc.poll() is None

    def submit(self, request_id: int, platform: Any, payload: float, vt: float,
               theta_f: float, t_f: float, rule: str) -> None:
        """Queue the design of a move of ``theta_f`` (rad) in ``t_f`` (s) by ``rule``."""
        if not self.alive:
            self._start()
        assert self._proc is not None and self._proc.stdin is not None
        with self._lock:
            self._in_flight.add(request_id)
        try:
            pickle.dump((request_id, platform, payload, vt, theta_f, t_f, rule),
                        self._proc.stdin)
            self._proc.stdin.flush()
        except OSError as exc:            # died between the check and the write
            with self._lock:
                self._in_flight.discard(request_id)
            self._replies.put(Reply(request_id, 'died', f'the planner process is gone ({exc})',
                                    0.0, 0.0))

    def poll(self) -> list[Reply]:
        """The replies that have arrived since the last call, in order."""
        out: list[Reply] = []
        while not self._replies.empty():      # every sample: no exception when idle
            out.append(self._replies.get_nowait())
        return out

    def close(self) -> None:
        """End the child (its input closes; killed if it does not exit within 2 s)."""
        proc, self._proc = self._proc, None
        if proc is None:
            return
        try:
            if proc.stdin is not None:
                proc.stdin.close()
            proc.wait(2.0)
        except (OSError, subprocess.TimeoutExpired):
            proc.kill()
            proc.wait()


def _serve() -> int:
    """The child: read requests from stdin, write replies to the original stdout."""
    out = os.fdopen(os.dup(1), 'wb')
    os.dup2(2, 1)                     # a stray print must not corrupt the reply stream
    os.nice(5)                        # the sample path of the graph goes first
    from flexarm_core.trajectory import design_move   # the imports before the first goal
    import scipy.optimize  # noqa: F401
    inp = sys.stdin.buffer
    while True:
        try:
            req = pickle.load(inp)
        except (EOFError, OSError):
            return 0
        t = time.perf_counter()
        request_id, *args = req
        try:
            kind, a, d = design_move(*args)
        except Exception as exc:         # a bug must reach the server as a refusal
            kind, a, d = 'refused', f'planner error: {exc!r}', 0.0
        try:
            pickle.dump((request_id, kind, a, d, time.perf_counter() - t), out)
            out.flush()
        except OSError:
            return 0


if __name__ == '__main__':
    sys.exit(_serve())
