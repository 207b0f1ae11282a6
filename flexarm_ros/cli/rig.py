"""``flexarm rig-emulator``: the arm of a scenario behind the rig's byte protocol.

Serves one host (``hardware_bridge``) on a TCP port or on a pseudo-terminal (a serial line
as the real rig's USB adapter gives), in real time, and writes its ground truth at the end.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path
import signal
import socket
import sys
from typing import Any

from flexarm_core.rig.emulator import RigEmulator
from flexarm_core.rig.server import serve
from flexarm_core.scenario import load_scenario


def _run(args: argparse.Namespace) -> int:
    sc = load_scenario(args.scenario, args.set)
    emu = RigEmulator(sc, watchdog=args.watchdog, max_command_age=args.max_command_age)
    stop = {'flag': False}

    def on_signal(_sig: int, _frm: Any) -> None:
        stop['flag'] = True
    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)

    def announce(where: str) -> None:
        print(where, flush=True)
        if args.port_file:
            tmp = Path(str(args.port_file) + '.tmp')
            tmp.write_text(where + '\n')
            tmp.replace(args.port_file)        # atomic: a reader never sees half a name

    try:
        if args.pty:
            import tty
            master, slave = os.openpty()
            tty.setraw(slave)
            announce(os.ttyname(slave))
            counters = serve(emu, master, args.duration, lambda: stop['flag'])
            os.close(slave)
            os.close(master)
        else:
            srv = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
            srv.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            srv.bind(('127.0.0.1', args.tcp))
            srv.listen(1)
            announce(f'tcp://127.0.0.1:{srv.getsockname()[1]}')
            srv.settimeout(0.2)
            conn = None
            while conn is None and not stop['flag']:
                try:
                    conn, _ = srv.accept()
                except socket.timeout:
                    continue
            counters = {}
            if conn is not None:
                conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
                counters = serve(emu, conn, args.duration, lambda: stop['flag'])
                conn.close()
            srv.close()
    finally:
        if args.record:
            emu.save(args.record)
    print(f'rig emulator: {emu.k} samples, guard {emu.guard.counters()}, '
          f'link {counters}', file=sys.stderr)
    return 0


def register(sub: Any) -> None:
    """Add ``rig-emulator`` to the ``flexarm`` parser."""
    p = sub.add_parser('rig-emulator', help='emulate the rig behind its byte protocol '
                       '(for hardware_bridge)')
    p.add_argument('scenario', nargs='?', default=None, help='scenario YAML')
    p.add_argument('--set', action='append', default=[], metavar='KEY=VALUE')
    where = p.add_mutually_exclusive_group()
    where.add_argument('--tcp', type=int, default=0,
                       help='TCP port on 127.0.0.1 (0 = any free one; default)')
    where.add_argument('--pty', action='store_true', help='serve on a pseudo-terminal')
    p.add_argument('--port-file', help='write the address (tcp://... or /dev/pts/N) here')
    p.add_argument('--duration', type=float, default=0.0,
                   help='samples to run, in s (0 = until the host disconnects or SIGINT)')
    p.add_argument('--watchdog', type=float, default=0.05,
                   help='firmware watchdog (s): no command for this long -> 0 V')
    p.add_argument('--max-command-age', type=int, default=3,
                   help='firmware age rule: a command answering a sample more than this many '
                   'samples before the present one is not applied (0 V, flag bit 2)')
    p.add_argument('--record', help='write the ground truth (npz) here at the end')
    p.set_defaults(func=_run)
