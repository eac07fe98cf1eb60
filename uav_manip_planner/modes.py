"""Contact modes that grow polynomially with the number of contacts.

The report enumerates every combination of environment modes, 4^n for n
contacts (section 4.2), and lets the velocity problem (3.25) reject the ones
that admit no motion. Here the modes that admit a motion are read from the
contact velocities themselves, as Cheng et al.'s contact-mode enumeration
does: with v_c = G^T v (3.14), contact i's tangential and normal velocities
are t_i . v and n_i . v for two rows t_i, n_i of G^T, and the mode of (3.22)
a body twist v follows is fixed by their signs (n_i . v > 0 separate; = 0 and
t_i . v = 0 fixed, > 0 right-slide, < 0 left-slide; n_i . v < 0 is
penetration). The twists with one sign pattern are the faces of the
arrangement of the 2n planes {v : h . v = 0} through the origin of the
3-dimensional twist space, and every face but the origin touches a ray where
two planes meet. So the modes are found from the rays h_a x h_b and, around
each ray, the directions between and along the planes through it: O(n^2)
rays and O(n^3) directions in all, instead of 4^n combinations.

The velocity problem's margins (3.22 with strict inequalities made
``>= VELOCITY_MARGIN``) do not change which modes admit a motion: the
constraints are a cone, and a twist that meets the strict ones, scaled up,
meets the margins.
"""
from __future__ import annotations

import math
from typing import List, Sequence, Set, Tuple

import numpy as np

from .scenario import ENV_MODES

#: |h . u| below this (unit rows and directions) puts the direction u on the plane of row h.
ON_PLANE = 1e-7


