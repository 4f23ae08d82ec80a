"""Compiled linear algebra shared by every generated kernel module (numba, cached once).

Small dense helpers (closed-form 2x2/3x3 solves and singular values, LU, one-sided
Jacobi), the block Newton step, the oriented elimination of the passive variables
(O, A = O^T K, B = O^T M, eq. 12-13) and the working-mode and limit checks. Generated
modules call them as ``rt.<name>`` (``from kinematics.kernels import numerics as rt``);
their integer arguments come through arrays so that numba types them as int64 and
compiles each helper once for every robot.
"""

from __future__ import annotations

import math

from numba import njit


@njit(cache=True)
def norm2(v):
    s = 0.0
    for i in range(v.shape[0]):
        s += v[i] * v[i]
    return math.sqrt(s)


@njit(cache=True)
def scaled_norm(f, RS):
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
def solve_small(A, b, n):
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
def solve3_entries(a00, a01, a02, a10, a11, a12, a20, a21, a22, b0, b1, b2):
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
def solve2_entries(a00, a01, a10, a11, b0, b1):
    """Solve a 2x2 system given by its entries; returns (ok, y0, y1)."""
    det = a00 * a11 - a01 * a10
    sc = max(abs(a00), abs(a01), abs(a10), abs(a11))
    if not (abs(det) > 1e-14 * sc * sc):
        return False, 0.0, 0.0
    return True, (a11 * b0 - a01 * b1) / det, (a00 * b1 - a10 * b0) / det


@njit(cache=True)
def singular_values_3x3(W):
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
def singular_values_2x2(W):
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
def _one_sided_jacobi(W, d, m, V, want_v, s):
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
def _order_descending(s, m, order):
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
def block_newton_step(J, f, RS, CS, rows, nr, cols, nc, nb, dx, W, G, v):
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
            ok = solve_small(W, v, n)
            if ok:
                for j in range(n):
                    c = cols[b, j]
                    dx[c] = v[j] * CS[c]
        if not ok:
            _damped_block_step(J, f, RS, CS, rows, cols, b, m, n, dx, W, G, v)


@njit(cache=True)
def _damped_block_step(J, f, RS, CS, rows, cols, b, m, n, dx, W, G, v):
    """Damped Gauss-Newton step of block b: minimum-norm when under-determined, else least squares.

    For blocks that are not square, or square and singular (then damped more strongly).
    """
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
        if solve_small(G, v, m):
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
        if solve_small(G, v, n):
            for j in range(n):
                c = cols[b, j]
                dx[c] = v[j] * CS[c]


@njit(cache=True)
def step_length(dx, CS, max_step):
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
def _leg_null_vector(J, RS, CS, PAS, NB_ROWS, NB_COLS, b, m, n, r, O0, col, svals, n_sv):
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
def oriented_elimination(J, RS, CS, ACT, PAS, OPS, NB_ROWS, NB_NR, NB_COLS, NB_NC, NB_RANK, NB_PIV,
                         RANK_N, N_RED, O_REF, FLIP, O, A, B, Wm, vm, im):
    """Oriented left null space O of the scaled N, A = O^T K, B = O^T M; returns sigma_N.

    ``J`` is the unscaled E_k (n_eq, n_x); scaling D_r E_k D_c is applied on the fly.
    Outputs ``O`` (n_eq, k), ``A`` (k, n_op), ``B`` (k, n_a), k = n_eq - rank N - n_red.
    Scratch: ``Wm`` (>= 6, MM, MM), ``vm`` (>= 2, MV), ``im`` (>= 2, MV) with
    MM >= max(n_eq, n_a + n_op, block sizes) and MV >= n_eq + n_p.

    The common path (leg blocks in closed form, no redundant equations) stays in this
    function; the other blocks and the redundant removal are steps of their own. Cutting
    the common path into calls was measured to cost 8-14 % of the batched measures.
    """
    n_eq = J.shape[0]
    k0 = n_eq - RANK_N
    O0 = Wm[0]
    svals = vm[1]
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
        if n > 0 and _leg_null_vector(J, RS, CS, PAS, NB_ROWS, NB_COLS, b, m, n, r, O0, col, svals, n_sv):
            n_sv += min(m, n)
        elif n > 0:
            n_sv = _jacobi_null_block(J, RS, CS, PAS, NB_ROWS, NB_COLS, NB_PIV, b, m, n, r, O0, col, svals,
                                      n_sv, Wm[1], Wm[2], Wm[3], vm[0], im[0])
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
        _remove_redundant(J, RS, CS, ACT, OPS, O0, k0, k, O_REF, O, Wm[4], Wm[5], Wm[1], vm[0], im[0])
        _dense_products(J, RS, CS, ACT, OPS, O, k, A, B)
        return sigma_n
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


