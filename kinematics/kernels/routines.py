"""The compiled solve-and-measure routines shared by every robot (numba, compiled once per machine).

Nothing here depends on a robot: the topology's expressions come as the addresses of its
compiled ``fj`` and ``weld`` (:mod:`kinematics.kernels.generator`), called through a
function pointer, and everything a geometry fixes (p, scaling, blocks, ranks, limits,
reference orientation and signature) comes in two arrays, ``gf`` (float64) and ``gi``
(int64), laid out by :mod:`kinematics.kernels.layout` and filled by
:mod:`kinematics.kernels.binding`. So a new geometry, or a new robot of a known
topology, compiles nothing. Entry points (compiled on first use, cached on disk):

- ``solve(target, guess, params, x_out, info, mode, gf, gi) -> status`` (one state);
- ``solve_batch(T, G, params, X_out, INFO, ST, mode, gf, gi)`` (parallel over rows);
- ``evaluate(x, f, J, gf, gi)``: F and E_k at one state; ``evaluate_batch(X, F, E, gf, gi)``;
- ``eliminate(x, Es, O, A, B, gf, gi) -> sigma_N``: scaled E_k, oriented O, A, B;
- ``weld_traces(x, w, gf, gi)``.
"""

from __future__ import annotations

import numpy as np
from llvmlite import ir
from numba import njit, prange, types
from numba.extending import intrinsic

from . import layout as L
from . import numerics as rt

_jit = njit(error_model="numpy", no_cpython_wrapper=True, no_cfunc_wrapper=True)
_glue = njit(error_model="numpy", no_cpython_wrapper=True, no_cfunc_wrapper=True, inline="always")
"""Small steps with one caller (or views of the geometry arrays) are inlined by numba: every
separately compiled function re-optimizes the code it calls, so fewer levels compile faster."""


@intrinsic
def call_fj(typingctx, address, x, p, f, J):
    """Call the compiled ``fj(x, p, f, J)`` at ``address`` on the arrays' data (C-contiguous float64)."""
    sig = types.void(address, x, p, f, J)

    def codegen(context, builder, signature, args):
        ptrs = [context.make_array(t)(context, builder, v).data for t, v in zip(signature.args[1:], args[1:],
                                                                                 strict=True)]
        fnty = ir.FunctionType(ir.VoidType(), [ir.DoubleType().as_pointer()] * 4)
        builder.call(builder.inttoptr(args[0], fnty.as_pointer()), ptrs)
        return context.get_dummy_value()

    return sig, codegen


@intrinsic
def call_weld(typingctx, address, x, p, w):
    """Call the compiled ``weld(x, p, w)`` at ``address``."""
    sig = types.void(address, x, p, w)

    def codegen(context, builder, signature, args):
        ptrs = [context.make_array(t)(context, builder, v).data for t, v in zip(signature.args[1:], args[1:],
                                                                                 strict=True)]
        fnty = ir.FunctionType(ir.VoidType(), [ir.DoubleType().as_pointer()] * 3)
        builder.call(builder.inttoptr(args[0], fnty.as_pointer()), ptrs)
        return context.get_dummy_value()

    return sig, codegen


# -- views of the geometry arrays --------------------------------------------------------
@_glue
def fill(v, start, stop, value):
    """v[start:stop] = value (a loop: numba's slice assignment compiles shape-error formatting)."""
    for i in range(start, stop):
        v[i] = value


@_glue
def ints(gi, slot):
    """The int array described at ``slot`` of gi (1-D)."""
    o = gi[slot]
    return gi[o:o + gi[slot + 1] * gi[slot + 2]]


@_glue
def ints2(gi, slot):
    """The int array described at ``slot`` of gi (2-D)."""
    o = gi[slot]
    return gi[o:o + gi[slot + 1] * gi[slot + 2]].reshape((gi[slot + 1], gi[slot + 2]))


@_glue
def floats(gf, gi, slot):
    """The float array described at ``slot`` of gi (1-D view of gf)."""
    o = gi[slot]
    return gf[o:o + gi[slot + 1] * gi[slot + 2]]


@_glue
def floats2(gf, gi, slot):
    """The float array described at ``slot`` of gi (2-D view of gf)."""
    o = gi[slot]
    return gf[o:o + gi[slot + 1] * gi[slot + 2]].reshape((gi[slot + 1], gi[slot + 2]))


