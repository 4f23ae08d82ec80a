"""Code generator of the kernel modules: a model and its structure in, Python source text out.

The text is deterministic (sympy ``cse`` with canonical order, a printer whose floats
round-trip, sorted symbols): the constants of the robot (sizes, scales, blocks, limits,
reference orientation and signature), its expressions (F, the non-zero entries of E_k,
the weld traces, a straight-line Newton step where every leg block is small and square),
then the solve-and-measure routines shared by every robot (:data:`SOLVE_ROUTINES`),
which call the compiled helpers of :mod:`kinematics.kernels.numerics`.
"""

from __future__ import annotations

import math

import numpy as np
import sympy as sp
from sympy.printing.pycode import PythonCodePrinter

from ..description.topology import ConstraintKind
from ..model.symbolic import placement_matrix
from .layout import I_SIGNATURE
from .reference import numpy_eliminate, numpy_signature, orientation_flip
from .structure import KernelStructure

GENERATOR = "kinematics.kernels"
"""Name written in the banner of every generated file."""

GENERATOR_VERSION = "2"
"""Bumped whenever the generated code changes shape."""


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
    welds = [c for c in model.mechanism.constraints if c.kind is ConstraintKind.LINK]
    if not welds:
        return 0, ["pass"]
    exprs = []
    for c in welds:
        Rc = placement_matrix(c.placement)[:3, :3]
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
            lines.append(f"ok, {', '.join(ys)} = rt.solve{n}_entries({', '.join(args + rhs)})")
            lines += ["if not ok:", "    return False"]
        for j, c in enumerate(cols):
            lines.append(f"dx[{c}] = y{j} * {cs[c]!r}")
    lines.append("return True")
    return True, lines


def generate_source(model, structure: KernelStructure, key: str) -> str:
    """The text of the kernel module of ``model`` (deterministic)."""
    printer = _Printer({"fully_qualified_modules": True, "standard": "python3"})
    f_lines, fj_lines = _expression_code(model, printer)
    n_weld, weld_lines = _weld_code(model, printer)
    fast, fast_lines = _fast_step_code(structure)
    lines = [
        *_header(model.mechanism, key),
        *_size_constants(model.mechanism, structure, key),
        *_block_constants(structure),
        *_reference_constants(model, structure, n_weld, fast),
        *_function("f_eval(x, f)", "F(x) into f (n_eq,).", f_lines),
        *_function("fj_eval(x, f, J)",
                   "F(x) into f (n_eq,) and the non-zero entries of E_k(x) into J (n_eq, n_x).", fj_lines),
        *_function("_ik_fast_step(J, f, dx)",
                   "Newton step of the inverse kinematics, leg block by leg block (False: singular).",
                   fast_lines),
        *_function("weld_eval(x, w)",
                   "trace(Rc^T Ri^T Rj) of each link-coincidence constraint into w (3 when welded).",
                   weld_lines),
        "",
        SOLVE_ROUTINES,
    ]
    return "\n".join(lines).rstrip() + "\n"


def _header(mech, key: str) -> list[str]:
    """Banner (generator, robot file, key), lint opt-out, docstring and imports."""
    return [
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
        "from kinematics.kernels import numerics as rt",
        "",
    ]


def _size_constants(mech, st: KernelStructure, key: str) -> list[str]:
    """Sizes, the indices of q_a, q_p, X_op, the scaling and the joint limits."""
    cones = st.cones
    return [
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
    ]


def _block_constants(st: KernelStructure) -> list[str]:
    """The blocks of the IK and FK Newton steps and of N (padded rows and columns), and the generic ranks."""
    lines = []
    for prefix, blocks in (("IK", st.ik_blocks), ("FK", st.fk_blocks), ("NB", st.n_blocks)):
        rows, n_rows = _padded(blocks, 0)
        cols, n_cols = _padded(blocks, 1)
        lines += [
            f"{prefix}_ROWS = {_array(rows, 'int64')}",
            f"{prefix}_NR = {_array(n_rows, 'int64')}",
            f"{prefix}_COLS = {_array(cols, 'int64')}",
            f"{prefix}_NC = {_array(n_cols, 'int64')}",
        ]
        if prefix != "NB":
            lines.append(f"{prefix}_NB = {len(blocks)}")
    piv, _ = _padded([(p,) for p in st.n_block_pivots], 0)
    return [
        *lines,
        f"NB_RANK = {_array(st.n_block_ranks, 'int64')}",
        f"NB_PIV = {_array(piv, 'int64')}",
        f"RANK_N = {st.rank_N}",
        f"RANK_A = {st.rank_A}",
        f"RANK_B = {st.rank_B}",
        f"N_RED = {st.n_redundant}",
    ]


