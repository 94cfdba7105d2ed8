"""Poses: yaw-only rotations, the upright projection of a 3-D pose, the centroid alignment, the
yaw-only least-squares fit and the hypotheses turned from the RANSAC poses."""

from __future__ import annotations

import numpy as np

from ..pointcloud import transform_points
from .config import RegistrationConfig


def yaw_matrix(theta: float) -> np.ndarray:
    c, s = np.cos(theta), np.sin(theta)
    r = np.eye(4)
    r[:2, :2] = [[c, -s], [s, c]]
    return r


def about(point: np.ndarray, transform: np.ndarray) -> np.ndarray:
    """``transform`` (4x4) applied about ``point`` instead of the origin."""
    fwd, back = np.eye(4), np.eye(4)
    fwd[:3, 3], back[:3, 3] = point, -np.asarray(point)
    return fwd @ transform @ back


def upright_projection(transform: np.ndarray, centre: np.ndarray) -> np.ndarray:
    """The yaw-only transform closest to ``transform`` (rotation projected onto rotations about
    z, least squares) that moves ``centre`` where ``transform`` moves it."""
    r = np.asarray(transform)[:3, :3]
    t = yaw_matrix(float(np.arctan2(r[1, 0] - r[0, 1], r[0, 0] + r[1, 1])))
    t[:3, 3] = transform_points(np.asarray(centre)[None], transform)[0] - t[:3, :3] @ centre
    return t


def centroid_alignment(source: np.ndarray, target: np.ndarray) -> np.ndarray:
    t = np.eye(4)
    t[:3, 3] = target.mean(axis=0) - source.mean(axis=0)
    return t


def fit_yaw(src: np.ndarray, dst: np.ndarray, *, scaling: bool = False) -> np.ndarray:
    """Least-squares yaw-about-z rotation + translation (+ uniform scale if ``scaling``)
    mapping ``src`` onto ``dst``: a 2-D Kabsch on the xy components, Umeyama's scale."""
    cs, cd = src.mean(axis=0), dst.mean(axis=0)
    p, q = src - cs, dst - cd
    dot = np.sum(p[:, 0] * q[:, 0] + p[:, 1] * q[:, 1])
    cross = np.sum(p[:, 0] * q[:, 1] - p[:, 1] * q[:, 0])
    theta = np.arctan2(cross, dot)
    t = yaw_matrix(theta)
    if scaling:
        den = float(np.sum(p * p))
        if den > 1e-12:
            # maximise sum q . (s R p): s = (cos*dot + sin*cross + sum pz qz) / |p|^2
            num = np.cos(theta) * dot + np.sin(theta) * cross + float(np.sum(p[:, 2] * q[:, 2]))
            if num > 0:
                t[:3, :3] *= num / den
    t[:3, 3] = cd - t[:3, :3] @ cs
    return t


def pose_hypotheses(source: np.ndarray, starts: list[np.ndarray], cfg: RegistrationConfig) -> list[tuple[np.ndarray, bool]]:
    """``(transform, upright)`` candidates from the RANSAC poses: each pose (3-D, or yaw-only with
    ``upright``), its yaw-only projection (``project_upright``; the 3-D pose kept too with
    ``keep_full``) and ``yaw_flips - 1`` turns of that about the vertical through its centroid."""
    centre = source.mean(axis=0)
    out: list[tuple[np.ndarray, bool]] = []
    for t in starts:
        bases = [(t, cfg.upright)]
        if cfg.project_upright and not cfg.upright:
            up = (upright_projection(t, centre), True)
            bases = [bases[0], up] if cfg.keep_full else [up]
        for base, up in bases:
            out.append((base, up))
            if cfg.yaw_flips > 1 and up:
                m = transform_points(centre[None], base)[0]
                for k in range(1, cfg.yaw_flips):
                    out.append((about(m, yaw_matrix(2.0 * np.pi * k / cfg.yaw_flips)) @ base, True))
    return out