@_glue
def fj_at(x, f, J, gf, gi):
    """F (n_rows,) and the non-zero entries of E_k into f, J at x; the geometry's trivial rows are zeroed."""
    call_fj(gi[L.G_FJ], x, floats(gf, gi, L.F_P), f, J)
    trivial = ints(gi, L.A_TRIVIAL)
    for i in range(trivial.shape[0]):
        f[trivial[i]] = 0.0


@_glue
def scale_into(J, gf, gi, Es):
    """Es = D_r E_k D_c (length rows divided by L, length columns multiplied by L)."""
    RS, CS = floats(gf, gi, L.F_RS), floats(gf, gi, L.F_CS)
    for i in range(J.shape[0]):
        for j in range(J.shape[1]):
            Es[i, j] = J[i, j] * RS[i] * CS[j]


# -- one solve ---------------------------------------------------------------------------
@_jit
def workspace(gi):
    """Scratch arrays of one solve (allocated once per call, or once per chunk of a batch)."""
    n_x, n_rows, n_out = gi[L.G_NX], gi[L.G_NROWS], gi[L.G_NOUT]
    mb, mm = gi[L.G_MB], gi[L.G_MM]
    mv, mv2 = max(mb, n_x), n_rows + n_x + 1
    return (np.empty((2, n_rows)), np.zeros((2, n_rows, n_x)), np.empty((2, mb, mb)), np.empty((3, mv)),
            np.empty((n_rows, n_x)), np.empty((n_rows, max(n_out, 1))), np.empty((n_out, gi[L.A_OPS + 1])),
            np.empty((n_out, gi[L.A_ACT + 1])), np.empty((6, mm, mm)), np.empty((2, mv2)),
            np.empty((3, mv2), dtype=np.int64), np.empty(max(gi[L.G_NWELD], 1)))


@_jit
def newton(x, mode, params, gf, gi, ws):
    """Damped Newton on the IK (mode 0) or FK (mode 1) blocks from x; returns (||F||_2, iterations, which buffer)."""
    base = L.A_IK_ROWS if mode == 0 else L.A_FK_ROWS
    rows, nr, cols, nc = ints2(gi, base), ints(gi, base + 3), ints2(gi, base + 6), ints(gi, base + 9)
    RS, CS = floats(gf, gi, L.F_RS), floats(gf, gi, L.F_CS)
    fb, Jb, Wn, vn = ws[0], ws[1], ws[2], ws[3]
    n_x = x.shape[0]
    dx, xn = vn[1][:n_x], vn[2][:n_x]
    cur = 0
    fj_at(x, fb[cur], Jb[cur], gf, gi)
    res = rt.norm2(fb[cur], fb.shape[1])
    merit = rt.scaled_norm(fb[cur], RS)
    it = 0
    # Iterate to 1e-2 tol (one more quadratic step is cheap); when rounding stops the
    # decrease first, the line search ends the loop and ``res <= tol`` decides.
    while not (res <= 1e-2 * params[L.P_TOL]) and it < int(params[L.P_MAX_ITER]):
        rt.block_newton_step(Jb[cur], fb[cur], RS, CS, rows, nr, cols, nc, dx, Wn[0], Wn[1], vn[0])
        t = rt.step_length(dx, CS, params[L.P_MAX_STEP])
        accepted = False
        mn = merit
        for _ in range(30):
            for i in range(n_x):
                xn[i] = x[i] + t * dx[i]
            fj_at(xn, fb[1 - cur], Jb[1 - cur], gf, gi)
            mn = rt.scaled_norm(fb[1 - cur], RS)
            if mn < merit:
                accepted = True
                break
            t *= 0.5
        it += 1
        if not accepted:
            break
        for i in range(n_x):
            x[i] = xn[i]
        cur = 1 - cur
        merit = mn
        res = rt.norm2(fb[cur], fb.shape[1])
    return res, it, cur


@_glue
def false_root(x, gf, gi, w):
    """Index of the first link-coincidence constraint met by a half-turn (trace(E) < 1), or -1."""
    n_weld = gi[L.G_NWELD]
    if n_weld == 0:
        return -1
    call_weld(gi[L.G_WELD], x, floats(gf, gi, L.F_P), w)
    for i in range(n_weld):
        if not (w[i] >= 1.0):
            return i
    return -1


