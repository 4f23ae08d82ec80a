"""Layout of the arrays the compiled kernels exchange: ``params``, ``info``, status bits, modes."""

from __future__ import annotations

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
P_SEED = 8
"""1.0 to start the IK of each closed-form leg (:mod:`kinematics.kernels.legs`) from its closed form
on the guess's branch, 0.0 to start from the guess itself (as a search from many seeds needs)."""
N_PARAMS = 9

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

# Layout of the geometry arrays ``gf`` (float64) and ``gi`` (int64): everything a geometry
# binds (kinematics.kernels.binding), read by the shared routines (kinematics.kernels.routines).
# ``gi`` starts with the scalars G_*, then one (offset, rows, columns) descriptor per array
# of GI_ARRAYS (offsets into gi) and of GF_ARRAYS (offsets into gf), then one (offset, d0,
# d1, d2) descriptor per scratch array of WF_ARRAYS and WI_ARRAYS (offsets into the
# workspaces ``wf``, ``wi`` of one solve), then the int arrays.
G_LEN_GI = 0
"""Length of gi."""
G_LEN_GF = 1
"""Length of gf."""
G_LEN_WF = 2
"""Length of the float workspace of one solve."""
G_LEN_WI = 3
"""Length of the int workspace of one solve."""
G_NX = 4
"""dim X."""
G_NROWS = 5
"""Rows of the topology's F(X, p) (trivial rows of this geometry included)."""
G_NEQ = 6
"""Rows of F of this geometry (the trivial ones excluded)."""
G_NOUT = 7
"""Rows of A and B: n_eq - rank N - n_redundant."""
G_RANK_N = 8
G_RANK_A = 9
G_RANK_B = 10
G_NRED = 11
"""Redundant equations (n_eq - rank E_k)."""
G_FLIP = 12
"""Global orientation sign of O (+1 or -1)."""
G_NWELD = 13
"""Link-coincidence constraints."""
G_FJ = 14
"""Address of the topology's compiled ``fj(x, p, f, J)``."""
G_WELD = 15
"""Address of its ``weld(x, p, w)`` (0 when it has no link-coincidence constraint)."""
G_NEWTON = 16
"""Address of the shared compiled Newton solve."""
G_CHECKS = 17
"""Address of the shared compiled checks (weld, measures, working mode, limits)."""
G_ELIMINATE = 18
"""Address of the shared compiled elimination (O, A, B)."""
G_REDUNDANT = 19
"""Address of the shared compiled removal of redundant directions (0 when the geometry has none)."""
N_SCALARS = 20

GI_ARRAYS = ("ACT", "PAS", "OPS", "IK_ROWS", "IK_NR", "IK_COLS", "IK_NC", "FK_ROWS", "FK_NR", "FK_COLS",
             "FK_NC", "NB_ROWS", "NB_NR", "NB_COLS", "NB_NC", "NB_RANK", "NB_PIV", "REF_SIG", "CONE_RX",
             "CONE_RY", "TRIVIAL", "LEGS")
"""The int arrays of ``gi``, in order (2-D ones padded to their widest row)."""
GF_ARRAYS = ("P", "RS", "CS", "LO", "HI", "CONE_COS", "O_REF", "LEGS")
"""The float arrays of ``gf``, in order."""
WF_ARRAYS = ("F", "J", "WN", "VN", "O", "A", "B", "WM", "VM", "WV", "SCALARS", "QP")
"""The float scratch arrays of one solve: F (2, n_rows), J (2, n_rows, n_x), WN (2, MB, MB),
VN (3, max(MB, n_x)), O (n_rows, k), A (k, n_op), B (k, n_a), WM (6, MM, MM), VM (2, MV2),
WV (n_weld,), SCALARS (4,), QP (N_PARAMS,) (the params of a first, quick check)."""
WI_ARRAYS = ("IM",)
"""The int scratch arrays of one solve: IM (3, MV2)."""
(A_ACT, A_PAS, A_OPS, A_IK_ROWS, A_IK_NR, A_IK_COLS, A_IK_NC, A_FK_ROWS, A_FK_NR, A_FK_COLS, A_FK_NC,
 A_NB_ROWS, A_NB_NR, A_NB_COLS, A_NB_NC, A_NB_RANK, A_NB_PIV, A_REF_SIG, A_CONE_RX, A_CONE_RY,
 A_TRIVIAL, A_LEGS) = (N_SCALARS + 3 * k for k in range(len(GI_ARRAYS)))
"""Descriptor slots (offset, rows, columns) of the int arrays in ``gi``."""
(F_P, F_RS, F_CS, F_LO, F_HI, F_CONE_COS, F_O_REF, F_LEGS) = (
    N_SCALARS + 3 * (len(GI_ARRAYS) + k) for k in range(len(GF_ARRAYS)))
"""Descriptor slots (in ``gi``) of the float arrays in ``gf``."""
_W0 = N_SCALARS + 3 * (len(GI_ARRAYS) + len(GF_ARRAYS))
(W_F, W_J, W_WN, W_VN, W_O, W_A, W_B, W_WM, W_VM, W_WV, W_SCALARS, W_QP) = (
    _W0 + 4 * k for k in range(len(WF_ARRAYS)))
"""Descriptor slots (offset, d0, d1, d2) of the float scratch arrays."""
W_IM = _W0 + 4 * len(WF_ARRAYS)
"""Descriptor slot of the int scratch array."""
GI_HEADER = W_IM + 4
"""Where the int arrays start in ``gi``."""
S_RESIDUAL, S_ITERATIONS, S_SIGMA_N = 0, 1, 2
"""Entries of the SCALARS scratch: results handed between the compiled steps."""