@njit(cache=True)
def _jacobi_null_block(J, RS, CS, PAS, NB_ROWS, NB_COLS, NB_PIV, b, m, n, r, O0, col, svals, n_sv, W, V,
                       Mo, s, order):
    """Null vectors of block b of N by one-sided Jacobi on its transpose, oriented; returns the new n_sv."""
    for j in range(n):
        c = PAS[NB_COLS[b, j]]
        for i in range(m):
            rr = NB_ROWS[b, i]
            W[j, i] = J[rr, c] * RS[rr] * CS[c]
    _one_sided_jacobi(W, n, m, V, True, s)
    _order_descending(s, m, order)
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
    return n_sv


@njit(cache=True)
def _remove_redundant(J, RS, CS, ACT, OPS, O0, k0, k, O_REF, O, C, V2, D, s, order):
    """O[:, :k] <- the k directions of O0 along which O0^T [M K] is largest, oriented against O_REF.

    The other k0 - k directions combine redundant equations: they annihilate M and K too.
    C, V2, D, s, order are scratch.
    """
    n_eq = J.shape[0]
    n_a = ACT.shape[0]
    p = n_a + OPS.shape[0]
    for t in range(k0):
        for j in range(p):
            c = ACT[j] if j < n_a else OPS[j - n_a]
            a = 0.0
            for i in range(n_eq):
                a += O0[i, t] * J[i, c] * RS[i]
            C[j, t] = a * CS[c]
    _one_sided_jacobi(C, p, k0, V2, True, s)
    _order_descending(s, k0, order)
    for i in range(n_eq):
        for t in range(k):
            a = 0.0
            for u in range(k0):
                a += O0[i, u] * V2[u, order[t]]
            O[i, t] = a
    if k > 0:
        for t in range(k):
            for u in range(k):
                a = 0.0
                for i in range(n_eq):
                    a += O[i, t] * O_REF[i, u]
                D[t, u] = a
        if _det_sign(D, k) < 0:
            for i in range(n_eq):
                O[i, k - 1] *= -1.0


@njit(cache=True)
def _dense_products(J, RS, CS, ACT, OPS, O, k, A, B):
    """A = O^T K and B = O^T M (scaled) for a dense O[:, :k]."""
    n_eq = J.shape[0]
    for t in range(k):
        for j in range(OPS.shape[0]):
            a = 0.0
            c = OPS[j]
            for i in range(n_eq):
                a += O[i, t] * J[i, c] * RS[i]
            A[t, j] = a * CS[c]
        for j in range(ACT.shape[0]):
            a = 0.0
            c = ACT[j]
            for i in range(n_eq):
                a += O[i, t] * J[i, c] * RS[i]
            B[t, j] = a * CS[c]


@njit(cache=True)
def ranked_singular_value(X, rank, W, s):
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
        ok, s1, s2, s3 = singular_values_3x3(W)
        if ok:
            return s1 if rank == 1 else (s2 if rank == 2 else s3)
    if dd == 2 and mm == 2:
        s[0], s[1] = singular_values_2x2(W)
        return s[rank - 1]
    if mm == 1:
        a = 0.0
        for i in range(dd):
            a += W[i, 0] * W[i, 0]
        return math.sqrt(a)
    _one_sided_jacobi(W, dd, mm, W, False, s)
    return _kth_largest(s, mm, rank)


@njit(cache=True)
def square_det_sign(X, W):
    """Sign of det X where X is square and not empty, else 0; W scratch."""
    n = X.shape[0]
    if n != X.shape[1] or n == 0:
        return 0
    for i in range(n):
        for j in range(n):
            W[i, j] = X[i, j]
    return _det_sign_small(W, n)


@njit(cache=True)
def leg_signs(J, rows, nr, cols, nc, nb, sig, offset, W):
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
def limit_code(x, LO, HI, CONE_RX, CONE_RY, CONE_COS):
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
