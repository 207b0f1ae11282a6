"""The rig's byte protocol and a rig emulator (no ROS): what ``hardware_bridge`` talks to.

Frames, little-endian, on any byte stream (serial line, pty, TCP)::

    0xF1 0xA5 | type u8 | length u8 | payload (length bytes) | CRC-16/CCITT-FALSE u16

The CRC covers type, length and payload.  Types:

``SAMPLE`` (0x01, rig -> host, 17 bytes)
    seq u32 (sample index k, time k T), encoder i32 (counts of ``encoder_resolution`` rad,
    link side), gauge i32 (strain amplifier output, microvolts), flags u8
    (bit 0: the rig's own watchdog has zeroed the motor, bit 1: command saturated, bit 2:
    the command in force answered a sample more than ``max_command_age`` before this one,
    or one not sent yet, so the firmware held 0 V),
    applied f32 (the volts the motor driver held over the interval [(k-1) T, k T) that
    ends at this sample, after the firmware's saturation and watchdog; 0 at k = 0).  The
    rig's own record of what drove it: a host cannot know it from what it sent, since a
    command that reaches the rig late is applied a sample later.
``COMMAND`` (0x02, host -> rig, 8 bytes)
    seq u32 (the sample this command answers), volts f32.  The firmware applies it over
    sample k only while 0 <= k - seq <= ``max_command_age`` (by its own sample counter: the
    last word on a command's age, whatever the link and the host's lag did to it), else 0 V.

:class:`FrameDecoder` is a streaming parser: it accepts arbitrary chunks, resynchronises on
the sync word after garbage, and counts CRC errors, dropped bytes and unknown types instead
of raising.  :class:`RigEmulator` is the arm behind the protocol: the scenario's plant
stepped at the sample time, its encoder and strain gauge quantised into frames, and the
firmware's own safety (saturation, non-finite refusal, command watchdog).
"""

from __future__ import annotations

import binascii
from dataclasses import dataclass
import math
import select
import socket
import struct
import time
from typing import Any, Callable

import numpy as np

from flexarm_core.errors import ConfigError
from flexarm_core.safety import CommandGuard
from flexarm_core.validate import non_negative_int, positive

SYNC = b'\xf1\xa5'
SAMPLE = 0x01
COMMAND = 0x02
_SAMPLE = struct.Struct('<IiiBf')
_COMMAND = struct.Struct('<If')
_LENGTHS = {SAMPLE: _SAMPLE.size, COMMAND: _COMMAND.size}
FLAG_WATCHDOG = 0x01
FLAG_SATURATED = 0x02
FLAG_STALE = 0x04
MICROVOLT = 1e-6


def crc16(data: bytes) -> int:
    """CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF): the standard library's ``crc_hqx``."""
    return binascii.crc_hqx(data, 0xFFFF)


def _frame(kind: int, payload: bytes) -> bytes:
    body = bytes((kind, len(payload))) + payload
    return SYNC + body + struct.pack('<H', crc16(body))


@dataclass(frozen=True)
class Sample:
    """A decoded SAMPLE frame (raw units: counts, microvolts, volts)."""

    seq: int
    encoder: int
    gauge_uv: int
    flags: int = 0
    applied: float = 0.0


@dataclass(frozen=True)
class Command:
    """A decoded COMMAND frame."""

    seq: int
    volts: float


def encode_sample(s: Sample) -> bytes:
    """The bytes of a SAMPLE frame."""
    return _frame(SAMPLE, _SAMPLE.pack(s.seq & 0xFFFFFFFF, s.encoder, s.gauge_uv, s.flags,
                                       s.applied))


def encode_command(seq: int, volts: float) -> bytes:
    """The bytes of a COMMAND frame (``volts`` must be finite: the host refuses NaN first)."""
    if not math.isfinite(volts):
        raise ConfigError(f'must be finite, got {volts!r}', None, 'command.volts')
    return _frame(COMMAND, _COMMAND.pack(seq & 0xFFFFFFFF, volts))


class FrameDecoder:
    """Streaming decoder: ``feed(chunk) -> [Sample | Command, ...]``.

    Attributes
    ----------
    crc_errors, dropped_bytes, unknown_types : int
        Counts of what was discarded (a frame whose CRC fails is skipped from its sync word
        on, so a frame hidden behind corrupted bytes is still found).
    """

    def __init__(self) -> None:
        self.buf = bytearray()
        self.crc_errors = 0
        self.dropped_bytes = 0
        self.unknown_types = 0

    def feed(self, chunk: bytes) -> list[Any]:
        """Add bytes; return the complete, valid frames they finish."""
        self.buf += chunk
        out: list[Any] = []
        buf = self.buf
        while True:
            i = buf.find(SYNC)
            if i < 0:
                keep = 1 if buf[-1:] == SYNC[:1] else 0
                self.dropped_bytes += len(buf) - keep
                del buf[:len(buf) - keep]
                break
            if i:
                self.dropped_bytes += i
                del buf[:i]
            if len(buf) < 4:
                break
            kind, length = buf[2], buf[3]
            if _LENGTHS.get(kind) != length:
                self.unknown_types += 1
                self.dropped_bytes += 2
                del buf[:2]
                continue
            end = 4 + length + 2
            if len(buf) < end:
                break
            body = bytes(buf[2:4 + length])
            (crc,) = struct.unpack_from('<H', buf, 4 + length)
            if crc != crc16(body):
                self.crc_errors += 1
                self.dropped_bytes += 2
                del buf[:2]
                continue
            payload = body[2:]
            if kind == SAMPLE:
                out.append(Sample(*_SAMPLE.unpack(payload)))
            else:
                out.append(Command(*_COMMAND.unpack(payload)))
            del buf[:end]
        return out

    def counters(self) -> dict[str, int]:
        """What was discarded so far."""
        return {'crc_errors': self.crc_errors, 'dropped_bytes': self.dropped_bytes,
                'unknown_types': self.unknown_types}


