"""A planner process: designs and delay margins off the sample path.

A node must not stop answering its samples while it computes: the trajectory server while
a goal is designed (:func:`flexarm_core.trajectory.design_move`, 0.2-2 s of Python, by
rule), a controller while the delay margin of new gains is found
(:func:`flexarm_core.deadline.delay_margin`, 0.5-1.5 s).  A thread would hold the GIL that
the node's executor needs every sample, so the work runs in a child interpreter, fed
requests and read for replies through pipes::

    request  (id, 'design', platform, payload, vt, theta_f, t_f, rule)
    reply    (id, 'ok', alphaM, deltaM, seconds) | (id, 'refused', reason, 0.0, seconds)
    request  (id, 'margin', scenario, d_max)
    reply    (id, 'ok', DelayMargin, 0.0, seconds) | (id, 'refused', reason, 0.0, seconds)

one pickle each (the child is ours: nothing else writes to those pipes).  The child exits
when its input closes (its parent ended, however it ended).

The node's executor never waits on the child: one request is in the child at a time (the
child, idle, reads it at once), and a request submitted meanwhile waits in the parent; a
newer one replaces it (the newest goal or gain set wins), the replaced one answered at once
``Reply(id, 'superseded', ...)``.  The reader thread hands the waiting request to the child
when the reply of the one in flight arrives.  A flood of requests costs the executor a
pickle each, never a blocked write into a full pipe.
"""

from __future__ import annotations

import contextlib
import os
import pickle
import queue
import subprocess
import sys
import threading
import time
from typing import Any, Iterator, NamedTuple


class Reply(NamedTuple):
    """A planner's answer to request ``id``."""

    id: int
    kind: str          # 'ok' | 'refused' | 'died'
    alpha: Any         # alphaM (rad/s^2) or the DelayMargin; the reason when refused
    delta: float       # deltaM (rad/s^4); 0 for a margin
    seconds: float     # time of the work in the child (s)

    @property
    def value(self) -> Any:
        """The result of a job other than a design (a margin), or the reason."""
        return self.alpha


class PlannerProcess:
    """A warm child process designing moves one request at a time, the newest first.

    ``submit`` returns at once; ``poll`` returns the replies that have arrived (never
    blocks).  At most one request is in the child and one waits; a request submitted while
    one waits replaces it (answered ``Reply(id, 'superseded', reason, 0, 0)``).  If the
    child dies, ``poll`` reports the request in flight and the one waiting as
    ``Reply(id, 'died', reason, 0, 0)`` and the next ``submit`` starts a new child.
    """

    def __init__(self, start: bool = True) -> None:
        self._replies: queue.SimpleQueue[Reply] = queue.SimpleQueue()
        self._in_flight: set[int] = set()
        self._waiting: tuple[int, bytes] | None = None     # (id, its pickle)
        self._lock = threading.Lock()
        self._proc: subprocess.Popen | None = None
        if start:                     # warm before the first request (else at the first)
            self._start()

    def _start(self) -> None:
        env = dict(os.environ)
        env.pop('ROS_DOMAIN_ID', None)            # the child is no ROS participant
        with normal_policy():                     # the child born at SCHED_OTHER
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
                nxt, self._waiting = self._waiting, None
                if nxt is not None:
                    self._in_flight.add(nxt[0])
            self._replies.put(reply)
            if nxt is not None:
                self._write(proc, *nxt)        # the child is idle now: it reads at once
        rc = proc.wait()
        with self._lock:
            lost, self._in_flight = self._in_flight, set()
            if self._waiting is not None:
                lost.add(self._waiting[0])
                self._waiting = None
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
        self._send(request_id, 'design', (platform, payload, vt, theta_f, t_f, rule))

    def submit_margin(self, request_id: int, scenario: Any, d_max: int) -> None:
        """Queue the delay margin of ``scenario``'s loop, delays 0 ... ``d_max`` samples."""
        self._send(request_id, 'margin', (scenario, d_max))

    def _send(self, request_id: int, job: str, args: tuple[Any, ...]) -> None:
        if not self.alive:
            self._start()
        proc = self._proc
        assert proc is not None and proc.stdin is not None
        data = pickle.dumps((request_id, job, *args))
        with self._lock:
            if self._in_flight:           # the child is busy: this one waits, the newest
                old, self._waiting = self._waiting, (request_id, data)
                if old is not None:
                    self._replies.put(Reply(old[0], 'superseded', 'superseded by request '
                                            f'{request_id} before it was started', 0.0, 0.0))
                return
            self._in_flight.add(request_id)
        self._write(proc, request_id, data)

    def _write(self, proc: subprocess.Popen, request_id: int, data: bytes) -> None:
        """Hand one request to the idle child (it is waiting on its input: no blocking)."""
        try:
            assert proc.stdin is not None
            proc.stdin.write(data)
            proc.stdin.flush()
        except (OSError, ValueError) as exc:       # died (or closed) before the write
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


@contextlib.contextmanager
def normal_policy() -> Iterator[None]:
    """The calling thread at SCHED_OTHER for the block, its realtime policy back after.

    Linux schedules each thread on its own and a child process inherits the policy of the
    thread that forks it: a planner started from a SCHED_FIFO thread of a node would run
    its seconds of designs at the loop's priority (on 2 cores a FIFO 40 planner kept the
    controller from its samples for over 0.2 s at every gain change).  SCHED_RESET_ON_FORK
    on the node's threads is no answer: it also starts every thread the node creates later
    (DDS's) at SCHED_OTHER.  Outside Linux, or unprivileged, nothing changes.
    """
    try:
        policy = os.sched_getscheduler(0)
        param = os.sched_getparam(0)
    except (AttributeError, OSError):
        yield
        return
    reset = getattr(os, 'SCHED_RESET_ON_FORK', 0)
    if policy & ~reset not in (os.SCHED_FIFO, os.SCHED_RR):
        yield
        return
    os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
    try:
        yield
    finally:
        try:
            os.sched_setscheduler(0, policy, param)
        except OSError:                       # (a lowered limit since): stays normal
            pass


def drop_realtime() -> None:
    """Leave a realtime policy inherited from the parent (SCHED_FIFO/RR) for SCHED_OTHER.

    The child's own guard, for a planner forked outside :func:`normal_policy`.
    """
    try:
        reset = getattr(os, 'SCHED_RESET_ON_FORK', 0)
        if os.sched_getscheduler(0) & ~reset in (os.SCHED_FIFO, os.SCHED_RR):
            os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
    except (AttributeError, OSError):   # not Linux, or not allowed: nothing to drop
        pass


def _serve() -> int:
    """The child: read requests from stdin, write replies to the original stdout."""
    out = os.fdopen(os.dup(1), 'wb')
    os.dup2(2, 1)                     # a stray print must not corrupt the reply stream
    drop_realtime()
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
        request_id, job, *args = req
        try:
            if job == 'design':
                kind, a, d = design_move(*args)
            else:
                from flexarm_core.deadline import delay_margin
                kind, a, d = 'ok', delay_margin(args[0], d_max=args[1]), 0.0
        except Exception as exc:         # a bug must reach the node as a refusal
            kind, a, d = 'refused', f'planner error: {exc!r}', 0.0
        try:
            pickle.dump((request_id, kind, a, d, time.perf_counter() - t), out)
            out.flush()
        except OSError:
            return 0


if __name__ == '__main__':
    sys.exit(_serve())
