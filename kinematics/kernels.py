"""Compiled numeric kernels: F, E_k and fused solve-and-measure routines, cached on disk.

From a :class:`~kinematics.symbolic.SymbolicModel` this module writes a Python module
(sympy ``cse``, a stable printer, sorted symbols, a banner naming the generator and the
robot file) whose functions are compiled by numba with ``cache=True``:

- ``f_eval(x, f)`` and ``fj_eval(x, f, J)``: F (n_eq,) and the non-zero entries of
  E_k (n_eq, n_x) at one state (``J``'s structural zeros are never written);
- ``solve(target, guess, params, x_out, info, mode) -> status``: for mode ``IK``, inverse
  kinematics (damped Newton on the closure equations, leg by leg: with the platform
  given the Jacobian of the unknowns is block diagonal) fused with the singularity
  measures of N, A and B, the working-mode signature and the joint limits, all inside
  numba; mode ``FK``: forward kinematics, same outputs; mode ``MEASURE``: the checks at
  a given configuration;
- ``solve_batch``: the same over ``(n, ...)`` arrays (parallel over states);
- ``eliminate(x, Es, O, A, B) -> sigma_N``: scaled E_k, O, A = O^T K, B = O^T M (eq. 12-13).

The generated file and its numba cache live in ``$PARAKIN_CACHE/kernels/<key>/`` (default
``~/.cache/parakin/kernels/<key>/``) where ``key`` is the sha256 of the mechanism's
content, the generator version, the sources that shape the generated code
(:data:`MODEL_SOURCES`) and the numba and sympy versions. A
``meta.json`` next to it records the sha256 of the generated source; a file that is
missing, unreadable, garbled or whose hash does not match is regenerated, never trusted.

Why numba (measured with benchmarks/kinematics.py on the 2-core development machine,
3-SPS, per state, calls from Python): sympy.lambdify (numpy) gives F and E_k in ~17 us,
the compiled ``fj_eval`` in ~0.35 us (nearly all of it call overhead). Inverse
kinematics plus the three singularity measures costs ~600-1900 us with lambdify, a
Python Newton loop and numpy's LAPACK SVDs (numpy's SVD of a 9x6 matrix alone is ~20 us,
numba's np.linalg.svd ~13 us), and ~3.2-3.7 us with ``solve``, which stays inside
numba and uses closed forms for the small blocks (cross products for 3x2 leg blocks of N,
adjugate solves, 2x2/3x3 singular values from eigenvalues and determinants where
well-conditioned) and one-sided Jacobi otherwise. Numba compiles plain Python loops,
needs no C toolchain, and caches machine code on disk: a second process pays no compile
(a first compile costs ~5-10 s per robot plus ~15 s once for the shared helpers).

Measures follow :mod:`kinematics.singularity`: D_r E_k D_c with the characteristic length
L, O an orthonormal basis of the left null space of the scaled N with its generic rank,
redundant directions removed, sigma the r-th singular value (r the generic rank). One
difference is deliberate: O is *oriented* canonically (each leg block's null vectors make
``det([N_piv | O]) > 0``; the redundant-removal rotation is oriented against the
reference), so that the signs of det A and det B are continuous along a motion and mean
something; an SVD's U has an arbitrary orientation. A global sign (``FLIP``) then makes
det A and det B carry the signs of det [N K] and det [N M] wherever those are square,
which is what :mod:`kinematics.singularity` reports.

Fastest call for one state (the planner's validity check)::

    from kinematics import Robot, kernels as kn
    k = Robot.load("3sps-paper").kernels             # generated/compiled once, disk-cached
    params = k.params(thresholds={"N": 1e-3, "A": 1e-3, "B": 1e-3})   # once
    x, info = k.new_outputs()                          # once; overwritten by every call
    status = k.solve(x_op, guess, params, x, info, kn.IK)   # x_op (n_op,), guess (n_x,):
    # contiguous float64 arrays; guess = k.x_ref or the previous solution (continuation)
    valid = status == 0     # converged, working mode, joint limits, not near-singular
    sigma_N, sigma_A, sigma_B = info[kn.I_SIGMA_N], info[kn.I_SIGMA_A], info[kn.I_SIGMA_B]
"""

from __future__ import annotations

import contextlib
import hashlib
import importlib.util
import json
import logging
import math
import os
import shutil
import sys
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType

import numba
import numpy as np
import sympy as sp
from numba import njit
from sympy.printing.pycode import PythonCodePrinter

from .exceptions import KinematicsError

_log = logging.getLogger(__name__)

GENERATOR = "kinematics.kernels"
"""Name written in the banner of every generated file."""

GENERATOR_VERSION = "1"
"""Bumped whenever the generated code changes shape."""

# Layout of the ``params`` array given to ik / fk / measure.
P_TOL = 0
"""Tolerance on ||F||_2 [length unit]."""
P_MAX_ITER = 1
"""Maximal number of Newton iterations."""
P_TH_N = 2
"""Threshold on sigma_N (dimensionless)."""
P_TH_A = 3
"""Threshold on sigma_A."""
P_TH_B = 4
"""Threshold on sigma_B."""
P_MAX_STEP = 5
"""Largest Newton step per unknown, in scaled units (rad, or length / L)."""
P_CHECK_LIMITS = 6
"""1.0 to check joint limits, 0.0 to skip them."""
P_MEASURE = 7
"""1.0 to compute the singularity measures and the working-mode signature, 0.0 to skip
them (then those info entries are nan and the status has no S_WRONG_MODE / S_SINGULAR)."""
N_PARAMS = 8

# Layout of the ``info`` array written by ik / fk / measure.
I_CONVERGED = 0
"""1.0 when ||F||_2 <= tol."""
I_RESIDUAL = 1
"""||F||_2 at the returned configuration [length unit]."""
I_ITERATIONS = 2
"""Newton iterations used."""
I_SIGMA_N = 3
"""Scaled r-th singular value of N (nan when not converged)."""
I_SIGMA_A = 4
"""Scaled r-th singular value of A."""
I_SIGMA_B = 5
"""Scaled r-th singular value of B."""
I_DET_A = 6
"""Sign of det A where square (canonical orientation of O), else 0."""
I_DET_B = 7
"""Sign of det B where square, else 0."""
I_IN_MODE = 8
"""1.0 when the working-mode signature equals the reference's."""
I_MODE_ENTRY = 9
"""First signature entry that differs from the reference (-1: none)."""
I_LIMITS_OK = 10
"""1.0 when every joint limit holds (or limits are not checked)."""
I_LIMIT = 11
"""Code of the first violated limit (-1: none): a variable index, or n_x + cone index."""
I_FALSE_ROOT = 12
"""Index of the first link-coincidence constraint met at a false (half-turn) root, -1: none."""
I_SIGNATURE = 13
"""Start of the working-mode signature: sign det A, sign det B, sign det of each leg block."""

# Bits of the status returned by ik / fk / measure (0: valid).
S_NOT_CONVERGED = 1
S_WRONG_MODE = 2
S_LIMITS = 4
S_SINGULAR = 8
S_FALSE_ROOT = 16
"""F = 0 but a link-coincidence constraint is met by a half-turn, not a weld (always with 1)."""

IK = 0
"""Mode of ``solve``: inverse kinematics (target = X_op)."""
FK = 1
"""Mode of ``solve``: forward kinematics (target = q_a)."""
MEASURE = 2
"""Mode of ``solve``: no solve, only the checks at ``guess``."""

DEFAULT_TOL = 1e-10
"""Default tolerance on ||F||_2."""
DEFAULT_MAX_ITER = 50
DEFAULT_MAX_STEP = 1.0


# ======================================================================================
# Runtime helpers, compiled once and called by every generated module.
# ======================================================================================


@njit(cache=True)
def _norm2(v):
    s = 0.0
    for i in range(v.shape[0]):
        s += v[i] * v[i]
    return math.sqrt(s)


@njit(cache=True)
def _scaled_norm(f, RS):
    s = 0.0
    for i in range(f.shape[0]):
        t = f[i] * RS[i]
        s += t * t
    return math.sqrt(s)


@njit(cache=True)
def _lu_solve(A, b, n):
    """Solve A[:n, :n] y = b[:n] in place (partial pivoting); False when singular."""
    amax = 0.0
    for i in range(n):
        for j in range(n):
            a = abs(A[i, j])
            if a > amax:
                amax = a
    if amax == 0.0:
        return False
    for k in range(n):
        p = k
        best = abs(A[k, k])
        for i in range(k + 1, n):
            a = abs(A[i, k])
            if a > best:
                best = a
                p = i
        if best <= 1e-14 * amax:
            return False
        if p != k:
            for j in range(n):
                t = A[k, j]
                A[k, j] = A[p, j]
                A[p, j] = t
            t = b[k]
            b[k] = b[p]
            b[p] = t
        piv = A[k, k]
        for i in range(k + 1, n):
            m = A[i, k] / piv
            if m != 0.0:
                for j in range(k + 1, n):
                    A[i, j] -= m * A[k, j]
                b[i] -= m * b[k]
    for k in range(n - 1, -1, -1):
        s = b[k]
        for j in range(k + 1, n):
            s -= A[k, j] * b[j]
        b[k] = s / A[k, k]
    return True


@njit(cache=True)
def _solve_small(A, b, n):
    """Solve A[:n, :n] y = b[:n] in place: closed forms for n <= 3, else LU; False when singular."""
    if n == 1:
        if A[0, 0] == 0.0:
            return False
        b[0] /= A[0, 0]
        return True
    if n == 2:
        a, c, d, e = A[0, 0], A[0, 1], A[1, 0], A[1, 1]
        det = a * e - c * d
        scale = max(abs(a), abs(c), abs(d), abs(e))
        if abs(det) <= 1e-14 * scale * scale:
            return False
        b0, b1 = b[0], b[1]
        b[0] = (e * b0 - c * b1) / det
        b[1] = (a * b1 - d * b0) / det
        return True
    if n == 3:
        a00, a01, a02 = A[0, 0], A[0, 1], A[0, 2]
        a10, a11, a12 = A[1, 0], A[1, 1], A[1, 2]
        a20, a21, a22 = A[2, 0], A[2, 1], A[2, 2]
        c00 = a11 * a22 - a12 * a21
        c01 = a12 * a20 - a10 * a22
        c02 = a10 * a21 - a11 * a20
        det = a00 * c00 + a01 * c01 + a02 * c02
        scale = max(abs(a00), abs(a01), abs(a02), abs(a10), abs(a11), abs(a12),
                    abs(a20), abs(a21), abs(a22))
        if abs(det) <= 1e-14 * scale * scale * scale:
            return _lu_solve(A, b, 3)
        b0, b1, b2 = b[0], b[1], b[2]
        b[0] = (c00 * b0 + (a02 * a21 - a01 * a22) * b1 + (a01 * a12 - a02 * a11) * b2) / det
        b[1] = (c01 * b0 + (a00 * a22 - a02 * a20) * b1 + (a02 * a10 - a00 * a12) * b2) / det
        b[2] = (c02 * b0 + (a01 * a20 - a00 * a21) * b1 + (a00 * a11 - a01 * a10) * b2) / det
        return True
    return _lu_solve(A, b, n)