def _planes(G: np.ndarray, n: int) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The distinct planes of the rows t_0, n_0, t_1, n_1, ... of G^T (the first 2n columns of G):
    (unit normals of the distinct planes (P, 3), for each row the index of its plane, and +-1 for a
    row that is the plane's normal or its opposite)."""
    H = G[:, :2 * n].T.astype(float)
    H = H / np.linalg.norm(H, axis=1, keepdims=True)
    first = np.argmax(np.abs(H) > 1e-12, axis=1)
    flip = np.where(H[np.arange(len(H)), first] < 0, -1, 1)
    canon = H * flip[:, None]
    seen: dict = {}
    index = np.array([seen.setdefault(row, len(seen)) for row in map(tuple, np.round(canon, 9).tolist())])
    keep = sorted(seen.values())
    first_row = {k: i for i, k in reversed(list(enumerate(index)))}
    planes = canon[[first_row[k] for k in keep]]
    return planes, index, flip


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise cross products of (k, 3) arrays (numpy's cross costs more on small arrays)."""
    return a[:, [1, 2, 0]] * b[:, [2, 0, 1]] - a[:, [2, 0, 1]] * b[:, [1, 2, 0]]


#: (a, b) of the eight faces around a ray on two planes.
_AROUND = np.array([(a, b) for a in (-1, 0, 1) for b in (-1, 0, 1) if a or b])


def _rays(P: np.ndarray) -> np.ndarray:
    """The unit directions where two of the planes meet, both ways, without repeats."""
    a, b = np.triu_indices(len(P), 1)
    c = _cross(P[a], P[b])
    norm = np.linalg.norm(c, axis=1)
    c = c[norm > 1e-9] / norm[norm > 1e-9, None]
    rays = np.vstack([c, -c])
    seen: dict = {}
    for i, row in enumerate(map(tuple, np.round(rays, 9).tolist())):
        seen.setdefault(row, i)
    return rays[sorted(seen.values())]


def _face_signs(P: np.ndarray) -> np.ndarray:
    """Sign vectors (-1, 0, 1 per plane) of every face of the arrangement but the origin.

    Each face has a ray u on its boundary. The faces around u: u itself, and u + eps (a d_p + b d_q)
    for the planes p, q through u (d_p = u x P_p lies in plane p), a, b in {-1, 0, 1}; for small eps
    a plane not through u keeps its sign at u, and plane p's sign is that of b P_p . d_q. A ray on more
    than two planes is walked around by angle (:func:`_signs_around`)."""
    U = _rays(P)
    if len(U) == 0:
        return np.zeros((0, len(P)), int)
    dots = U @ P.T
    through = np.abs(dots) < ON_PLANE
    base = np.where(through, 0, np.sign(dots)).astype(int)
    out = [base]
    generic = np.flatnonzero(through.sum(axis=1) == 2)
    if len(generic):
        pq = np.argsort(~through[generic], axis=1, kind="stable")[:, :2]
        u, p, q = U[generic], pq[:, 0], pq[:, 1]
        sp = np.sign(np.einsum("ij,ij->i", P[p], _cross(u, P[q]))).astype(int)  # P_p . d_q
        sq = np.sign(np.einsum("ij,ij->i", P[q], _cross(u, P[p]))).astype(int)  # P_q . d_p
        rows = np.arange(len(generic))
        S = np.repeat(base[generic][None], len(_AROUND), axis=0)
        S[:, rows, p] = _AROUND[:, 1:2] * sp
        S[:, rows, q] = _AROUND[:, 0:1] * sq
        out.append(S.reshape(-1, S.shape[-1]))
    for r in np.flatnonzero(through.sum(axis=1) > 2):
        out.extend(_signs_around(P, U[r], through[r], base[r]))
    return np.vstack(out)


def _signs_around(P: np.ndarray, u: np.ndarray, through: np.ndarray, base: np.ndarray) -> List[np.ndarray]:
    """Sign vectors of the faces around a ray u on three or more planes: the directions along each
    plane through u and between two neighbouring ones, by their angle in the tangent plane at u."""
    idx = np.flatnonzero(through)
    e1 = np.cross(u, [1.0, 0.0, 0.0] if abs(u[0]) < 0.9 else [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(u, e1)
    normals = P[idx] - np.outer(P[idx] @ u, u)  # each plane's normal within the tangent plane at u
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    gamma = np.arctan2(normals @ e2, normals @ e1)
    lines = np.unique(np.round(np.mod(gamma + 0.5 * math.pi, math.pi), 9))  # line angles in [0, pi)
    on_lines = np.sort(np.concatenate([lines, lines + math.pi]))
    between = 0.5 * (on_lines + np.roll(on_lines, -1))
    between[-1] += math.pi  # the gap that wraps around 2 pi
    out = []
    for beta in np.concatenate([on_lines, between]):
        t = normals @ (math.cos(beta) * e1 + math.sin(beta) * e2)
        s = base.copy()
        s[idx] = np.where(np.abs(t) < ON_PLANE, 0, np.sign(t)).astype(int)
        out.append(s)
    return out


#: Mode codes in ENV_MODES order: fixed, separate, right-slide, left-slide.
_CODE = {m: k for k, m in enumerate(ENV_MODES)}


def motion_modes(G: np.ndarray, n_env: int) -> Set[Tuple[str, ...]]:
    """Every environment mode (3.22) of n_env contacts, with G of (3.13) (environment contacts first),
    that some non-zero body twist follows: the faces of the contact velocity arrangement but the
    origin. Without contacts, the one empty mode."""
    if n_env == 0:
        return {()}
    P, index, flip = _planes(G, n_env)
    S = _face_signs(P)[:, index] * flip  # per row t_0, n_0, ...
    st, sn = S[:, 0::2], S[:, 1::2]
    S = S[np.all(sn >= 0, axis=1)]
    st, sn = S[:, 0::2], S[:, 1::2]
    code = np.where(sn > 0, _CODE["separate"],
                    np.where(st == 0, _CODE["fixed"], np.where(st > 0, _CODE["right-slide"], _CODE["left-slide"])))
    return {tuple(ENV_MODES[k] for k in row) for row in set(map(tuple, code.tolist()))}


def ordered(modes: Set[Tuple[str, ...]], allowed: Sequence[str] = ENV_MODES,
            require_contact: bool = False) -> List[Tuple[str, ...]]:
    """The modes that use only ``allowed`` environment modes (and, with ``require_contact``, keep some
    contact), in the order of the report's enumeration (lexicographic in ENV_MODES order)."""
    rank = {m: k for k, m in enumerate(ENV_MODES)}
    keep = [m for m in modes if all(x in allowed for x in m) and
            not (require_contact and m and all(x == "separate" for x in m))]
    return sorted(keep, key=lambda m: tuple(rank[x] for x in m))
