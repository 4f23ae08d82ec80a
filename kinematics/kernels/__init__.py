"""Compiled numeric kernels: F, E_k and fused solve-and-measure routines, cached on disk.

From a :class:`~kinematics.model.symbolic.SymbolicModel` the kernels package writes a
Python module (:mod:`~kinematics.kernels.generator`) whose functions are compiled by
numba with ``cache=True`` and cached on disk (:mod:`~kinematics.kernels.cache`);
the numba helpers they call live in :mod:`~kinematics.kernels.numerics`:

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

Measures follow :mod:`kinematics.analysis.singularity`: D_r E_k D_c with the
characteristic length L, O an orthonormal basis of the left null space of the scaled N
with its generic rank, redundant directions removed, sigma the r-th singular value (r the
generic rank). One difference is deliberate: O is *oriented* canonically (each leg
block's null vectors make ``det([N_piv | O]) > 0``; the redundant-removal rotation is
oriented against the reference), so that the signs of det A and det B are continuous
along a motion and mean something; an SVD's U has an arbitrary orientation. A global
sign (``FLIP``) then makes det A and det B carry the signs of det [N K] and det [N M]
wherever those are square, which is what :mod:`kinematics.analysis.singularity` reports.

The package is laid out as the data flows: :mod:`~kinematics.kernels.structure` (blocks,
ranks, limits of a model) and :mod:`~kinematics.kernels.reference` (the same elimination
in numpy) feed :mod:`~kinematics.kernels.generator` (the source text);
:mod:`~kinematics.kernels.cache` keeps and imports it; :mod:`~kinematics.kernels.runtime`
wraps it as :class:`Kernels`; :mod:`~kinematics.kernels.layout` fixes the arrays they
exchange. :mod:`~kinematics.kernels.chain` is the compiled chain walk (link poses).
"""

from __future__ import annotations

from .cache import MODEL_SOURCES, CacheState, cache_key, cache_root, load_module, prepare_module
from .generator import GENERATOR, GENERATOR_VERSION, generate_source
from .layout import (
    DEFAULT_MAX_ITER,
    DEFAULT_MAX_STEP,
    DEFAULT_TOL,
    FK,
    I_CONVERGED,
    I_DET_A,
    I_DET_B,
    I_FALSE_ROOT,
    I_IN_MODE,
    I_ITERATIONS,
    I_LIMIT,
    I_LIMITS_OK,
    I_MODE_ENTRY,
    I_RESIDUAL,
    I_SIGMA_A,
    I_SIGMA_B,
    I_SIGMA_N,
    I_SIGNATURE,
    IK,
    MEASURE,
    N_PARAMS,
    P_CHECK_LIMITS,
    P_MAX_ITER,
    P_MAX_STEP,
    P_MEASURE,
    P_TH_A,
    P_TH_B,
    P_TH_N,
    P_TOL,
    S_FALSE_ROOT,
    S_LIMITS,
    S_NOT_CONVERGED,
    S_SINGULAR,
    S_WRONG_MODE,
)
from .reference import numpy_eliminate, numpy_sigma, numpy_signature, orientation_flip
from .runtime import Kernels, load_kernels
from .structure import KernelStructure, build_structure

__all__ = [
    "CacheState", "DEFAULT_MAX_ITER", "DEFAULT_MAX_STEP", "DEFAULT_TOL", "FK", "GENERATOR",
    "GENERATOR_VERSION", "IK", "I_CONVERGED", "I_DET_A", "I_DET_B", "I_FALSE_ROOT", "I_IN_MODE",
    "I_ITERATIONS", "I_LIMIT", "I_LIMITS_OK", "I_MODE_ENTRY", "I_RESIDUAL", "I_SIGMA_A", "I_SIGMA_B",
    "I_SIGMA_N", "I_SIGNATURE", "KernelStructure", "Kernels", "MEASURE", "MODEL_SOURCES", "N_PARAMS",
    "P_CHECK_LIMITS", "P_MAX_ITER", "P_MAX_STEP", "P_MEASURE", "P_TH_A", "P_TH_B", "P_TH_N", "P_TOL",
    "S_FALSE_ROOT", "S_LIMITS", "S_NOT_CONVERGED", "S_SINGULAR", "S_WRONG_MODE", "build_structure",
    "cache_key", "cache_root", "generate_source", "load_kernels", "load_module", "numpy_eliminate",
    "numpy_sigma", "numpy_signature", "orientation_flip", "prepare_module",
]
