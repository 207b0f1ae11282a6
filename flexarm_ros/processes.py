"""Starting and stopping node processes (``flexarm demo``, the tests of the graph)."""

from __future__ import annotations

from pathlib import Path
import signal
import subprocess
import sys
from typing import Sequence


def start_node(env: dict[str, str], node: str, params: Sequence[str] = (),
               namespace: str = '/flexarm', params_file: str | Path | None = None,
               quiet: bool = True) -> subprocess.Popen:
    """``flexarm run NODE --ros-args -r __ns:=NS [--params-file F] -p k:=v ...``."""
    cmd = [sys.executable, '-m', 'flexarm_ros.cli', 'run', node, '--ros-args', '-r',
           f'__ns:={namespace}']
    if params_file:
        cmd += ['--params-file', str(params_file)]
    for p in params:
        cmd += ['-p', p]
    out = subprocess.DEVNULL if quiet else None
    return subprocess.Popen(cmd, env=env, stdout=out, stderr=out)


def stop_all(procs: Sequence[subprocess.Popen], timeout: float = 15.0) -> None:
    """SIGINT every running process (nodes shut down cleanly), SIGKILL the stubborn ones."""
    for p in procs:
        if p.poll() is None:
            p.send_signal(signal.SIGINT)
    for p in procs:
        try:
            p.wait(timeout)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()
