"""The rig behind its byte protocol: frames, the emulator, a server on a byte stream.

:mod:`~flexarm_core.rig.protocol` (frames, CRC, the streaming decoder, sequence tracking),
:mod:`~flexarm_core.rig.emulator` (the scenario's arm with the firmware's own safety),
:mod:`~flexarm_core.rig.server` (an emulator served in real time on a pty, serial line or
TCP connection).  Every name is importable from here too.
"""

from flexarm_core.rig.emulator import (RigEmulator)
from flexarm_core.rig.protocol import (COMMAND, Command, crc16, encode_command, encode_sample,
                                       FLAG_SATURATED, FLAG_STALE, FLAG_WATCHDOG, FrameDecoder,
                                       MICROVOLT, SAMPLE, Sample, SeqTracker, SYNC)
from flexarm_core.rig.server import (serve)

__all__ = [
    'COMMAND', 'Command', 'crc16', 'encode_command', 'encode_sample', 'FLAG_SATURATED',
    'FLAG_STALE', 'FLAG_WATCHDOG', 'FrameDecoder', 'MICROVOLT', 'RigEmulator', 'SAMPLE', 'Sample',
    'SeqTracker', 'serve', 'SYNC',
]