@njit(cache=True)
def _solve3s(a00, a01, a02, a10, a11, a12, a20, a21, a22, b0, b1, b2):
    """Solve a 3x3 system given by its entries (adjugate); returns (ok, y0, y1, y2)."""
    c00 = a11 * a22 - a12 * a21
    c01 = a12 * a20 - a10 * a22
    c02 = a10 * a21 - a11 * a20
    det = a00 * c00 + a01 * c01 + a02 * c02
    sc = max(abs(a00), abs(a01), abs(a02), abs(a10), abs(a11), abs(a12), abs(a20), abs(a21), abs(a22))
    if not (abs(det) > 1e-14 * sc * sc * sc):
        return False, 0.0, 0.0, 0.0
    inv = 1.0 / det
    return (True,
            (c00 * b0 + (a02 * a21 - a01 * a22) * b1 + (a01 * a12 - a02 * a11) * b2) * inv,
            (c01 * b0 + (a00 * a22 - a02 * a20) * b1 + (a02 * a10 - a00 * a12) * b2) * inv,
            (c02 * b0 + (a01 * a20 - a00 * a21) * b1 + (a00 * a11 - a01 * a10) * b2) * inv)


@njit(cache=True)
def _solve2s(a00, a01, a10, a11, b0, b1):
    """Solve a 2x2 system given by its entries; returns (ok, y0, y1)."""
    det = a00 * a11 - a01 * a10
    sc = max(abs(a00), abs(a01), abs(a10), abs(a11))
    if not (abs(det) > 1e-14 * sc * sc):
        return False, 0.0, 0.0
    return True, (a11 * b0 - a01 * b1) / det, (a00 * b1 - a10 * b0) / det


@njit(cache=True)
def _sv3(W):
    """Singular values (s1 >= s2 >= s3) of the 3x3 W[:3, :3] in closed form, or ok=False.

    s1, s2 come from the eigenvalues of W^T W (trigonometric method) and
    s3 = |det W| / (s1 s2), which stays accurate to ~eps * s1 even when s3 is tiny. The
    trigonometric method loses accuracy when two eigenvalues nearly coincide
    (|r| -> 1) or s2 is tiny; then ok is False and the caller uses Jacobi.
    Returns (ok, s1, s2, s3).
    """
    g00 = W[0, 0] * W[0, 0] + W[1, 0] * W[1, 0] + W[2, 0] * W[2, 0]
    g11 = W[0, 1] * W[0, 1] + W[1, 1] * W[1, 1] + W[2, 1] * W[2, 1]
    g22 = W[0, 2] * W[0, 2] + W[1, 2] * W[1, 2] + W[2, 2] * W[2, 2]
    g01 = W[0, 0] * W[0, 1] + W[1, 0] * W[1, 1] + W[2, 0] * W[2, 1]
    g02 = W[0, 0] * W[0, 2] + W[1, 0] * W[1, 2] + W[2, 0] * W[2, 2]
    g12 = W[0, 1] * W[0, 2] + W[1, 1] * W[1, 2] + W[2, 1] * W[2, 2]
    det = (W[0, 0] * (W[1, 1] * W[2, 2] - W[1, 2] * W[2, 1])
           - W[0, 1] * (W[1, 0] * W[2, 2] - W[1, 2] * W[2, 0])
           + W[0, 2] * (W[1, 0] * W[2, 1] - W[1, 1] * W[2, 0]))
    q = (g00 + g11 + g22) / 3.0
    p1 = g01 * g01 + g02 * g02 + g12 * g12
    d0, d1, d2 = g00 - q, g11 - q, g22 - q
    p = math.sqrt((d0 * d0 + d1 * d1 + d2 * d2 + 2.0 * p1) / 6.0)
    if p <= 1e-14 * q:
        s = math.sqrt(max(q, 0.0))
        return True, s, s, s
    r = (d0 * (d1 * d2 - g12 * g12) - g01 * (g01 * d2 - g12 * g02)
         + g02 * (g01 * g12 - d1 * g02)) / (2.0 * p * p * p)
    if abs(r) > 0.9:
        return False, 0.0, 0.0, 0.0
    phi = math.acos(r) / 3.0
    lam1 = q + 2.0 * p * math.cos(phi)
    lam3 = q + 2.0 * p * math.cos(phi + 2.0943951023931957)
    lam2 = 3.0 * q - lam1 - lam3
    if not (lam2 > 1e-6 * lam1):
        return False, 0.0, 0.0, 0.0
    s1 = math.sqrt(lam1)
    s2 = math.sqrt(lam2)
    return True, s1, s2, abs(det) / (s1 * s2)


@njit(cache=True)
def _sv2(W):
    """Singular values (s1 >= s2) of the 2x2 W[:2, :2], closed form (no cancellation)."""
    a, b, c, d = W[0, 0], W[0, 1], W[1, 0], W[1, 1]
    p = math.sqrt((a + d) * (a + d) + (b - c) * (b - c))
    q = math.sqrt((a - d) * (a - d) + (b + c) * (b + c))
    s1 = 0.5 * (p + q)
    s2 = abs(a * d - b * c) / s1 if s1 > 0.0 else 0.0
    return s1, s2


@njit(cache=True)
def _det_sign(A, n):
    """Sign of det A[:n, :n] (partial pivoting; A is overwritten). 0 when exactly singular."""
    sign = 1
    for k in range(n):
        p = k
        best = abs(A[k, k])
        for i in range(k + 1, n):
            a = abs(A[i, k])
            if a > best:
                best = a
                p = i
        if best == 0.0:
            return 0
        if p != k:
            sign = -sign
            for j in range(n):
                t = A[k, j]
                A[k, j] = A[p, j]
                A[p, j] = t
        piv = A[k, k]
        if piv < 0.0:
            sign = -sign
        for i in range(k + 1, n):
            m = A[i, k] / piv
            if m != 0.0:
                for j in range(k + 1, n):
                    A[i, j] -= m * A[k, j]
    return sign


@njit(cache=True)
def _det_sign_small(A, n):
    """Sign of det A[:n, :n]: closed forms for n <= 3, else LU (A is overwritten then)."""
    if n == 1:
        d = A[0, 0]
    elif n == 2:
        d = A[0, 0] * A[1, 1] - A[0, 1] * A[1, 0]
    elif n == 3:
        d = (A[0, 0] * (A[1, 1] * A[2, 2] - A[1, 2] * A[2, 1])
             - A[0, 1] * (A[1, 0] * A[2, 2] - A[1, 2] * A[2, 0])
             + A[0, 2] * (A[1, 0] * A[2, 1] - A[1, 1] * A[2, 0]))
    else:
        return _det_sign(A, n)
    if d > 0.0:
        return 1
    if d < 0.0:
        return -1
    return 0


@njit(cache=True)
def _jacobi(W, d, m, V, want_v, s):
    """One-sided (Hestenes) Jacobi on the m columns of W[:d, :m], in place.

    On return the columns are orthogonal, ``s[:m]`` holds their norms (the singular
    values of the input, unsorted) and, when ``want_v``, ``V[:m, :m]`` the rotation with
    ``W_in V = W_out``.
    """
    if want_v:
        for i in range(m):
            for j in range(m):
                V[i, j] = 1.0 if i == j else 0.0
    frob = 0.0
    for j in range(m):
        for i in range(d):
            frob += W[i, j] * W[i, j]
    tiny = 1e-30 * frob  # columns below 1e-15 of the matrix norm are numerical zeros
    for _sweep in range(40):
        rotated = False
        for p in range(m - 1):
            for q in range(p + 1, m):
                alpha = 0.0
                beta = 0.0
                gamma = 0.0
                for i in range(d):
                    wp = W[i, p]
                    wq = W[i, q]
                    alpha += wp * wp
                    beta += wq * wq
                    gamma += wp * wq
                if alpha <= tiny or beta <= tiny or abs(gamma) <= 1e-15 * math.sqrt(alpha * beta):
                    continue
                rotated = True
                zeta = (beta - alpha) / (2.0 * gamma)
                t = (1.0 if zeta >= 0.0 else -1.0) / (abs(zeta) + math.sqrt(1.0 + zeta * zeta))
                c = 1.0 / math.sqrt(1.0 + t * t)
                sn = c * t
                for i in range(d):
                    wp = W[i, p]
                    wq = W[i, q]
                    W[i, p] = c * wp - sn * wq
                    W[i, q] = sn * wp + c * wq
                if want_v:
                    for i in range(m):
                        vp = V[i, p]
                        vq = V[i, q]
                        V[i, p] = c * vp - sn * vq
                        V[i, q] = sn * vp + c * vq
        if not rotated:
            break
    for j in range(m):
        a = 0.0
        for i in range(d):
            a += W[i, j] * W[i, j]
        s[j] = math.sqrt(a)


@njit(cache=True)
def _order_desc(s, m, order):
    """Indices of s[:m] sorted by decreasing value (insertion sort; m is small)."""
    for i in range(m):
        order[i] = i
    for i in range(1, m):
        k = order[i]
        j = i - 1
        while j >= 0 and s[order[j]] < s[k]:
            order[j + 1] = order[j]
            j -= 1
        order[j + 1] = k


