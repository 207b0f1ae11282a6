"""The deflected beam's shape, for display: the link as a chain of rigid segments.

The single-mass model (2.35)-(2.42) treats the link as a massless cantilever clamped at the
hub and loaded at the tip, so its deflected shape is the static shape of that cantilever,
whose slope along the beam is ``w'(xi) ∝ 2 xi - xi^2`` (``xi = s / L``, 0 at the clamped
hub).  The beam is drawn, and described in the URDF (:func:`urdf`), as ``n`` rigid segments
of length ``L / n``: segment i points at ``theta_m + kappa (2 xi_i - xi_i^2)`` at its
midpoint ``xi_i = (i + 1/2) / n``, inextensible as the beam is, with the one bend amplitude
``kappa`` for which the line from the hub to the chain's end points at the tip angle
theta_t (the thesis' tip angle is the angle of that line, 2.37).  So the tip drawn is at
angle theta_t exactly, at a distance from the hub a little under L (the chord of a bent
inextensible beam: ``L (1 - O(e^2))`` for a deflection ``e = theta_t - theta_m``).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

SEGMENTS = 10
"""Rigid segments of the drawn beam and of the URDF."""


def _weights(segments: int) -> NDArray[np.float64]:
    n = int(segments)
    if n < 1:
        raise ValueError(f'segments must be >= 1, got {segments}')
    xi = (np.arange(n) + 0.5) / n
    return 2.0 * xi - xi ** 2


def segment_angles(theta_m: ArrayLike, theta_t: ArrayLike,
                   segments: int = SEGMENTS) -> NDArray[np.float64]:
    """Absolute angle of each segment (rad), hub first.

    Parameters
    ----------
    theta_m, theta_t : array_like, shape (...)
        Motor (hub) angle and tip angle (rad), broadcast together; the deflection
        ``theta_t - theta_m`` within +-1 rad.
    segments : int
        Rigid segments, >= 1.

    Returns
    -------
    ndarray, shape (..., segments)
        ``theta_m + kappa c_i`` with the cantilever's slope weights ``c_i`` and ``kappa``
        such that the chain's end lies on the ray at ``theta_t`` (Newton's method on the
        end's angle, to 1e-13 rad).
    """
    c = _weights(segments)
    m, t = np.broadcast_arrays(np.asarray(theta_m, dtype=float),
                               np.asarray(theta_t, dtype=float))
    e = t - m
    if np.any(np.abs(e) > 1.0):
        raise ValueError(f'deflection theta_t - theta_m must be within +-1 rad, got '
                         f'{float(np.max(np.abs(e))):.6g}')
    kappa = e[..., None] / np.mean(c)          # the small-deflection answer, to start
    for _ in range(50):
        s = np.sum(np.sin(kappa * c), axis=-1, keepdims=True)
        co = np.sum(np.cos(kappa * c), axis=-1, keepdims=True)
        ds = np.sum(c * np.cos(kappa * c), axis=-1, keepdims=True)
        dc = -np.sum(c * np.sin(kappa * c), axis=-1, keepdims=True)
        angle = np.arctan2(s, co)
        slope = (co * ds - s * dc) / (s * s + co * co)
        step = (angle - e[..., None]) / slope
        kappa = kappa - step
        if np.all(np.abs(step) < 1e-15):
            break
    return m[..., None] + kappa * c


def beam_points(theta_m: ArrayLike, theta_t: ArrayLike, length: float,
                segments: int = SEGMENTS) -> NDArray[np.float64]:
    """The chain's joints in the base frame (m): the hub first, the tip last.

    Parameters
    ----------
    theta_m, theta_t : array_like, shape (...)
        Motor (hub) angle and tip angle (rad).
    length : float
        Link length L (m), > 0.
    segments : int
        Rigid segments, >= 1.

    Returns
    -------
    ndarray, shape (..., segments + 1, 2)
        x, y of the hub and of each segment's end; the last point lies on the ray at
        theta_t.
    """
    if not length > 0:
        raise ValueError(f'length must be > 0 m, got {length}')
    psi = segment_angles(theta_m, theta_t, segments)
    seg = length / psi.shape[-1]
    steps = np.stack((np.cos(psi), np.sin(psi)), axis=-1) * seg
    start = np.zeros(steps.shape[:-2] + (1, 2))
    return np.concatenate((start, np.cumsum(steps, axis=-2)), axis=-2)


def joint_positions(theta_m: ArrayLike, theta_t: ArrayLike,
                    segments: int = SEGMENTS) -> NDArray[np.float64]:
    """The URDF's joint angles (rad): ``motor``, then ``beam_1`` .. ``beam_n``.

    Returns
    -------
    ndarray, shape (..., segments + 1)
        The motor angle, then each segment's angle relative to the one before it (the
        first relative to the hub).
    """
    psi = segment_angles(theta_m, theta_t, segments)
    m = np.asarray(theta_m, dtype=float)
    m = np.broadcast_to(m, psi.shape[:-1])[..., None]
    rel = np.diff(np.concatenate((m, psi), axis=-1), axis=-1)
    return np.concatenate((m, rel), axis=-1)


def joint_names(segments: int = SEGMENTS) -> list[str]:
    """The URDF's joint names, in the order of :func:`joint_positions`."""
    return ['motor'] + [f'beam_{i + 1}' for i in range(int(segments))]


