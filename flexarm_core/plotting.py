"""PNG plots of simulation results (matplotlib, Agg backend)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np


def _plt() -> Any:
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    return plt


def plot_result(result: Any, path: str | Path, title: str = '', run: int = 0) -> Path:
    """Plot angles, deflection, coupling torque and command of run ``run`` to ``path``."""
    plt = _plt()
    t = result.t
    out = result.outputs
    fig, axes = plt.subplots(4, 1, figsize=(8, 9), sharex=True)
    ax = axes[0]
    ax.plot(t, result.reference[:, 0], 'k--', lw=1, label='reference (tip)')
    if np.isfinite(result.motor_reference[run]).any():
        ax.plot(t, result.motor_reference[run], ':', color='tab:gray', label='motor reference')
    ax.plot(t, out['theta_m'][run], label='motor angle')
    ax.plot(t, out['theta_t'][run], label='tip angle')
    ax.set_ylabel('angle (rad)')
    ax.legend(loc='lower right', fontsize=8)
    axes[1].plot(t, out['theta_t'][run] - out['theta_m'][run], color='tab:purple')
    axes[1].set_ylabel('deflection\n$\\theta_t-\\theta_m$ (rad)')
    axes[2].plot(t, result.measured_g_coup[run], lw=0.8, label='measured')
    axes[2].plot(t, out['g_coup'][run], lw=1, label='true')
    axes[2].set_ylabel('coupling torque (N m)')
    axes[2].legend(loc='upper right', fontsize=8)
    axes[3].plot(t, result.command[run], color='tab:red')
    axes[3].set_ylabel('command (V)')
    axes[3].set_xlabel('time (s)')
    for a in axes:
        a.grid(True, alpha=0.3)
    info = result.info
    fig.suptitle(title or f"{info.get('platform', '')} {info.get('model', '')}, "
                 f"{info.get('controller', '')}, payload {info.get('payload', 0) * 1e3:.2f} g")
    fig.tight_layout()
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(p, dpi=100)
    plt.close(fig)
    return p