@njit(cache=True)
def _block_step(J, f, RS, CS, rows, nr, cols, nc, nb, dx, W, G, v):
    """Newton step ``dx`` (n_x,) on the unknown columns, block by block, in scaled units.

    Square regular blocks: exact Newton (LU). Otherwise damped Gauss-Newton, minimum-norm
    for under-determined blocks, least squares for over-determined ones.
    """
    for i in range(dx.shape[0]):
        dx[i] = 0.0
    for b in range(nb):
        m = nr[b]
        n = nc[b]
        if n == 0 or m == 0:
            continue
        ok = False
        if m == n:
            for i in range(m):
                r = rows[b, i]
                for j in range(n):
                    c = cols[b, j]
                    W[i, j] = J[r, c] * RS[r] * CS[c]
                v[i] = -f[r] * RS[r]
            ok = _solve_small(W, v, n)
            if ok:
                for j in range(n):
                    c = cols[b, j]
                    dx[c] = v[j] * CS[c]
        if ok:
            continue
        for i in range(m):
            r = rows[b, i]
            for j in range(n):
                c = cols[b, j]
                W[i, j] = J[r, c] * RS[r] * CS[c]
        lam_rel = 1e-6 if m == n else 1e-12
        if m < n:
            # (Js Js^T + lam I) z = -fs, dx = Js^T z
            tr = 0.0
            for i in range(m):
                for k in range(m):
                    a = 0.0
                    for j in range(n):
                        a += W[i, j] * W[k, j]
                    G[i, k] = a
                tr += G[i, i]
            lam = lam_rel * tr / m + 1e-300
            for i in range(m):
                G[i, i] += lam
                v[i] = -f[rows[b, i]] * RS[rows[b, i]]
            if _solve_small(G, v, m):
                for j in range(n):
                    a = 0.0
                    for i in range(m):
                        a += W[i, j] * v[i]
                    c = cols[b, j]
                    dx[c] = a * CS[c]
        else:
            # (Js^T Js + lam I) y = -Js^T fs
            tr = 0.0
            for j in range(n):
                for k in range(n):
                    a = 0.0
                    for i in range(m):
                        a += W[i, j] * W[i, k]
                    G[j, k] = a
                tr += G[j, j]
            lam = lam_rel * tr / n + 1e-300
            for j in range(n):
                G[j, j] += lam
                a = 0.0
                for i in range(m):
                    r = rows[b, i]
                    a -= W[i, j] * f[r] * RS[r]
                v[j] = a
            if _solve_small(G, v, n):
                for j in range(n):
                    c = cols[b, j]
                    dx[c] = v[j] * CS[c]


@njit(cache=True)
def _step_length(dx, CS, max_step):
    """Largest t <= 1 with |t dx_j| / CS_j <= max_step for every unknown."""
    big = 0.0
    for j in range(dx.shape[0]):
        a = abs(dx[j]) / CS[j]
        if a > big:
            big = a
    if big > max_step:
        return max_step / big
    return 1.0


@njit(cache=True)
def _kth_largest(v, n, k):
    """The k-th largest of v[:n] (k >= 1); v[:n] is sorted in place, decreasing."""
    for i in range(1, n):
        a = v[i]
        j = i - 1
        while j >= 0 and v[j] < a:
            v[j + 1] = v[j]
            j -= 1
        v[j + 1] = a
    return v[k - 1] if n >= k else 0.0


@njit(cache=True)
def _null_closed_form(J, RS, CS, PAS, NB_ROWS, NB_COLS, b, m, n, r, O0, col, svals, n_sv):
    """Leg blocks of N of shape 3x2 (rank 2) or 2x1 (rank 1), in closed form.

    The null vector is the normalised cross product of the columns (3x2) or the column
    turned by +90 deg (2x1): exactly the orientation det([N_b | o]) > 0. Writes it in
    column ``col`` of O0 and the block's singular values at svals[n_sv:]; returns False
    (nothing written) for other shapes or a degenerate block.
    """
    if m == 3 and n == 2 and r == 2:
        r0, r1, r2 = NB_ROWS[b, 0], NB_ROWS[b, 1], NB_ROWS[b, 2]
        c0 = PAS[NB_COLS[b, 0]]
        c1 = PAS[NB_COLS[b, 1]]
        u0 = J[r0, c0] * RS[r0] * CS[c0]
        u1 = J[r1, c0] * RS[r1] * CS[c0]
        u2 = J[r2, c0] * RS[r2] * CS[c0]
        v0 = J[r0, c1] * RS[r0] * CS[c1]
        v1 = J[r1, c1] * RS[r1] * CS[c1]
        v2 = J[r2, c1] * RS[r2] * CS[c1]
        w0 = u1 * v2 - u2 * v1
        w1 = u2 * v0 - u0 * v2
        w2 = u0 * v1 - u1 * v0
        nw = math.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
        a = u0 * u0 + u1 * u1 + u2 * u2
        bb = v0 * v0 + v1 * v1 + v2 * v2
        g = u0 * v0 + u1 * v1 + u2 * v2
        s1 = math.sqrt((a + bb + math.sqrt((a - bb) * (a - bb) + 4.0 * g * g)) / 2.0)
        if nw <= 1e-13 * s1 * s1 or s1 == 0.0:
            return False
        O0[r0, col] = w0 / nw
        O0[r1, col] = w1 / nw
        O0[r2, col] = w2 / nw
        svals[n_sv] = s1
        svals[n_sv + 1] = nw / s1
        return True
    if m == 2 and n == 1 and r == 1:
        r0, r1 = NB_ROWS[b, 0], NB_ROWS[b, 1]
        c0 = PAS[NB_COLS[b, 0]]
        u0 = J[r0, c0] * RS[r0] * CS[c0]
        u1 = J[r1, c0] * RS[r1] * CS[c0]
        nu = math.sqrt(u0 * u0 + u1 * u1)
        if nu == 0.0:
            return False
        O0[r0, col] = -u1 / nu
        O0[r1, col] = u0 / nu
        svals[n_sv] = nu
        return True
    return False


@njit(cache=True)
def _eliminate(J, RS, CS, ACT, PAS, OPS, NB_ROWS, NB_NR, NB_COLS, NB_NC, NB_RANK, NB_PIV,
               RANK_N, N_RED, O_REF, FLIP, O, A, B, Wm, vm, im):
    """Oriented left null space O of the scaled N, A = O^T K, B = O^T M; returns sigma_N.

    ``J`` is the unscaled E_k (n_eq, n_x); scaling D_r E_k D_c is applied on the fly.
    Outputs ``O`` (n_eq, k), ``A`` (k, n_op), ``B`` (k, n_a), k = n_eq - rank N - n_red.
    Scratch: ``Wm`` (>= 6, MM, MM), ``vm`` (>= 2, MV), ``im`` (>= 2, MV) with
    MM >= max(n_eq, n_a + n_op, block sizes) and MV >= n_eq + n_p.
    """
    n_eq = J.shape[0]
    k0 = n_eq - RANK_N
    O0 = Wm[0]
    W = Wm[1]
    V = Wm[2]
    Mo = Wm[3]
    s = vm[0]
    svals = vm[1]
    order = im[0]
    for i in range(n_eq):
        for t in range(k0):
            O0[i, t] = 0.0
    n_sv = 0
    col = 0
    col_block = im[1]
    for b in range(NB_NR.shape[0]):
        m = NB_NR[b]
        n = NB_NC[b]
        r = NB_RANK[b]
        for t in range(m - r):
            col_block[col + t] = b
        if n > 0 and _null_closed_form(J, RS, CS, PAS, NB_ROWS, NB_COLS, b, m, n, r, O0, col,
                                       svals, n_sv):
            n_sv += min(m, n)
        elif n > 0:
            for j in range(n):
                c = PAS[NB_COLS[b, j]]
                for i in range(m):
                    rr = NB_ROWS[b, i]
                    W[j, i] = J[rr, c] * RS[rr] * CS[c]
            _jacobi(W, n, m, V, True, s)
            _order_desc(s, m, order)
            for t in range(min(m, n)):
                svals[n_sv] = s[order[t]]
                n_sv += 1
            for t in range(m - r):
                for i in range(m):
                    O0[NB_ROWS[b, i], col + t] = V[i, order[r + t]]
            if m - r > 0:
                # orient: det([N_b[:, piv] | O_b]) > 0
                for i in range(m):
                    rr = NB_ROWS[b, i]
                    for t in range(r):
                        c = PAS[NB_COLS[b, NB_PIV[b, t]]]
                        Mo[i, t] = J[rr, c] * RS[rr] * CS[c]
                    for t in range(m - r):
                        Mo[i, r + t] = V[i, order[r + t]]
                if _det_sign_small(Mo, m) < 0:
                    for i in range(m):
                        O0[NB_ROWS[b, i], col + m - r - 1] *= -1.0
        else:
            for t in range(m):
                O0[NB_ROWS[b, t], col + t] = 1.0
        col += m - r
    if FLIP < 0 and k0 > 0:
        # one global sign so that det([N_piv | O]) > 0 in X's own row and column order
        for i in range(n_eq):
            O0[i, k0 - 1] = -O0[i, k0 - 1]
    if RANK_N == 0:
        sigma_n = math.inf
    else:
        sigma_n = _kth_largest(svals, n_sv, RANK_N)
    n_a = ACT.shape[0]
    n_op = OPS.shape[0]
    k = k0 - N_RED
    if N_RED > 0 and k0 > 0:
        p = n_a + n_op
        C = Wm[4]
        V2 = Wm[5]
        for t in range(k0):
            for j in range(p):
                c = ACT[j] if j < n_a else OPS[j - n_a]
                a = 0.0
                for i in range(n_eq):
                    a += O0[i, t] * J[i, c] * RS[i]
                C[j, t] = a * CS[c]
        _jacobi(C, p, k0, V2, True, s)
        _order_desc(s, k0, order)
        for i in range(n_eq):
            for t in range(k):
                a = 0.0
                for u in range(k0):
                    a += O0[i, u] * V2[u, order[t]]
                O[i, t] = a
        if k > 0:
            D = Wm[1]
            for t in range(k):
                for u in range(k):
                    a = 0.0
                    for i in range(n_eq):
                        a += O[i, t] * O_REF[i, u]
                    D[t, u] = a
            if _det_sign(D, k) < 0:
                for i in range(n_eq):
                    O[i, k - 1] *= -1.0
    else:
        # O = O0 is block diagonal: A and B rows only sum over their block's rows
        for i in range(n_eq):
            for t in range(k):
                O[i, t] = O0[i, t]
        for t in range(k):
            b = col_block[t]
            for j in range(n_op):
                c = OPS[j]
                a = 0.0
                for u in range(NB_NR[b]):
                    i = NB_ROWS[b, u]
                    a += O0[i, t] * J[i, c] * RS[i]
                A[t, j] = a * CS[c]
            for j in range(n_a):
                c = ACT[j]
                a = 0.0
                for u in range(NB_NR[b]):
                    i = NB_ROWS[b, u]
                    a += O0[i, t] * J[i, c] * RS[i]
                B[t, j] = a * CS[c]
        return sigma_n
    for t in range(k):
        for j in range(n_op):
            a = 0.0
            c = OPS[j]
            for i in range(n_eq):
                a += O[i, t] * J[i, c] * RS[i]
            A[t, j] = a * CS[c]
        for j in range(n_a):
            a = 0.0
            c = ACT[j]
            for i in range(n_eq):
                a += O[i, t] * J[i, c] * RS[i]
            B[t, j] = a * CS[c]
    return sigma_n


