"""PNG plots of simulation results (matplotlib, Agg backend)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from flexarm_core.trajectory import (ArmLimits, delta_lower_bounds, PolynomialTrajectory,
                                     voltage)


def pyplot() -> Any:
    """matplotlib.pyplot on the Agg backend (imported on first use: no display needed)."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    return plt


def save_figure(fig: Any, path: str | Path) -> None:
    """Write ``fig`` as a PNG without a timestamp or version: regenerated files are identical."""
    fig.savefig(path, dpi=100, metadata={'Software': None})


def plot_result(result: Any, path: str | Path, title: str = '', run: int = 0) -> Path:
    """Plot angles, deflection, coupling torque and command of run ``run`` to ``path``."""
    plt = pyplot()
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


def plot_region(reg: Any, path: str, title: str) -> None:
    """Feasibility region with the kinematic bounds and the command bound (Fig. 3.7)."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(8, 5))
    bb = 4 * reg.theta_f / reg.t_f ** 2
    al = np.linspace(bb * 1.02, max(reg.alpha_high, reg.limits.alpha_material) * 1.05, 300)
    names = list(delta_lower_bounds(al[-1], reg.theta_f, reg.t_f))
    for name in names:
        vals = [delta_lower_bounds(a, reg.theta_f, reg.t_f).get(name, np.nan) for a in al]
        ax.plot(al, vals, lw=1, label=name)
    ra = [r.alpha for r in reg.rows]
    ax.fill_between(ra, [r.delta_min for r in reg.rows], [r.delta_max for r in reg.rows],
                    color='tab:green', alpha=0.3, label='feasible region')
    ax.plot(ra, [r.delta_max for r in reg.rows], 'k-', lw=2, label='(3.27) command budget Vt')
    ax.axvline(bb, color='gray', ls=':', label='(3.23) bang-bang asymptote')
    ax.axvline(reg.limits.alpha_material, color='tab:red', ls='--',
               label='(3.26) material limit')
    for (a, d), lab in ((reg.corner_low(), 'min accel'), (reg.corner_high(), 'max accel')):
        ax.plot(a, d, 'o', color='k')
        ax.annotate(f'{lab}\n({a:.2f}, {d:.0f})', (a, d), textcoords='offset points',
                    xytext=(5, 5), fontsize=8)
    ax.set_ylim(0, 1.5 * max(r.delta_max for r in reg.rows))
    ax.set_xlabel(r'$\alpha_M$ (rad/s$^2$)')
    ax.set_ylabel(r'$\delta_M$ (rad/s$^4$)')
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, loc='upper right')
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def plot_trajectory(traj: PolynomialTrajectory, lim: ArmLimits, path: str, title: str
                    ) -> None:
    """Position..snap and the command (3.27) along the trajectory (Figs. 3.8-3.12)."""
    plt = pyplot()
    t = np.linspace(traj.t0, traj.end_time, 2000)
    d = traj.derivatives(t)
    labels = ['position (rad)', 'velocity (rad/s)', 'acceleration (rad/s$^2$)',
              'jerk (rad/s$^3$)', 'snap (rad/s$^4$)']
    fig, axes = plt.subplots(6, 1, figsize=(8, 11), sharex=True)
    for k in range(5):
        axes[k].plot(t, d[:, k])
        axes[k].set_ylabel(labels[k], fontsize=8)
    axes[5].plot(t, voltage(traj, lim, t), color='tab:red')
    axes[5].axhline(lim.vt, color='k', ls=':', lw=1)
    axes[5].axhline(-lim.vt, color='k', ls=':', lw=1)
    axes[5].set_ylabel('V (3.27) (V)', fontsize=8)
    axes[5].set_xlabel('time (s)')
    for ax in axes:
        ax.grid(True, alpha=0.3)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def animate_beams(panels: list[dict[str, Any]], length: float, path: str | Path,
                  fps: float = 20.0, t_end: float | None = None) -> Path:
    """Write a GIF of deflected beams side by side, one panel per run.

    Parameters
    ----------
    panels : list of dict
        One per run: ``title`` (str), ``t`` (s, shape (N,)), ``theta_m`` and ``theta_t``
        (rad, shape (N,)), optionally ``reference`` (the tip reference, rad, shape (N,):
        drawn as a grey ghost) and ``payload`` (kg, printed).
    length : float
        Link length (m).
    path : str or Path
        The GIF to write.
    fps : float
        Frames per second of the animation, which plays in real time.
    t_end : float, optional
        Last time shown (s); default the shortest run's end.

    Returns
    -------
    Path
        ``path``.
    """
    from matplotlib.animation import FuncAnimation, PillowWriter

    from flexarm_core.beam import beam_points
    plt = pyplot()
    end = min(float(p['t'][-1]) for p in panels) if t_end is None else float(t_end)
    times = np.arange(0.0, end + 1e-9, 1.0 / fps)
    fig, axes = plt.subplots(1, len(panels), figsize=(3.2 * len(panels), 3.0), dpi=80,
                             squeeze=False)
    artists = []
    for ax, p in zip(axes[0], panels):
        ax.set_xlim(-0.45 * length, 1.15 * length)
        ax.set_ylim(-0.2 * length, 1.15 * length)
        ax.set_aspect('equal')
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_title(p['title'], fontsize=9)
        ghost, = ax.plot([], [], color='0.75', lw=1.0, ls='--')
        beam, = ax.plot([], [], color='tab:blue', lw=2.5)
        tip, = ax.plot([], [], 'o', color='tab:red', ms=7)
        ax.plot([0.0], [0.0], 's', color='0.2', ms=9)          # the motor hub
        mass = p.get('payload')
        label = f'payload {mass * 1e3:.0f} g, ' if mass is not None else ''
        text = ax.text(0.02, 0.02, '', transform=ax.transAxes, fontsize=8)
        artists.append((p, ghost, beam, tip, text, label))
    fig.tight_layout()

    def draw(k: int) -> list[Any]:
        out = []
        for p, ghost, beam, tip, text, label in artists:
            t = times[k]
            th_m = float(np.interp(t, p['t'], p['theta_m']))
            th_t = float(np.interp(t, p['t'], p['theta_t']))
            xy = beam_points(th_m, th_t, length)
            beam.set_data(xy[:, 0], xy[:, 1])
            tip.set_data([xy[-1, 0]], [xy[-1, 1]])
            if 'reference' in p:
                r = float(np.interp(t, p['t'], p['reference']))
                ghost.set_data([0.0, length * np.cos(r)], [0.0, length * np.sin(r)])
            text.set_text(f'{label}t = {t:4.2f} s, tip {th_t:+.3f} rad')
            out += [ghost, beam, tip, text]
        return out

    anim = FuncAnimation(fig, draw, frames=len(times), blit=False)
    anim.save(str(path), writer=PillowWriter(fps=fps))
    plt.close(fig)
    return Path(path)