@_glue
def measures_into(x, J, params, info, gf, gi, ws):
    """sigma of N, A, B, the working-mode signature and its comparison into info; returns status bits."""
    Es, O, A, B, Wm, vm, im = ws[4], ws[5], ws[6], ws[7], ws[8], ws[9], ws[10]
    scale_into(J, gf, gi, Es)
    sn = eliminate_scaled(Es, O, A, B, Wm, vm, im, gf, gi)
    sa = rt.ranked_singular_value(A, gi[L.G_RANK_A], Wm[0], Wm[1], vm[0])
    sb = rt.ranked_singular_value(B, gi[L.G_RANK_B], Wm[0], Wm[1], vm[0])
    info[L.I_SIGMA_N], info[L.I_SIGMA_A], info[L.I_SIGMA_B] = sn, sa, sb
    status = 0
    if sn < params[L.P_TH_N] or sa < params[L.P_TH_A] or sb < params[L.P_TH_B]:
        status |= L.S_SINGULAR
    sig = im[1]
    sig[0] = rt.square_det_sign(A, Wm[0])
    sig[1] = rt.square_det_sign(B, Wm[0])
    rows, nr, cols, nc = ints2(gi, L.A_IK_ROWS), ints(gi, L.A_IK_NR), ints2(gi, L.A_IK_COLS), ints(gi, L.A_IK_NC)
    rt.leg_signs(J, rows, nr, cols, nc, sig, 2, Wm[0])
    info[L.I_DET_A], info[L.I_DET_B] = sig[0], sig[1]
    ref = ints(gi, L.A_REF_SIG)
    same = True
    for i in range(ref.shape[0]):
        info[L.I_SIGNATURE + i] = sig[i]
        if same and sig[i] != ref[i]:
            same = False
            info[L.I_MODE_ENTRY] = i
    if same:
        info[L.I_IN_MODE] = 1.0
    else:
        status |= L.S_WRONG_MODE
    return status


@_jit
def finish(x, J, res, it, params, info, gf, gi, ws):
    """Fill info (see the I_* constants) and return the status bits."""
    fill(info, 0, info.shape[0], 0.0)
    info[L.I_RESIDUAL] = res
    info[L.I_ITERATIONS] = it
    info[L.I_MODE_ENTRY] = -1.0
    info[L.I_LIMIT] = -1.0
    info[L.I_FALSE_ROOT] = -1.0
    weld = false_root(x, gf, gi, ws[11]) if res <= params[L.P_TOL] else -1
    if not (res <= params[L.P_TOL]) or weld >= 0:
        info[L.I_FALSE_ROOT] = weld
        fill(info, L.I_SIGMA_N, L.I_DET_B + 1, np.nan)
        info[L.I_LIMITS_OK] = np.nan
        return L.S_NOT_CONVERGED | (L.S_FALSE_ROOT if weld >= 0 else 0)
    info[L.I_CONVERGED] = 1.0
    if params[L.P_MEASURE] == 0.0:
        fill(info, L.I_SIGMA_N, L.I_MODE_ENTRY + 1, np.nan)
        fill(info, L.I_SIGNATURE, info.shape[0], np.nan)
        status = 0
    else:
        status = measures_into(x, J, params, info, gf, gi, ws)
    code = -1
    if params[L.P_CHECK_LIMITS] != 0.0:
        code = rt.limit_code(x, floats(gf, gi, L.F_LO), floats(gf, gi, L.F_HI), ints(gi, L.A_CONE_RX),
                             ints(gi, L.A_CONE_RY), floats(gf, gi, L.F_CONE_COS))
    info[L.I_LIMIT] = code
    if code >= 0:
        status |= L.S_LIMITS
    else:
        info[L.I_LIMITS_OK] = 1.0
    return status


