"""The rig's byte protocol (no ROS): what ``hardware_bridge`` and the emulator speak.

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
import struct
from typing import Any

from flexarm_core.errors import ConfigError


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