@njit(cache=True)
def _sigma(X, rank, W, s):
    """The rank-th singular value of X (inf when rank is 0, 0 when X has fewer); W, s scratch."""
    if rank <= 0:
        return math.inf
    d = X.shape[0]
    m = X.shape[1]
    if m <= d:
        for i in range(d):
            for j in range(m):
                W[i, j] = X[i, j]
        dd, mm = d, m
    else:
        for i in range(d):
            for j in range(m):
                W[j, i] = X[i, j]
        dd, mm = m, d
    if mm < rank:
        return 0.0
    if dd == 3 and mm == 3:
        ok, s1, s2, s3 = _sv3(W)
        if ok:
            return s1 if rank == 1 else (s2 if rank == 2 else s3)
    if dd == 2 and mm == 2:
        s[0], s[1] = _sv2(W)
        return s[rank - 1]
    if mm == 1:
        a = 0.0
        for i in range(dd):
            a += W[i, 0] * W[i, 0]
        return math.sqrt(a)
    _jacobi(W, dd, mm, W, False, s)
    return _kth_largest(s, mm, rank)


@njit(cache=True)
def _square_det_sign(X, W):
    """Sign of det X where X is square and not empty, else 0; W scratch."""
    n = X.shape[0]
    if n != X.shape[1] or n == 0:
        return 0
    for i in range(n):
        for j in range(n):
            W[i, j] = X[i, j]
    return _det_sign_small(W, n)


@njit(cache=True)
def _leg_signs(J, rows, nr, cols, nc, nb, sig, offset, W):
    """Sign of det of each square leg block of the unknowns' Jacobian, at sig[offset + b]."""
    for b in range(nb):
        m = nr[b]
        if m == nc[b] and m > 0:
            for i in range(m):
                for j in range(m):
                    W[i, j] = J[rows[b, i], cols[b, j]]
            sig[offset + b] = _det_sign_small(W, m)
        else:
            sig[offset + b] = 0


@njit(cache=True)
def _limit_code(x, LO, HI, CONE_RX, CONE_RY, CONE_COS):
    """-1 when every limit holds; else the index of the first violated variable bound,
    or n_x + j for cone j."""
    n_x = x.shape[0]
    for i in range(n_x):
        if x[i] < LO[i] or x[i] > HI[i]:
            return i
    for j in range(CONE_RX.shape[0]):
        if math.cos(x[CONE_RX[j]]) * math.cos(x[CONE_RY[j]]) < CONE_COS[j]:
            return n_x + j
    return -1


# ======================================================================================
# Structure of a model (Python, at generation time).
# ======================================================================================


def _components(pattern: list[set[int]], rows: range, unknowns: list[int]) -> list[tuple[list[int], list[int]]]:
    """Connected components of the bipartite graph equations <-> unknown columns.

    ``pattern[i]`` holds the columns where row i of E_k is not identically zero. Rows
    that touch no unknown are gathered in one last block with no columns.
    """
    unknown = set(unknowns)
    parent = {c: c for c in unknowns}

    def find(c: int) -> int:
        while parent[c] != c:
            parent[c] = parent[parent[c]]
            c = parent[c]
        return c

    for i in rows:
        cs = sorted(pattern[i] & unknown)
        for c in cs[1:]:
            a, b = find(cs[0]), find(c)
            if a != b:
                parent[max(a, b)] = min(a, b)
    groups: dict[int, tuple[list[int], list[int]]] = {}
    free_rows = []
    for i in rows:
        cs = sorted(pattern[i] & unknown)
        if not cs:
            free_rows.append(i)
            continue
        groups.setdefault(find(cs[0]), ([], []))[0].append(i)
    for c in unknowns:
        root = find(c)
        if root in groups:
            groups[root][1].append(c)
    blocks = sorted(groups.values(), key=lambda rc: rc[0][0])
    if free_rows:
        blocks.append((free_rows, []))
    return blocks


def _rank(X: np.ndarray, rtol: float) -> int:
    if X.size == 0:
        return 0
    s = np.linalg.svd(X, compute_uv=False)
    return int(np.sum(s > rtol * max(1.0, float(s[0]))))


def _pivots(X: np.ndarray, rank: int) -> list[int]:
    """The first ``rank`` columns of X that are independent, taken in order (greedy)."""
    chosen: list[int] = []
    for j in range(X.shape[1]):
        if len(chosen) == rank:
            break
        if _rank(X[:, [*chosen, j]], 1e-9) == len(chosen) + 1:
            chosen.append(j)
    return chosen


@dataclass(frozen=True)
class KernelStructure:
    """Sparsity, blocks, scaling, limits and generic ranks baked into a kernel module."""

    n_x: int
    n_eq: int
    active: tuple[int, ...]
    passive: tuple[int, ...]
    operational: tuple[int, ...]
    row_scale: tuple[float, ...]
    col_scale: tuple[float, ...]
    length: float
    """Characteristic length L [length unit]."""
    pattern: tuple[tuple[int, ...], ...]
    """Columns of each row of E_k that are not identically zero."""
    ik_blocks: tuple[tuple[tuple[int, ...], tuple[int, ...]], ...]
    """(rows, X columns) of each leg block with the platform given (unknowns q_a, q_p)."""
    fk_blocks: tuple[tuple[tuple[int, ...], tuple[int, ...]], ...]
    """(rows, X columns) of each block with the actuators given (unknowns q_p, X_op)."""
    n_blocks: tuple[tuple[tuple[int, ...], tuple[int, ...]], ...]
    """(rows, passive-local columns) of each block of N."""
    n_block_ranks: tuple[int, ...]
    n_block_pivots: tuple[tuple[int, ...], ...]
    """Per N block: local indices of ``rank`` columns independent at the reference."""
    rank_N: int
    rank_A: int
    rank_B: int
    n_redundant: int
    lower: tuple[float, ...]
    upper: tuple[float, ...]
    cones: tuple[tuple[int, int, float], ...]
    """(index of rx, index of ry, cos of the cone angle) per limited U/S joint."""
    x_ref: tuple[float, ...]
    """Assembled reference configuration (the working mode)."""

    @property
    def n_out(self) -> int:
        """Rows of A and B."""
        return self.n_eq - self.rank_N - self.n_redundant


def build_structure(model, analysis) -> KernelStructure:
    """Blocks, generic ranks and limits of ``model`` at the reference of ``analysis``."""
    from .analysis import RANK_RTOL
    from .topology import JointKind, SerialLink

    n_x, n_eq = model.n_variables, model.n_equations
    L = model.mechanism.length_scale()
    rs, cs = model.row_scale(L), model.column_scale(L)
    Ek = model.Ek
    pattern = [{j for j in range(n_x) if Ek[i, j] != 0} for i in range(n_eq)]
    act, pas, ops = list(model.active), list(model.passive), list(model.operational)
    rows = range(n_eq)
    ik_blocks = _components(pattern, rows, sorted(act + pas))
    fk_blocks = _components(pattern, rows, sorted(pas + ops))
    local = {c: k for k, c in enumerate(pas)}
    x_ref = np.asarray(analysis.x, dtype=float)
    Es = model.jacobian_numeric(x_ref) * rs[:, None] * cs[None, :]
    rank_N = analysis.expected_ranks["N"]
    nb_raw = _components(pattern, rows, pas)
    n_blocks, ranks, pivots = [], [], []
    for r, c in nb_raw:
        sub = Es[np.ix_(r, c)] if c else np.zeros((len(r), 0))
        rk = _rank(sub, RANK_RTOL)
        n_blocks.append((tuple(r), tuple(local[j] for j in c)))
        ranks.append(rk)
        pivots.append(tuple(_pivots(sub, rk)))
    if sum(ranks) != rank_N:
        # Blocks do not reveal the generic rank at the reference: one dense block.
        sub = Es[:, pas]
        n_blocks = [(tuple(range(n_eq)), tuple(range(len(pas))))]
        ranks = [rank_N]
        pivots = [tuple(_pivots(sub, rank_N))]
    lower = np.full(n_x, -math.inf)
    upper = np.full(n_x, math.inf)
    cones = []
    for link in model.mechanism.links:
        if not isinstance(link, SerialLink):
            continue
        lim = link.joint.limits
        comps = link.joint.kind.components
        for k, comp in enumerate(comps):
            idx = model.variable(f"{link.name}.{comp}").index
            lo = lim.lower[k] if k < len(lim.lower) else None
            hi = lim.upper[k] if k < len(lim.upper) else None
            if lo is not None:
                lower[idx] = lo
            if hi is not None:
                upper[idx] = hi
        if lim.cone is not None and link.joint.kind in (JointKind.U, JointKind.S):
            irx = model.variable(f"{link.name}.rx").index
            iry = model.variable(f"{link.name}.ry").index
            cones.append((irx, iry, math.cos(lim.cone)))
    return KernelStructure(
        n_x=n_x, n_eq=n_eq, active=tuple(act), passive=tuple(pas), operational=tuple(ops),
        row_scale=tuple(float(v) for v in rs), col_scale=tuple(float(v) for v in cs), length=float(L),
        pattern=tuple(tuple(sorted(p)) for p in pattern),
        ik_blocks=tuple((tuple(r), tuple(c)) for r, c in ik_blocks),
        fk_blocks=tuple((tuple(r), tuple(c)) for r, c in fk_blocks),
        n_blocks=tuple(n_blocks), n_block_ranks=tuple(ranks), n_block_pivots=tuple(pivots),
        rank_N=rank_N, rank_A=analysis.expected_ranks["A"], rank_B=analysis.expected_ranks["B"],
        n_redundant=analysis.n_equations - analysis.rank_Ek,
        lower=tuple(float(v) for v in lower), upper=tuple(float(v) for v in upper),
        cones=tuple(cones),
        x_ref=tuple(float(v) for v in x_ref),
    )