class SeqTracker:
    """Sample-sequence bookkeeping of the link.

    Counts the SAMPLE frames lost between the ones received (sequence gaps), and the
    ones that came again or out of order (u32 counters wrap).
    """

    def __init__(self) -> None:
        self.last: int | None = None
        self.lost = 0
        self.out_of_order = 0

    def update(self, seq: int) -> int:
        """Register ``seq``; returns how many frames were lost just before it."""
        if self.last is None:
            self.last = seq
            return 0
        gap = (seq - self.last) & 0xFFFFFFFF
        if gap == 0 or gap > 0x7FFFFFFF:
            self.out_of_order += 1
            return 0
        self.last = seq
        self.lost += gap - 1
        return gap - 1


class RigEmulator:
    """The arm of a scenario behind the byte protocol.

    Parameters
    ----------
    scenario : flexarm_core.scenario.Scenario
        Platform, model, payload, sample time, noise and seed.
    watchdog : float
        Firmware watchdog (s): no valid command for this long -> 0 V (flag bit 0).
    max_command_age : int
        Oldest command applied (samples between the one it answers and the present one);
        an older one, or one answering a sample not sent yet, gives 0 V (flag bit 2,
        counted in ``stale``).
    """

    def __init__(self, scenario: Any, watchdog: float = 0.05, max_command_age: int = 3) -> None:
        from flexarm_core.simulation import BatchPlant
        self.scenario = scenario
        self.dt = float(scenario.sample_time)
        self.watchdog = positive(watchdog, 'watchdog')
        self.max_command_age = non_negative_int(max_command_age, 'max_command_age')
        self.stale = 0                   # samples at 0 V because the command was too old
        self.plant = scenario.build_plant()
        self.stepper = BatchPlant([self.plant], 1, self.dt)
        self.sensors = scenario.sensors()
        self.resolution = float(scenario.platform.sensors.encoder_resolution)
        if not self.resolution > 0:
            raise ConfigError('must be > 0 for a rig (counts)', scenario.source,
                              'sensors.encoder_resolution')
        self.rng = np.random.default_rng(scenario.seed)
        self.guard = CommandGuard(scenario.platform.actuator.v_max)
        ref = scenario.build_reference()
        self.x = self.plant.initial_state(ref.start)[None, :]
        self.k = 0
        self.command: float | None = None
        self.command_seq = -1            # the sample the command in force answered
        self.applied = 0.0               # the volts held over the last sample interval
        self.last_command_wall = -math.inf
        self.log: dict[str, list[float]] = {'t': [], 'theta_m': [], 'theta_t': [],
                                            'g_coup': [], 'command': [], 'lag': []}

    def sample_frame(self, now: float | None = None) -> bytes:
        """The SAMPLE frame of sample k (the state at wall time ``now``, monotonic s)."""
        y = self.stepper.output(self.x, np.zeros((1, 2)))
        self._y = y
        theta_m, raw, _ = self.sensors.sample(y, 2, self.rng)
        counts = int(round(float(theta_m[0]) / self.resolution))
        flags = FLAG_WATCHDOG if self._stale(now) else 0
        if self._too_old:
            flags |= FLAG_STALE
        return encode_sample(Sample(self.k, counts, int(round(float(raw[0]) / MICROVOLT)),
                                    flags, self.applied))

    def receive(self, frames: list[Any], now: float) -> None:
        """Take the newest COMMAND among ``frames`` (others ignored)."""
        for f in frames:
            if isinstance(f, Command):
                self.command = f.volts
                self.command_seq = f.seq
                self.last_command_wall = now

    def _stale(self, now: float | None = None) -> bool:
        now = time.monotonic() if now is None else now
        return now - self.last_command_wall > self.watchdog

    _too_old = False                     # the last step refused the command by its age

    def step(self, now: float | None = None) -> float:
        """Advance one sample with the command in force; returns the applied volts."""
        age = self.k - self.command_seq
        self._too_old = False
        if self._stale(now):
            if self.command is not None:
                self.guard.watchdog_fault(self.watchdog)
            v = 0.0
        elif not 0 <= age <= self.max_command_age:
            self._too_old = True         # the host's answer came too late (or too early)
            self.stale += 1
            v = 0.0
        else:
            v = self.guard.apply(self.command)
        self.x = self.stepper.step(self.x, np.array([[v, 0.0]]))
        self.applied = float(v)          # reported in the next SAMPLE frame
        y = self._y
        # lag: samples between this one and the one the command in force answered (0 when
        # the host answers each sample within its period; -1 before any command)
        lag = self.k - self.command_seq if self.command_seq >= 0 else -1
        for key, val in (('t', self.k * self.dt), ('theta_m', y[0, 0]), ('theta_t', y[0, 1]),
                         ('g_coup', y[0, 2]), ('command', v), ('lag', lag)):
            self.log[key].append(float(val))
        self.k += 1
        return v

    def save(self, path: str) -> None:
        """Write the emulator's ground truth (npz) and its safety counters."""
        np.savez(path, **{k: np.asarray(v) for k, v in self.log.items()},
                 **{f'guard_{k}': v for k, v in self.guard.counters().items()},
                 stale=self.stale, max_command_age=self.max_command_age)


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