@_jit
def solve_ws(target, guess, params, x_out, info, mode, gf, gi, ws):
    """:func:`solve` with given scratch arrays ``ws`` (:func:`workspace`)."""
    for i in range(x_out.shape[0]):
        x_out[i] = guess[i]
    if mode == L.MEASURE:
        fj_at(x_out, ws[0][0], ws[1][0], gf, gi)
        return finish(x_out, ws[1][0], rt.norm2(ws[0][0], ws[0].shape[1]), np.int64(0), params, info, gf, gi, ws)
    given = ints(gi, L.A_OPS if mode == L.IK else L.A_ACT)
    for k in range(given.shape[0]):
        x_out[given[k]] = target[k]
    res, it, cur = newton(x_out, mode, params, gf, gi, ws)
    return finish(x_out, ws[1][cur], res, it, params, info, gf, gi, ws)


@njit(cache=True, error_model="numpy")
def solve(target, guess, params, x_out, info, mode, gf, gi):
    """One state. mode 0 (IK): target = x_op (n_op,); 1 (FK): target = q_a (n_a,); 2 (measure):
    no solve, the checks at guess. guess, x_out (n_x,), info (n_info,). Returns the status bits."""
    return solve_ws(target, guess, params, x_out, info, mode, gf, gi, workspace(gi))


@njit(cache=True, parallel=True, error_model="numpy")
def solve_batch(T, G, params, X_out, INFO, ST, mode, gf, gi):
    """solve over rows: T (n, n_target), G (1 or n, n_x), X_out (n, n_x), INFO (n, n_info), ST (n,)."""
    n = X_out.shape[0]
    step = 1 if G.shape[0] == n else 0
    tstep = 1 if T.shape[0] == n else 0
    chunk = 64
    for c in prange((n + chunk - 1) // chunk):
        ws = workspace(gi)
        for i in range(c * chunk, min(n, (c + 1) * chunk)):
            ST[i] = solve_ws(T[i * tstep], G[i * step], params, X_out[i], INFO[i], mode, gf, gi, ws)


# -- evaluations -------------------------------------------------------------------------
@njit(cache=True, error_model="numpy")
def evaluate(x, f, J, gf, gi):
    """F(x) into f (n_rows,) and the non-zero entries of E_k(x) into J (n_rows, n_x)."""
    fj_at(x, f, J, gf, gi)


@njit(cache=True, parallel=True, error_model="numpy")
def evaluate_batch(X, F, E, gf, gi):
    """F (n, n_rows) and E_k (n, n_rows, n_x) at the rows of X (n, n_x)."""
    for i in prange(X.shape[0]):
        for r in range(E.shape[1]):
            for c in range(E.shape[2]):
                E[i, r, c] = 0.0
        fj_at(X[i], F[i], E[i], gf, gi)


@_glue
def eliminate_scaled(Es, O, A, B, Wm, vm, im, gf, gi):
    """Oriented O, A, B from the scaled E_k; returns sigma_N."""
    return rt.oriented_elimination(
        Es, ints(gi, L.A_ACT), ints(gi, L.A_PAS), ints(gi, L.A_OPS), ints2(gi, L.A_NB_ROWS), ints(gi, L.A_NB_NR),
        ints2(gi, L.A_NB_COLS), ints(gi, L.A_NB_NC), ints(gi, L.A_NB_RANK), ints2(gi, L.A_NB_PIV),
        gi[L.G_RANK_N], gi[L.G_NRED], gi[L.G_NEQ], floats2(gf, gi, L.F_O_REF), gi[L.G_FLIP], O, A, B, Wm, vm, im)


@njit(cache=True, error_model="numpy")
def eliminate(x, Es, O, A, B, gf, gi):
    """Scaled E_k, oriented O, A, B (eq. 12-13) at x into Es (n_rows, n_x), O (n_rows, k), A, B; returns sigma_N."""
    ws = workspace(gi)
    fj_at(x, ws[0][0], ws[1][0], gf, gi)
    scale_into(ws[1][0], gf, gi, Es)
    return eliminate_scaled(Es, O, A, B, ws[8], ws[9], ws[10], gf, gi)


@njit(cache=True, error_model="numpy")
def weld_traces(x, w, gf, gi):
    """trace(Rc^T Ri^T Rj) of each link-coincidence constraint into w (n_weld,)."""
    if gi[L.G_NWELD] > 0:
        call_weld(gi[L.G_WELD], x, floats(gf, gi, L.F_P), w)


ENTRY_POINTS = ("solve", "solve_batch", "evaluate", "evaluate_batch", "eliminate", "weld_traces")
"""The cached entry points (the helpers are compiled with them)."""