def _fmt(v: float | None) -> str:
    return "-" if v is None else f"{v:.6g}"


# ======================================================================================
# The same algorithm in numpy: reference for the generator, the tests and the benchmark.
# ======================================================================================


def _orient(N_piv: np.ndarray, O_b: np.ndarray) -> np.ndarray:
    if O_b.shape[1] and np.linalg.det(np.hstack([N_piv, O_b])) < 0:
        O_b = O_b.copy()
        O_b[:, -1] *= -1
    return O_b


def numpy_eliminate(st: KernelStructure, J: np.ndarray, O_ref: np.ndarray | None, flip: int = 1):
    """(Es, O, A, B, sigma_N) by numpy's SVD, with the kernels' orientation of O."""
    rs, cs = np.array(st.row_scale), np.array(st.col_scale)
    Es = J * rs[:, None] * cs[None, :]
    pas = np.array(st.passive, dtype=int)
    blocks = []
    svals = []
    for (rows, cols), r, piv in zip(st.n_blocks, st.n_block_ranks, st.n_block_pivots, strict=True):
        rows = list(rows)
        if not cols:
            blocks.append((rows, np.eye(len(rows))))
            continue
        Nb = Es[np.ix_(rows, pas[list(cols)])]
        U, s, _ = np.linalg.svd(Nb, full_matrices=True)
        svals.extend(s)
        blocks.append((rows, _orient(Nb[:, list(piv)], U[:, r:])))
    k0 = st.n_eq - st.rank_N
    O0 = np.zeros((st.n_eq, k0))
    col = 0
    for rows, Ob in blocks:
        O0[np.ix_(rows, range(col, col + Ob.shape[1]))] = Ob
        col += Ob.shape[1]
    if flip < 0 and k0:
        O0[:, -1] *= -1
    svals = sorted(svals, reverse=True)
    sigma_n = math.inf if st.rank_N == 0 else (svals[st.rank_N - 1] if len(svals) >= st.rank_N else 0.0)
    M, K = Es[:, list(st.active)], Es[:, list(st.operational)]
    O = O0
    if st.n_redundant and k0:
        U, _, _ = np.linalg.svd(O0.T @ np.hstack([M, K]), full_matrices=True)
        O = O0 @ U[:, : k0 - st.n_redundant]
        if O_ref is not None and O.shape[1] and np.linalg.det(O.T @ O_ref) < 0:
            O[:, -1] *= -1
    return Es, O, O.T @ K, O.T @ M, sigma_n


def orientation_flip(st: KernelStructure, J: np.ndarray) -> int:
    """-1 when the block-wise oriented O gives det([N_piv | O]) < 0 in X's order, else 1.

    With this sign, det A and det B have the signs of det [N K] and det [N M] wherever
    those are square (:mod:`kinematics.singularity`): det [N K] = det [N | O] det(O^T K).
    """
    Es, O, _, _, _ = numpy_eliminate(st, J, None)
    pas = np.array(st.passive, dtype=int)
    piv = sorted(int(pas[cols[p]]) for (_, cols), pv in zip(st.n_blocks, st.n_block_pivots, strict=True)
                 for p in pv)
    if not O.shape[1] or st.n_redundant:
        return 1
    Mo = np.hstack([Es[:, piv], O])
    if Mo.shape[0] != Mo.shape[1]:
        return 1
    return -1 if np.linalg.det(Mo) < 0 else 1


def numpy_sigma(X: np.ndarray, rank: int) -> float:
    """r-th singular value by numpy's SVD (inf for rank 0)."""
    if rank <= 0:
        return math.inf
    s = np.linalg.svd(X, compute_uv=False) if X.size else np.zeros(0)
    return float(s[rank - 1]) if s.size >= rank else 0.0