def urdf(length: float, segments: int = SEGMENTS, name: str = 'flexarm',
         base_frame: str = 'flexarm_base', hub_radius: float = 0.03,
         beam_radius: float = 0.004, payload_radius: float = 0.02, comment: str = '') -> str:
    """The arm as a URDF: base, the motor joint, the beam's segments, the payload.

    ``base_frame`` -> (``motor``, revolute about z) -> ``hub`` -> (``beam_1``) ->
    ``beam_link_1`` -> ... -> ``beam_link_n`` -> (fixed) -> ``tip``: each beam link a
    cylinder of ``length / segments`` along its x axis, each ``beam_i`` joint at the end
    of the link before it (the first at the hub), the tip at the end of the last.  Angles
    from :func:`joint_positions` put the ``tip`` frame at the end of :func:`beam_points`.
    """
    n = int(segments)
    seg = float(length) / n
    out = ['<?xml version="1.0"?>'] + ([f'<!-- {comment} -->'] if comment else []) + [
           f'<robot name="{name}">',
           f'  <link name="{base_frame}"/>',
           '  <link name="hub">',
           f'    <visual><geometry><cylinder radius="{hub_radius:g}" length="0.04"/>'
           '</geometry></visual>',
           '  </link>',
           f'  <joint name="motor" type="continuous"><parent link="{base_frame}"/>'
           '<child link="hub"/><origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>'
           '</joint>']
    parent, at = 'hub', 0.0
    for i in range(1, n + 1):
        link = f'beam_link_{i}'
        out += [f'  <link name="{link}">',
                f'    <visual><origin xyz="{seg / 2:.12g} 0 0" rpy="0 1.5707963267948966 0"/>'
                f'<geometry><cylinder radius="{beam_radius:g}" length="{seg:.12g}"/>'
                '</geometry></visual>',
                '  </link>',
                f'  <joint name="beam_{i}" type="revolute"><parent link="{parent}"/>'
                f'<child link="{link}"/><origin xyz="{at:.12g} 0 0" rpy="0 0 0"/>'
                '<axis xyz="0 0 1"/><limit lower="-1.5" upper="1.5" effort="0" '
                'velocity="100"/></joint>']
        parent, at = link, seg
    out += ['  <link name="tip">',
            f'    <visual><geometry><sphere radius="{payload_radius:g}"/></geometry></visual>',
            '  </link>',
            f'  <joint name="tip_fixed" type="fixed"><parent link="{parent}"/>'
            f'<child link="tip"/><origin xyz="{seg:.12g} 0 0" rpy="0 0 0"/></joint>',
            '</robot>']
    return '\n'.join(out) + '\n'