def _reference_constants(model, st: KernelStructure, n_weld: int, fast: bool) -> list[str]:
    """Orientation of O, working mode and scratch sizes, from the numpy reference at the reference configuration."""
    x_ref = np.array(st.x_ref)
    J_ref = model.jacobian_numeric(x_ref)
    flip = orientation_flip(st, J_ref)
    _, O_ref, A_ref, B_ref, _ = numpy_eliminate(st, J_ref, None, flip)
    ref_sig = numpy_signature(st, J_ref, A_ref, B_ref)
    O_ref_out = O_ref if st.n_redundant and O_ref.size else np.zeros((1, 1))
    blocks = [*st.ik_blocks, *st.fk_blocks, *st.n_blocks]
    mb = max([1, *(max(len(r), len(c)) for r, c in (*st.ik_blocks, *st.fk_blocks))])
    mm = max([1, st.n_eq, len(st.active) + len(st.operational),
              *(max(len(r), len(c)) for r, c in blocks)])
    return [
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
    ]


def _function(signature: str, doc: str, body: list[str]) -> list[str]:
    """One compiled function of the module, after two blank lines."""
    return ["", "", "@njit(cache=True)", f"def {signature}:", f'    """{doc}"""', *("    " + ln for ln in body)]


SOLVE_ROUTINES = '''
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
    res = rt.norm2(f)
    merit = rt.scaled_norm(f, RS)
    it = 0
    # Iterate to 1e-2 tol (one more quadratic step is cheap); when rounding stops the
    # decrease first, the line search ends the loop and ``res <= tol`` decides.
    tol_stop = 1e-2 * tol
    while not (res <= tol_stop) and it < max_iter:
        if not (fast and _ik_fast_step(J, f, dx)):
            rt.block_newton_step(J, f, RS, CS, rows, nr, cols, nc, nb, dx, W, G, v)
        t = rt.step_length(dx, CS, max_step)
        accepted = False
        for _ in range(30):
            for i in range(N_X):
                xn[i] = x[i] + t * dx[i]
            fj_eval(xn, fn, Jn)
            mn = rt.scaled_norm(fn, RS)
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
        res = rt.norm2(f)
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
    sn = rt.oriented_elimination(J, RS, CS, ACT, PAS, OPS, NB_ROWS, NB_NR, NB_COLS, NB_NC, NB_RANK,
                                 NB_PIV, INTS[2], INTS[5], O_REF, INTS[6], O, A, B, Wm, vm, im)
    sa = rt.ranked_singular_value(A, INTS[3], Wm[0], vm[0])
    sb = rt.ranked_singular_value(B, INTS[4], Wm[0], vm[0])
    info[3] = sn
    info[4] = sa
    info[5] = sb
    if sn < params[2] or sa < params[3] or sb < params[4]:
        status |= 8
    sig = im[1]
    sig[0] = rt.square_det_sign(A, Wm[0])
    sig[1] = rt.square_det_sign(B, Wm[0])
    rt.leg_signs(J, IK_ROWS, IK_NR, IK_COLS, IK_NC, INTS[0], sig, 2, Wm[0])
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
        code = rt.limit_code(x, LO, HI, CONE_RX, CONE_RY, CONE_COS)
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
        return _finish(x_out, Jb[0], rt.norm2(fb[0]), 0, params, info, ws)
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
    return rt.oriented_elimination(J, RS, CS, ACT, PAS, OPS, NB_ROWS, NB_NR, NB_COLS, NB_NC, NB_RANK,
                                   NB_PIV, INTS[2], INTS[5], O_REF, INTS[6], O, A, B, Wm, vm, im)
'''
"""The solve-and-measure routines every module ends with: identical for every robot, they read
the constants above it."""