def numpy_signature(st: KernelStructure, J: np.ndarray, A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """Working-mode signature: sign det A, sign det B, sign det of each square leg block."""
    def sdet(X):
        return int(np.sign(np.linalg.det(X))) if X.shape[0] == X.shape[1] and X.size else 0

    legs = [sdet(J[np.ix_(r, c)]) if len(r) == len(c) and r else 0 for r, c in st.ik_blocks]
    return np.array([sdet(A), sdet(B), *legs], dtype=np.int64)


# ======================================================================================
# Code generation.
# ======================================================================================


class _Printer(PythonCodePrinter):
    """Python printer with exact floats (repr round-trips every double)."""

    def _print_Float(self, expr):  # noqa: N802 - sympy's printer protocol
        return repr(float(expr))


def _array(values, dtype: str) -> str:
    arr = np.asarray(values)
    if dtype == "float64":
        def item(v):
            v = float(v)
            if math.isinf(v):
                return "np.inf" if v > 0 else "-np.inf"
            return repr(v)
    else:
        def item(v):
            return str(int(v))
    if arr.ndim == 1:
        body = ", ".join(item(v) for v in arr)
        return f"np.array([{body}], dtype=np.{dtype})"
    rows = ", ".join("[" + ", ".join(item(v) for v in row) + "]" for row in arr)
    if arr.shape[0] == 0:
        return f"np.zeros({arr.shape}, dtype=np.{dtype})"
    return f"np.array([{rows}], dtype=np.{dtype})"


def _padded(blocks, which: int) -> tuple[np.ndarray, np.ndarray]:
    width = max([1, *(len(b[which]) for b in blocks)])
    out = np.zeros((max(len(blocks), 1), width), dtype=np.int64)
    n = np.zeros(max(len(blocks), 1), dtype=np.int64)
    for i, b in enumerate(blocks):
        out[i, : len(b[which])] = b[which]
        n[i] = len(b[which])
    return out, n


def _expression_code(model, printer: _Printer) -> tuple[list[str], list[str]]:
    """Bodies of f_eval and fj_eval (lines, without indentation)."""
    n_x = model.n_variables
    F = [eq.expr for eq in model.equations]
    nz = [(i, j) for i in range(model.n_equations) for j in range(n_x) if model.Ek[i, j] != 0]
    used = sorted(set().union(*(e.free_symbols for e in F)) if F else set(),
                  key=lambda s: int(s.name[1:]))

    def body(exprs, targets):
        subs, reduced = sp.cse(exprs, symbols=sp.numbered_symbols("c"), order="canonical")
        lines = [f"{s.name} = x[{int(s.name[1:])}]" for s in used]
        lines += [f"{sym} = {printer.doprint(e)}" for sym, e in subs]
        lines += [f"{t} = {printer.doprint(e)}" for t, e in zip(targets, reduced, strict=True)]
        return lines

    f_lines = body(F, [f"f[{i}]" for i in range(len(F))])
    fj_lines = body(F + [model.Ek[i, j] for i, j in nz],
                    [f"f[{i}]" for i in range(len(F))] + [f"J[{i}, {j}]" for i, j in nz])
    return f_lines, fj_lines


def _weld_code(model, printer: _Printer) -> tuple[int, list[str]]:
    """Number of link-coincidence constraints and the body of weld_eval (trace of E each)."""
    from .symbolic import _placement_matrix
    from .topology import ConstraintKind

    welds = [c for c in model.mechanism.constraints if c.kind is ConstraintKind.LINK]
    if not welds:
        return 0, ["pass"]
    exprs = []
    for c in welds:
        Rc = _placement_matrix(c.placement)[:3, :3]
        E = Rc.T * model.transforms[c.first][:3, :3].T * model.transforms[c.second][:3, :3]
        exprs.append(E[0, 0] + E[1, 1] + E[2, 2])
    used = sorted(set().union(*(e.free_symbols for e in exprs)), key=lambda s: int(s.name[1:]))
    subs, reduced = sp.cse(exprs, symbols=sp.numbered_symbols("c"), order="canonical")
    lines = [f"{s.name} = x[{int(s.name[1:])}]" for s in used]
    lines += [f"{sym} = {printer.doprint(e)}" for sym, e in subs]
    lines += [f"w[{i}] = {printer.doprint(e)}" for i, e in enumerate(reduced)]
    return len(welds), lines


def _fast_step_code(st: KernelStructure) -> tuple[bool, list[str]]:
    """Straight-line Newton step of the IK when every leg block is square with size <= 3.

    Rows are scaled by D_r and columns by D_c as in the generic step (the constants are
    baked in); returns (available, body lines of ``_ik_fast_step(J, f, dx) -> ok``).
    """
    blocks = [(r, c) for r, c in st.ik_blocks if c]
    if not blocks or any(len(r) != len(c) or len(c) > 3 for r, c in blocks):
        return False, ["return False"]
    rs, cs = st.row_scale, st.col_scale
    lines = ["for i in range(N_X):", "    dx[i] = 0.0"]
    for b, (rows, cols) in enumerate(blocks):
        n = len(rows)
        lines.append(f"# leg block {b}: rows {list(rows)}, columns {list(cols)}")
        args = []
        for i, r in enumerate(rows):
            for j, c in enumerate(cols):
                lines.append(f"a{i}{j} = J[{r}, {c}] * {rs[r] * cs[c]!r}")
                args.append(f"a{i}{j}")
        for i, r in enumerate(rows):
            lines.append(f"b{i} = -f[{r}] * {rs[r]!r}")
        rhs = [f"b{i}" for i in range(n)]
        ys = [f"y{j}" for j in range(n)]
        if n == 1:
            lines += ["if a00 == 0.0:", "    return False", "y0 = b0 / a00"]
        else:
            lines.append(f"ok, {', '.join(ys)} = _rt._solve{n}s({', '.join(args + rhs)})")
            lines += ["if not ok:", "    return False"]
        for j, c in enumerate(cols):
            lines.append(f"dx[{c}] = y{j} * {cs[c]!r}")
    lines.append("return True")
    return True, lines


def generate_source(model, structure: KernelStructure, key: str) -> str:
    """The text of the kernel module of ``model`` (deterministic)."""
    st = structure
    printer = _Printer({"fully_qualified_modules": True, "standard": "python3"})
    f_lines, fj_lines = _expression_code(model, printer)
    n_weld, weld_lines = _weld_code(model, printer)
    fast, fast_lines = _fast_step_code(structure)
    mech = model.mechanism
    x_ref = np.array(st.x_ref)
    J_ref = model.jacobian_numeric(x_ref)
    flip = orientation_flip(st, J_ref)
    _, O_ref, A_ref, B_ref, _ = numpy_eliminate(st, J_ref, None, flip)
    ref_sig = numpy_signature(st, J_ref, A_ref, B_ref)
    ik_rows, ik_nr = _padded(st.ik_blocks, 0)
    ik_cols, ik_nc = _padded(st.ik_blocks, 1)
    fk_rows, fk_nr = _padded(st.fk_blocks, 0)
    fk_cols, fk_nc = _padded(st.fk_blocks, 1)
    nb_rows, nb_nr = _padded(st.n_blocks, 0)
    nb_cols, nb_nc = _padded(st.n_blocks, 1)
    piv, _ = _padded([(p,) for p in st.n_block_pivots], 0)
    O_ref_out = O_ref if st.n_redundant and O_ref.size else np.zeros((1, 1))
    cones = st.cones
    blocks = [*st.ik_blocks, *st.fk_blocks, *st.n_blocks]
    mb = max([1, *(max(len(r), len(c)) for r, c in (*st.ik_blocks, *st.fk_blocks))])
    mm = max([1, st.n_eq, len(st.active) + len(st.operational),
              *(max(len(r), len(c)) for r, c in blocks)])
    lines = [
        f"# Generated by {GENERATOR} (generator version {GENERATOR_VERSION}) from the robot file",
        f"# {mech.source or '<built in Python, no file>'}",
        f"# robot {mech.name!r}; cache key {key}",
        "# Do not edit: this file is regenerated whenever the mechanism changes, and is",
        "# rejected (and regenerated) when its sha256 does not match meta.json.",
        "# ruff: noqa",
        '"""Compiled kernels of one robot (see kinematics.kernels)."""',
        "import math",
        "",
        "import numpy as np",
        "from numba import njit, prange",
        "",
        "from kinematics import kernels as _rt",
        "",
        f"ROBOT = {mech.name!r}",
        f"KEY = {key!r}",
        f"N_X = {st.n_x}",
        f"N_EQ = {st.n_eq}",
        f"N_OUT = {st.n_out}",
        f"N_SIG = {2 + len(st.ik_blocks)}",
        f"N_INFO = {I_SIGNATURE + 2 + len(st.ik_blocks)}",
        f"ACT = {_array(st.active, 'int64')}",
        f"PAS = {_array(st.passive, 'int64')}",
        f"OPS = {_array(st.operational, 'int64')}",
        f"RS = {_array(st.row_scale, 'float64')}",
        f"CS = {_array(st.col_scale, 'float64')}",
        f"LO = {_array(st.lower, 'float64')}",
        f"HI = {_array(st.upper, 'float64')}",
        f"CONE_RX = {_array([c[0] for c in cones], 'int64')}",
        f"CONE_RY = {_array([c[1] for c in cones], 'int64')}",
        f"CONE_COS = {_array([c[2] for c in cones], 'float64')}",
        f"IK_ROWS = {_array(ik_rows, 'int64')}",
        f"IK_NR = {_array(ik_nr, 'int64')}",
        f"IK_COLS = {_array(ik_cols, 'int64')}",
        f"IK_NC = {_array(ik_nc, 'int64')}",
        f"IK_NB = {len(st.ik_blocks)}",
        f"FK_ROWS = {_array(fk_rows, 'int64')}",
        f"FK_NR = {_array(fk_nr, 'int64')}",
        f"FK_COLS = {_array(fk_cols, 'int64')}",
        f"FK_NC = {_array(fk_nc, 'int64')}",
        f"FK_NB = {len(st.fk_blocks)}",
        f"NB_ROWS = {_array(nb_rows, 'int64')}",
        f"NB_NR = {_array(nb_nr, 'int64')}",
        f"NB_COLS = {_array(nb_cols, 'int64')}",
        f"NB_NC = {_array(nb_nc, 'int64')}",
        f"NB_RANK = {_array(st.n_block_ranks, 'int64')}",
        f"NB_PIV = {_array(piv, 'int64')}",
        f"RANK_N = {st.rank_N}",
        f"RANK_A = {st.rank_A}",
        f"RANK_B = {st.rank_B}",
        f"N_RED = {st.n_redundant}",
        f"O_REF = {_array(O_ref_out, 'float64')}",
        f"FLIP = {flip}",
        f"N_WELD = {n_weld}",
        f"IK_FAST = {fast}",
        "# integers handed to the shared helpers through an array, so that numba types them as",
        "# int64 and not as literals (which would specialise, and recompile, every helper)",
        "INTS = np.array([IK_NB, FK_NB, RANK_N, RANK_A, RANK_B, N_RED, FLIP], dtype=np.int64)",
        f"X_REF = {_array(x_ref, 'float64')}",
        f"REF_SIG = {_array(ref_sig, 'int64')}",
        f"MB = {mb}",
        f"MV = {max(mb, st.n_x)}",
        f"MM = {mm}",
        f"MV2 = {st.n_eq + st.n_x + 1}",
        "",
        "",
        "@njit(cache=True)",
        "def f_eval(x, f):",
        '    """F(x) into f (n_eq,)."""',
        *("    " + ln for ln in f_lines),
        "",
        "",
        "@njit(cache=True)",
        "def fj_eval(x, f, J):",
        '    """F(x) into f (n_eq,) and the non-zero entries of E_k(x) into J (n_eq, n_x)."""',
        *("    " + ln for ln in fj_lines),
        "",
        "",
        "@njit(cache=True)",
        "def _ik_fast_step(J, f, dx):",
        '    """Newton step of the inverse kinematics, leg block by leg block (False: singular)."""',
        *("    " + ln for ln in fast_lines),
        "",
        "",
        "@njit(cache=True)",
        "def weld_eval(x, w):",
        '    """trace(Rc^T Ri^T Rj) of each link-coincidence constraint into w (3 when welded)."""',
        *("    " + ln for ln in weld_lines),
        "",
        _TEMPLATE,
    ]
    return "\n".join(lines).rstrip() + "\n"


# The solve-and-measure routines: identical for every robot, they read the constants above.
_TEMPLATE = '''
@njit(cache=True, inline="always")
def _newton(x, rows, nr, cols, nc, nb, params, f, J, fn, Jn, Wn, vn, fast):
    """Damped Newton on the unknown columns of the blocks; returns (||F||_2, iterations, f, J)."""
    tol = params[0]
    max_iter = int(params[1])
    max_step = params[5]
    W = Wn[0]
    G = Wn[1]
    v = vn[0]
    dx = vn[1][:N_X]
    xn = vn[2][:N_X]
    fj_eval(x, f, J)
    res = _rt._norm2(f)
    merit = _rt._scaled_norm(f, RS)
    it = 0
    # Iterate to 1e-2 tol (one more quadratic step is cheap); when rounding stops the
    # decrease first, the line search ends the loop and ``res <= tol`` decides.
    tol_stop = 1e-2 * tol
    while not (res <= tol_stop) and it < max_iter:
        if not (fast and _ik_fast_step(J, f, dx)):
            _rt._block_step(J, f, RS, CS, rows, nr, cols, nc, nb, dx, W, G, v)
        t = _rt._step_length(dx, CS, max_step)
        accepted = False
        for _ in range(30):
            for i in range(N_X):
                xn[i] = x[i] + t * dx[i]
            fj_eval(xn, fn, Jn)
            mn = _rt._scaled_norm(fn, RS)
            if mn < merit:
                accepted = True
                break
            t *= 0.5
        it += 1
        if not accepted:
            break
        for i in range(N_X):
            x[i] = xn[i]
        f, fn = fn, f
        J, Jn = Jn, J
        merit = mn
        res = _rt._norm2(f)
    return res, it, f, J


@njit(cache=True, inline="always")
def _finish(x, J, res, it, params, info, ws):
    """Fill info (see kinematics.kernels.I_*) and return the status bits."""
    O, A, B, Wm, vm, im, wv = ws[4], ws[5], ws[6], ws[7], ws[8], ws[9], ws[10]
    for i in range(info.shape[0]):
        info[i] = 0.0
    info[1] = res
    info[2] = it
    info[9] = -1.0
    info[11] = -1.0
    info[12] = -1.0
    bad = 0
    if res <= params[0] and N_WELD > 0:
        # the orientation rows of a link constraint also vanish at half-turns: trace(E) >= 1
        weld_eval(x, wv)
        for i in range(N_WELD):
            if not (wv[i] >= 1.0):
                info[12] = i
                bad = 16
                break
    if not (res <= params[0]) or bad:
        for i in range(3, 8):
            info[i] = np.nan
        info[10] = np.nan
        return 1 | bad
    info[0] = 1.0
    status = 0
    if params[7] == 0.0:
        for i in range(3, 10):
            info[i] = np.nan
        for i in range(N_SIG):
            info[13 + i] = np.nan
        return _limits_into(x, params, info, status)
    sn = _rt._eliminate(J, RS, CS, ACT, PAS, OPS, NB_ROWS, NB_NR, NB_COLS, NB_NC, NB_RANK,
                        NB_PIV, INTS[2], INTS[5], O_REF, INTS[6], O, A, B, Wm, vm, im)
    sa = _rt._sigma(A, INTS[3], Wm[0], vm[0])
    sb = _rt._sigma(B, INTS[4], Wm[0], vm[0])
    info[3] = sn
    info[4] = sa
    info[5] = sb
    if sn < params[2] or sa < params[3] or sb < params[4]:
        status |= 8
    sig = im[1]
    sig[0] = _rt._square_det_sign(A, Wm[0])
    sig[1] = _rt._square_det_sign(B, Wm[0])
    _rt._leg_signs(J, IK_ROWS, IK_NR, IK_COLS, IK_NC, INTS[0], sig, 2, Wm[0])
    info[6] = sig[0]
    info[7] = sig[1]
    same = True
    for i in range(N_SIG):
        info[13 + i] = sig[i]
        if same and sig[i] != REF_SIG[i]:
            same = False
            info[9] = i
    if same:
        info[8] = 1.0
    else:
        status |= 2
    return _limits_into(x, params, info, status)


@njit(cache=True, inline="always")
def _limits_into(x, params, info, status):
    if params[6] != 0.0:
        code = _rt._limit_code(x, LO, HI, CONE_RX, CONE_RY, CONE_COS)
    else:
        code = -1
    info[11] = code
    if code >= 0:
        status |= 4
    else:
        info[10] = 1.0
    return status


@njit(cache=True, inline="always")
def _workspace():
    """Scratch arrays of one solve (allocated once per call, or once per chunk of a batch)."""
    return (np.empty((2, N_EQ)), np.zeros((2, N_EQ, N_X)), np.empty((2, MB, MB)), np.empty((3, MV)),
            np.empty((N_EQ, max(N_OUT, 1))), np.empty((N_OUT, OPS.shape[0])),
            np.empty((N_OUT, ACT.shape[0])), np.empty((6, MM, MM)), np.empty((2, MV2)),
            np.empty((2, MV2), dtype=np.int64), np.empty(max(N_WELD, 1)))


@njit(cache=True, inline="always")
def _solve_ws(target, guess, params, x_out, info, mode, ws):
    fb, Jb, Wn, vn = ws[0], ws[1], ws[2], ws[3]
    for i in range(N_X):
        x_out[i] = guess[i]
    if mode == 2:
        fj_eval(x_out, fb[0], Jb[0])
        return _finish(x_out, Jb[0], _rt._norm2(fb[0]), 0, params, info, ws)
    if mode == 0:
        for k in range(OPS.shape[0]):
            x_out[OPS[k]] = target[k]
        res, it, f, J = _newton(x_out, IK_ROWS, IK_NR, IK_COLS, IK_NC, INTS[0], params,
                                fb[0], Jb[0], fb[1], Jb[1], Wn, vn, IK_FAST)
    else:
        for k in range(ACT.shape[0]):
            x_out[ACT[k]] = target[k]
        res, it, f, J = _newton(x_out, FK_ROWS, FK_NR, FK_COLS, FK_NC, INTS[1], params,
                                fb[0], Jb[0], fb[1], Jb[1], Wn, vn, False)
    return _finish(x_out, J, res, it, params, info, ws)


@njit(cache=True)
def solve(target, guess, params, x_out, info, mode):
    """One state. mode 0 (IK): target = x_op (n_op,); 1 (FK): target = q_a (n_a,);
    2 (measure): no solve, the checks at guess. guess (n_x,), x_out (n_x,), info (N_INFO,).
    Returns the status bits."""
    return _solve_ws(target, guess, params, x_out, info, mode, _workspace())


@njit(cache=True, parallel=True)
def solve_batch(T, G, params, X_out, INFO, ST, mode):
    """solve over rows: T (n, n_target), G (1 or n, n_x), X_out (n, n_x), INFO (n, N_INFO), ST (n,)."""
    n = X_out.shape[0]
    step = 1 if G.shape[0] == n else 0
    tstep = 1 if T.shape[0] == n else 0
    chunk = 64
    for c in prange((n + chunk - 1) // chunk):
        ws = _workspace()
        for i in range(c * chunk, min(n, (c + 1) * chunk)):
            ST[i] = _solve_ws(T[i * tstep], G[i * step], params, X_out[i], INFO[i], mode, ws)


@njit(cache=True, parallel=True)
def fj_batch(X, F, E):
    """F (n, n_eq) and E_k (n, n_eq, n_x) at the rows of X (n, n_x)."""
    for i in prange(X.shape[0]):
        for r in range(N_EQ):
            for c in range(N_X):
                E[i, r, c] = 0.0
        fj_eval(X[i], F[i], E[i])


@njit(cache=True)
def eliminate(x, Es, O, A, B):
    """Scaled E_k, oriented O, A, B (eq. 12-13) at x into Es, O, A, B; returns sigma_N."""
    f = np.empty(N_EQ)
    J = np.zeros((N_EQ, N_X))
    fj_eval(x, f, J)
    for i in range(N_EQ):
        for j in range(N_X):
            Es[i, j] = J[i, j] * RS[i] * CS[j]
    Wm = np.empty((6, MM, MM))
    vm = np.empty((2, MV2))
    im = np.empty((2, MV2), dtype=np.int64)
    return _rt._eliminate(J, RS, CS, ACT, PAS, OPS, NB_ROWS, NB_NR, NB_COLS, NB_NC, NB_RANK,
                          NB_PIV, INTS[2], INTS[5], O_REF, INTS[6], O, A, B, Wm, vm, im)
'''


# ======================================================================================
# Disk cache and the Kernels object.
# ======================================================================================


def cache_root() -> Path:
    """``$PARAKIN_CACHE/kernels`` or ``~/.cache/parakin/kernels``."""
    base = os.environ.get("PARAKIN_CACHE")
    root = Path(base) if base else Path.home() / ".cache" / "parakin"
    return root / "kernels"


def _this_source_hash() -> str:
    h = hashlib.sha256()
    here = Path(__file__).parent
    for name in MODEL_SOURCES:
        h.update(name.encode())
        h.update((here / name).read_bytes())
    return h.hexdigest()


MODEL_SOURCES = ("kernels.py", "symbolic.py", "rotations.py", "topology.py", "analysis.py",
                 "assembly.py", "elimination.py", "singularity.py")
"""Modules whose source shapes a generated file: any change to them gives a new key."""


def cache_key(mechanism) -> str:
    """sha256 of the mechanism's content, the generator version, the sources that build the
    model and the kernels (:data:`MODEL_SOURCES`), and the numba and sympy versions."""
    h = hashlib.sha256()
    for part in (repr(mechanism), GENERATOR_VERSION, _this_source_hash(), numba.__version__,
                 sp.__version__):
        h.update(part.encode())
        h.update(b"\0")
    return h.hexdigest()


def _write_atomic(path: Path, data: bytes) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def _module_name(name: str, key: str) -> str:
    safe = "".join(ch if ch.isalnum() else "_" for ch in name)
    return f"pk_{safe}_{key[:16]}"


@dataclass(frozen=True)
class CacheState:
    """How a kernel module was obtained."""

    directory: Path
    """The key directory holding the module, meta.json and numba's cache."""
    module_file: Path
    rebuilt: bool
    """True when the source was (re)generated in this process."""
    reason: str
    """Why it was (re)generated, or "cache hit"."""


def _check_cache(directory: Path, module_file: Path, key: str) -> str | None:
    """None when the cached source can be trusted, else the reason it cannot."""
    meta_file = directory / "meta.json"
    try:
        meta = json.loads(meta_file.read_text(encoding="utf-8"))
    except FileNotFoundError:
        return "no cached kernels"
    except (OSError, UnicodeDecodeError, ValueError) as e:
        return f"meta.json unreadable or garbled ({e})"
    if not isinstance(meta, dict) or meta.get("key") != key or meta.get("generator_version") != GENERATOR_VERSION:
        return "meta.json does not describe this mechanism and generator"
    try:
        data = module_file.read_bytes()
    except OSError as e:
        return f"kernel module unreadable ({e})"
    if hashlib.sha256(data).hexdigest() != meta.get("source_sha256"):
        return "kernel module does not match its recorded sha256"
    return _check_numba_index(directory)


def _check_numba_index(directory: Path) -> str | None:
    """numba's index files must unpickle (a garbled one would crash numba)."""
    import pickle

    pyc = directory / "__pycache__"
    if not pyc.is_dir():
        return None
    for index in pyc.glob("*.nbi"):
        try:
            with open(index, "rb") as fh:
                pickle.load(fh)
                pickle.loads(fh.read())
        except Exception as e:  # noqa: BLE001 - any failure means "do not trust"
            return f"numba cache index {index.name} garbled ({type(e).__name__})"
    return None


def prepare_module(model, analysis_fn: Callable[[], object], cache_dir: Path | None = None) -> CacheState:
    """Make sure a trusted kernel module for ``model`` exists on disk; (re)generate it if not."""
    key = cache_key(model.mechanism)
    root = cache_root() if cache_dir is None else Path(cache_dir)
    directory = root / key
    module_file = directory / f"{_module_name(model.mechanism.name, key)}.py"
    reason = _check_cache(directory, module_file, key)
    if reason is None:
        return CacheState(directory, module_file, False, "cache hit")
    try:
        directory.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise KinematicsError(
            f"cannot create the kernel cache directory {str(directory)!r} ({e}); set "
            f"PARAKIN_CACHE to a writable directory"
        ) from e
    _log.info("compiling the kinematic kernels of %s (once; cached in %s)", model.mechanism.name, directory)
    structure = build_structure(model, analysis_fn())
    source = generate_source(model, structure, key)
    shutil.rmtree(directory / "__pycache__", ignore_errors=True)
    data = source.encode("utf-8")
    _write_atomic(module_file, data)
    meta = {
        "key": key,
        "generator": GENERATOR,
        "generator_version": GENERATOR_VERSION,
        "numba": numba.__version__,
        "sympy": sp.__version__,
        "robot": model.mechanism.name,
        "robot_file": model.mechanism.source,
        "module": module_file.name,
        "source_sha256": hashlib.sha256(data).hexdigest(),
    }
    _write_atomic(directory / "meta.json", json.dumps(meta, indent=2).encode("utf-8"))
    return CacheState(directory, module_file, True, reason)


def _import_file(path: Path) -> ModuleType:
    name = path.stem
    loaded = sys.modules.get(name)
    if loaded is not None and getattr(loaded, "__file__", None) == str(path):
        # the module name carries the key: same name, same (verified) content
        return loaded
    spec = importlib.util.spec_from_file_location(name, path)
    if spec is None or spec.loader is None:
        raise KinematicsError(f"cannot import kernel module {str(path)!r}")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    try:
        spec.loader.exec_module(module)
    except BaseException:
        sys.modules.pop(name, None)
        raise
    return module


class Kernels:
    """Compiled kernels of one robot. Build with :func:`load_kernels` (or ``robot.kernels``).

    Compiled functions (numba dispatchers; they take preallocated outputs, the fastest way
    to call them from Python, see :meth:`new_outputs`):

    - ``solve(target, guess, params, x_out, info, mode) -> status`` with mode :data:`IK`
      (target = X_op), :data:`FK` (target = q_a) or :data:`MEASURE` (checks at ``guess``);
    - ``solve_batch(T, G, params, X_out, INFO, ST, mode)`` over rows (parallel);
    - ``f_eval(x, f)``, ``fj_eval(x, f, J)``, ``fj_batch(X, F, E)``,
      ``eliminate(x, Es, O, A, B) -> sigma_N``.

    ``status`` is 0 for a valid state, else a sum of :data:`S_NOT_CONVERGED`,
    :data:`S_WRONG_MODE`, :data:`S_LIMITS`, :data:`S_SINGULAR`, :data:`S_FALSE_ROOT`;
    ``info`` is laid out by the ``I_*`` constants and ``params`` by the ``P_*`` constants
    of this module. The methods :meth:`ik`, :meth:`fk`, :meth:`measure` and their
    ``*_batch`` forms are thin Python wrappers around ``solve`` / ``solve_batch``.
    """

    def __init__(self, module: ModuleType, structure_names: dict, state: CacheState) -> None:
        self.module = module
        self.cache = state
        self.key: str = module.KEY
        self.n_x: int = module.N_X
        self.n_eq: int = module.N_EQ
        self.n_info: int = module.N_INFO
        self.n_out: int = module.N_OUT
        self.active = np.array(module.ACT)
        self.passive = np.array(module.PAS)
        self.operational = np.array(module.OPS)
        self.x_ref = np.array(module.X_REF)
        self.ref_signature = np.array(module.REF_SIG)
        self.row_scale = np.array(module.RS)
        self.col_scale = np.array(module.CS)
        self.limit_names: tuple[str, ...] = structure_names["limits"]
        self.signature_labels: tuple[str, ...] = structure_names["signature"]
        self.weld_labels: tuple[str, ...] = structure_names["welds"]
        self.solve = module.solve
        self.solve_batch = module.solve_batch
        self.fj_batch = module.fj_batch
        self.f_eval = module.f_eval
        self.fj_eval = module.fj_eval
        self.eliminate = module.eliminate
        self.default_params = self.params()
        self._no_target = np.empty(0)
        self._no_targets = np.empty((1, 0))

    # -- single states and batches -----------------------------------------------------
    def ik(self, x_op, guess, params, x_out, info) -> int:
        """Inverse kinematics: ``solve(x_op, guess, params, x_out, info, IK)``."""
        return self.solve(x_op, guess, params, x_out, info, IK)

    def fk(self, q_a, guess, params, x_out, info) -> int:
        """Forward kinematics: ``solve(q_a, guess, params, x_out, info, FK)``."""
        return self.solve(q_a, guess, params, x_out, info, FK)

    def measure(self, x, params, info) -> int:
        """Residual, measures, working mode and limits at ``x`` (n_x,) into ``info``."""
        return self.solve(self._no_target, np.ascontiguousarray(x, dtype=float), params,
                          np.empty(self.n_x), info, MEASURE)

    def ik_batch(self, X_op, G, params, X_out, INFO, ST) -> None:
        """IK of every row of X_op (n, n_op) from G (1 or n, n_x) into X_out, INFO, ST (n,)."""
        self.solve_batch(X_op, G, params, X_out, INFO, ST, IK)

    def fk_batch(self, Q_a, G, params, X_out, INFO, ST) -> None:
        """FK of every row of Q_a (n, n_a) from G (1 or n, n_x)."""
        self.solve_batch(Q_a, G, params, X_out, INFO, ST, FK)

    def measure_batch(self, X, params, INFO, ST) -> None:
        """Checks at every row of X (n, n_x)."""
        self.solve_batch(self._no_targets, np.ascontiguousarray(X, dtype=float), params,
                         np.empty_like(X, dtype=float), INFO, ST, MEASURE)

    # -- helpers -----------------------------------------------------------------------
    @staticmethod
    def params(
        tol: float = DEFAULT_TOL,
        max_iter: int = DEFAULT_MAX_ITER,
        thresholds: dict[str, float] | None = None,
        max_step: float = DEFAULT_MAX_STEP,
        check_limits: bool = True,
        measure: bool = True,
    ) -> np.ndarray:
        """The ``params`` array (N_PARAMS,) of ``solve`` (see the ``P_*`` constants)."""
        from .singularity import DEFAULT_THRESHOLD

        th = {"N": DEFAULT_THRESHOLD, "A": DEFAULT_THRESHOLD, "B": DEFAULT_THRESHOLD, **(thresholds or {})}
        p = np.zeros(N_PARAMS)
        p[P_TOL], p[P_MAX_ITER], p[P_MAX_STEP] = tol, max_iter, max_step
        p[P_TH_N], p[P_TH_A], p[P_TH_B] = th["N"], th["A"], th["B"]
        p[P_CHECK_LIMITS] = 1.0 if check_limits else 0.0
        p[P_MEASURE] = 1.0 if measure else 0.0
        return p

    def new_outputs(self, n: int | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Preallocated (x_out, info): shapes (n_x,), (n_info,) or (n, n_x), (n, n_info)."""
        if n is None:
            return np.empty(self.n_x), np.empty(self.n_info)
        return np.empty((n, self.n_x)), np.empty((n, self.n_info))

    def residual(self, x: np.ndarray) -> np.ndarray:
        """F(x), (n_eq,)."""
        f = np.empty(self.n_eq)
        self.f_eval(np.ascontiguousarray(x, dtype=float), f)
        return f

    def jacobian(self, x: np.ndarray) -> np.ndarray:
        """E_k(x), (n_eq, n_x)."""
        f = np.empty(self.n_eq)
        J = np.zeros((self.n_eq, self.n_x))
        self.fj_eval(np.ascontiguousarray(x, dtype=float), f, J)
        return J

    def eliminated(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, float]:
        """(Es, O, A, B, sigma_N) at x: scaled E_k (n_eq, n_x), O (n_eq, k), A (k, n_op), B (k, n_a)."""
        Es = np.empty((self.n_eq, self.n_x))
        O = np.empty((self.n_eq, max(self.n_out, 1)))
        A = np.empty((self.n_out, len(self.operational)))
        B = np.empty((self.n_out, len(self.active)))
        sn = self.eliminate(np.ascontiguousarray(x, dtype=float), Es, O, A, B)
        return Es, O[:, : self.n_out], A, B, float(sn)

    def limit_name(self, code: int) -> str:
        """Description of the limit with code ``code`` (info[I_LIMIT])."""
        return self.limit_names[int(code)]

    def warm_up(self, batch: bool = False) -> None:
        """Load (or compile) the single-state kernels once, and the batch one if asked."""
        x, info = self.new_outputs()
        p = self.default_params
        self.ik(self.x_ref[self.operational], self.x_ref, p, x, info)
        self.eliminated(self.x_ref)
        self.residual(self.x_ref)
        if batch:
            X, INFO = self.new_outputs(1)
            self.ik_batch(self.x_ref[None, self.operational], self.x_ref[None, :], p, X, INFO,
                          np.empty(1, dtype=np.int64))


def load_kernels(model, analysis=None, *, cache_dir: str | Path | None = None) -> Kernels:
    """Compiled kernels of ``model`` (a SymbolicModel), from the disk cache or freshly generated.

    Args:
        model: the symbolic model.
        analysis: its :class:`~kinematics.analysis.ModelAnalysis`, or a callable returning
            it (only called when the kernels must be generated); default: analyze(model).
        cache_dir: directory holding one sub-directory per key (default :func:`cache_root`).
    """
    from .analysis import analyze

    if analysis is None:
        def analysis_fn():
            return analyze(model)
    elif callable(analysis):
        analysis_fn = analysis
    else:
        def analysis_fn():
            return analysis
    state = prepare_module(model, analysis_fn, None if cache_dir is None else Path(cache_dir))
    try:
        module = _import_file(state.module_file)
    except Exception as e:  # noqa: BLE001 - a module that does not import is not trusted
        shutil.rmtree(state.directory, ignore_errors=True)
        state = prepare_module(model, analysis_fn, None if cache_dir is None else Path(cache_dir))
        try:
            module = _import_file(state.module_file)
        except Exception as e2:
            raise KinematicsError(
                f"generated kernel module {str(state.module_file)!r} does not import: {e2}"
            ) from e2
        state = CacheState(state.directory, state.module_file, True,
                           f"cached module did not import ({type(e).__name__})")
    names = _names(model, module)
    return Kernels(module, names, state)


def _names(model, module: ModuleType) -> dict:
    """Limit and signature descriptions (cheap: no numerics)."""
    from .topology import JointKind, SerialLink

    labels = [f"{v.label} ({v.name})" for v in model.variables]
    limits = list(labels)
    lo, hi = np.array(module.LO), np.array(module.HI)
    for link in model.mechanism.links:
        if not isinstance(link, SerialLink):
            continue
        what = {"P": "stroke", "R": "range"}.get(link.joint.kind.value, "bound")
        for comp in link.joint.kind.components:
            i = model.variable(f"{link.name}.{comp}").index
            if math.isfinite(lo[i]) or math.isfinite(hi[i]):
                lo_s = _fmt(lo[i]) if math.isfinite(lo[i]) else "-"
                hi_s = _fmt(hi[i]) if math.isfinite(hi[i]) else "-"
                limits[i] = f"{what} of {labels[i]}: [{lo_s}, {hi_s}]"
    for link in model.mechanism.links:
        if isinstance(link, SerialLink) and link.joint.limits.cone is not None and \
                link.joint.kind in (JointKind.U, JointKind.S):
            limits.append(f"cone of {link.joint.kind.value} joint {link.name!r}: tilt <= "
                          f"{math.degrees(link.joint.limits.cone):g} deg")
    rows = np.array(module.IK_ROWS)
    nr = np.array(module.IK_NR)
    sig = ["det A", "det B"]
    for b in range(int(module.IK_NB)):
        cons = sorted({model.equations[int(r)].constraint for r in rows[b, : nr[b]]})
        sig.append(f"det of the leg block of {', '.join(cons)}")
    from .topology import ConstraintKind

    welds = tuple(c.label for c in model.mechanism.constraints if c.kind is ConstraintKind.LINK)
    return {"limits": tuple(limits), "signature": tuple(sig), "welds": welds}
