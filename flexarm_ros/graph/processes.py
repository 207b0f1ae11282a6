"""Starting and stopping node processes (``flexarm demo``, the tests of the graph)."""

from __future__ import annotations

import contextlib
from pathlib import Path
import signal
import subprocess
import sys
from typing import Any, Iterator, Sequence

# where quiet processes write their output (the tests set it: a failing test shows the
# logs of the processes it started); None: discarded
LOG_DIR: Path | None = None


def popen(cmd: Sequence[str], env: dict[str, str], name: str, quiet: bool = True,
          **kwargs: Any) -> subprocess.Popen:
    """Start ``cmd``; when quiet, its output goes to ``LOG_DIR/<name>.log`` (or nowhere)."""
    if not quiet:
        return subprocess.Popen(list(cmd), env=env, **kwargs)
    if LOG_DIR is None:
        return subprocess.Popen(list(cmd), env=env, stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL, **kwargs)
    LOG_DIR.mkdir(parents=True, exist_ok=True)
    n = sum(1 for _ in LOG_DIR.glob(f'{name}*.log'))
    path = LOG_DIR / (f'{name}.log' if n == 0 else f'{name}-{n + 1}.log')
    with open(path, 'ab') as out:          # the child keeps its own descriptor
        return subprocess.Popen(list(cmd), env=env, stdout=out, stderr=subprocess.STDOUT,
                                **kwargs)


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
    return popen(cmd, env, node, quiet)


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


@contextlib.contextmanager
def busy_loops(n: int) -> Iterator[list[subprocess.Popen]]:
    """``n`` busy-looping processes (a core's worth of other work each), ended on exit."""
    loops = [subprocess.Popen([sys.executable, '-c', 'while True: pass']) for _ in range(n)]
    try:
        yield loops
    finally:
        for p in loops:
            p.kill()
            p.wait()
