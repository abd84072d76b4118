"""High-level gait geometry (Section IV-A): walking direction from consecutive rolling axes
(Eq. 29 and Eq. 30), the points ``p_k`` where consecutive rolling axes cross, their midpoints
(Eq. 31), step length and lateral offsets.

The rolling axis of step ``k`` is the instantaneous screw axis of the post-impact twist: direction
``w_k`` (world frame) through the new contact point ``c_k`` on the floor. Seen from above (Fig. 2)
the axes are lines in the floor plane; ``p_k`` is the crossing of the projections of the axes of
steps ``k`` and ``k + 1``. The 3D axes need not intersect; :func:`axis_crossings` also reports
their closest distance.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

__all__ = ["walking_direction_eq29", "walking_direction_eq30", "axis_crossings", "gait_geometry"]

E_Z = np.array([0.0, 0.0, 1.0])


def _unit(v, what: str) -> np.ndarray:
    n = np.linalg.norm(v)
    if not n > 1e-12:
        raise ValueError(f"{what} is zero: the walking direction is undefined")
    return v / n


def walking_direction_eq29(w_k, w_k1) -> np.ndarray:
    """Eq. (29): ``v = (w_k x e_z + w_{k+1} x e_z) / |...|``."""
    w_k, w_k1 = np.asarray(w_k, float), np.asarray(w_k1, float)
    return _unit(np.cross(w_k, E_Z) + np.cross(w_k1, E_Z), "w_k x e_z + w_k+1 x e_z")


def walking_direction_eq30(w_k, w_k1, *, k_is_right: bool = True) -> np.ndarray:
    """Eq. (30), for outward-bending contact trails: ``v = (w_k - w_{k+1}) / |...|``.

    The paper's ``k``-th impact is a right-foot impact (Fig. 2). The lateral rocking components of
    the two feet are mirrored, so for a pair that starts with a left-foot step the same geometry
    gives ``v = (w_{k+1} - w_k) / |...|``; ``k_is_right=False`` selects that reading."""
    w_k, w_k1 = np.asarray(w_k, float), np.asarray(w_k1, float)
    d = w_k - w_k1 if k_is_right else w_k1 - w_k
    return _unit(d, "w_k - w_k+1")


def axis_crossings(points, axes) -> tuple[np.ndarray, np.ndarray]:
    """Crossings ``p_k`` (floor plane) of consecutive rolling axes, and their 3D closest distance.

    ``points[k]``: a point on axis k (the contact point, 3D or floor xy); ``axes[k]``: its direction
    (3D). Returns ``p`` with shape (K-1, 2) and ``gap`` (K-1,) in metres; parallel projections give
    ``nan``.
    """
    P = np.asarray(points, float)
    A = np.asarray(axes, float)
    if P.shape[1] == 2:
        P = np.column_stack([P, np.zeros(len(P))])
    K = len(P)
    p = np.full((max(K - 1, 0), 2), np.nan)
    gap = np.full(max(K - 1, 0), np.nan)
    for k in range(K - 1):
        a, b = A[k][:2], A[k + 1][:2]
        M = np.column_stack([a, -b])
        if abs(np.linalg.det(M)) > 1e-12 * np.linalg.norm(a) * np.linalg.norm(b):
            s, _ = np.linalg.solve(M, P[k + 1][:2] - P[k][:2])
            p[k] = P[k][:2] + s * a
        n = np.cross(A[k], A[k + 1])
        if np.linalg.norm(n) > 1e-12:
            gap[k] = abs((P[k + 1] - P[k]) @ n) / np.linalg.norm(n)
    return p, gap


def gait_geometry(contacts, w_plus, *, feet=None, heading=None) -> pd.DataFrame:
    """Per-step gait geometry from the new contact points and post-impact rolling axes.

    ``contacts[k]`` (floor xy or 3D) and ``w_plus[k]`` (world angular velocity after impact k);
    ``feet[k]`` is the foot that step ``k`` stands on ("right" / "left"; default: alternating,
    starting with the right foot as in Fig. 2), used for the sign of Eq. 30.
    Row ``k`` holds the walking directions by Eq. 29 and Eq. 30 from steps ``k, k+1``, the crossing
    ``p_k``, the midpoint ``pbar_k = (p_k + p_{k-1}) / 2`` (Eq. 31), the longitudinal step length
    ``|pbar_k - pbar_{k-1}|`` and the lateral offset of ``p_k`` from the line through the midpoints
    along the mean walking direction. If ``heading`` (K-1, 2 or 3) is given, the angle errors of both
    estimates against it are added.
    """
    C = np.asarray(contacts, float)
    W = np.asarray(w_plus, float)
    if len(C) != len(W):
        raise ValueError(f"need one contact per rolling axis; got {len(C)} contacts, {len(W)} axes")
    K = len(C)
    if K < 2:
        raise ValueError(f"gait geometry needs at least 2 steps, got {K}")
    if feet is None:
        feet = ["right" if k % 2 == 0 else "left" for k in range(K)]
    if len(feet) != K or not set(feet) <= {"left", "right"}:
        raise ValueError(f"feet must list 'left'/'right' for each of the {K} steps, got {feet}")
    p, gap = axis_crossings(C, W)
    rows = []
    for k in range(K - 1):
        v29 = walking_direction_eq29(W[k], W[k + 1])
        v30 = walking_direction_eq30(W[k], W[k + 1], k_is_right=feet[k] == "right")
        rows.append(
            {
                "step": k,
                "foot": feet[k],
                "v29_x": v29[0],
                "v29_y": v29[1],
                "v30_x": v30[0],
                "v30_y": v30[1],
                "heading29_deg": np.degrees(np.arctan2(v29[1], v29[0])),
                "heading30_deg": np.degrees(np.arctan2(v30[1], v30[0])),
                "angle_29_30_deg": np.degrees(np.arccos(np.clip(v29 @ v30, -1, 1))),
                "p_x_m": p[k, 0],
                "p_y_m": p[k, 1],
                "axis_gap_m": gap[k],
            }
        )
    df = pd.DataFrame(rows)
    pb = np.full((len(df), 2), np.nan)
    pb[1:] = 0.5 * (p[1:] + p[:-1])
    df["pbar_x_m"], df["pbar_y_m"] = pb[:, 0], pb[:, 1]
    step = np.full(len(df), np.nan)
    step[2:] = np.linalg.norm(pb[2:] - pb[1:-1], axis=1)
    df["step_length_m"] = step
    vm = np.array([df["v29_x"].mean(), df["v29_y"].mean()])
    if np.linalg.norm(vm) > 0 and np.isfinite(pb[1:]).any():
        vm /= np.linalg.norm(vm)
        origin = np.nanmean(pb[1:], axis=0)
        rel = p - origin
        df["lateral_offset_m"] = rel[:, 0] * (-vm[1]) + rel[:, 1] * vm[0]
    if heading is not None:
        H = np.asarray(heading, float)[:, :2]
        if len(H) != len(df):
            raise ValueError(f"heading needs {len(df)} rows (one per pair of steps), got {len(H)}")
        Hn = H / np.linalg.norm(H, axis=1, keepdims=True)
        for tag in ("29", "30"):
            v = df[[f"v{tag}_x", f"v{tag}_y"]].to_numpy()
            cross = v[:, 0] * Hn[:, 1] - v[:, 1] * Hn[:, 0]
            df[f"err{tag}_deg"] = np.degrees(np.arctan2(cross, np.sum(v * Hn, axis=1)))
    return df
