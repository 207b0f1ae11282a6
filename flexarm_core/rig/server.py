"""An emulator served on a byte stream (pty, serial line, TCP) in real time."""

from __future__ import annotations

import select
import socket
import time
from typing import Any, Callable

from flexarm_core.rig.emulator import RigEmulator
from flexarm_core.rig.protocol import FrameDecoder


def serve(emulator: RigEmulator, conn: Any, duration: float,
          should_stop: Callable[[], bool] = lambda: False,
          max_lag: int = 5) -> dict[str, int]:
    """Run an emulator on a byte stream.

    Run ``emulator`` in real time on a connected byte stream until ``duration`` (s, 0 =
    until the peer closes or ``should_stop()``); returns the decoder's counters and the
    emulator's own: ``tx_dropped`` (SAMPLE frames the line had no room for) and
    ``overruns`` (times the emulator fell more than ``max_lag`` samples behind its clock).

    ``conn`` is a socket or a file descriptor (int) of a tty/pty.  A serial line has no
    flow control here, as the rig's UART: on a tty the frames are written without blocking
    and the ones the line's buffer has no room for are lost (a host that opens the line
    late reads at most one buffer of stale frames; the decoder resynchronises on a frame
    cut short).  The firmware's sample timer does not catch up: after a stall of the
    emulator's process (longer than ``max_lag`` samples) the clock restarts from now
    instead of stepping the backlog back to back without waiting for commands.
    """
    import os
    decoder = FrameDecoder()
    is_sock = isinstance(conn, socket.socket)
    fd = conn.fileno() if is_sock else int(conn)
    counters = {'tx_dropped': 0, 'overruns': 0}
    if not is_sock:
        os.set_blocking(fd, False)

    def write(data: bytes) -> None:
        if is_sock:
            conn.sendall(data)
            return
        try:
            n = os.write(fd, data)
        except BlockingIOError:
            n = 0
        if n < len(data):                # the rest of the frame is lost on the line
            counters['tx_dropped'] += 1

    def read() -> bytes | None:
        if is_sock:
            return conn.recv(4096)
        try:
            return os.read(fd, 4096)
        except BlockingIOError:          # nothing after all: not a closed line
            return None

    n_steps = int(round(duration / emulator.dt)) if duration > 0 else None
    nxt = time.monotonic()
    gone = False                    # the host went away: the firmware keeps the motor at 0 V
    while (n_steps is None or emulator.k < n_steps) and not should_stop():
        if not gone:
            try:
                write(emulator.sample_frame())
            except OSError:
                gone = True
        if gone:
            if duration <= 0:
                break
            emulator.sample_frame()
        nxt += emulator.dt
        if time.monotonic() - nxt > max_lag * emulator.dt:
            counters['overruns'] += 1
            nxt = time.monotonic() + emulator.dt
        while True:
            left = nxt - time.monotonic()
            if left <= 0:
                break
            if gone:
                time.sleep(left)
                continue
            ready, _, _ = select.select([fd], [], [], left)
            if ready:
                try:
                    chunk = read()
                except OSError:
                    chunk = b''
                if chunk is None:
                    continue
                if not chunk:
                    gone = True
                    continue
                emulator.receive(decoder.feed(chunk), time.monotonic())
        emulator.step(time.monotonic())
    return {**decoder.counters(), **counters}
