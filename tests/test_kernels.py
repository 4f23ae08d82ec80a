"""Compiled kernels: agreement with the symbolic model at several geometries, generated files, batches."""

from __future__ import annotations

import ast
from pathlib import Path

import numpy as np
import pytest
from geometries import CASES, case_id, robot_at
from numba import njit

from kinematics import Robot, singularity_report, solve_closure
from kinematics import kernels as kn
from kinematics.kernels import numerics
from kinematics.model.parametric import ParametricModel

AGREE_RTOL = 1e-12
"""Agreement of compiled and symbolic F, E_k, IK and measures (relative to L for lengths)."""


def _assembled_states(robot, n: int, seed: int, spread: float = 0.05, tol: float = kn.DEFAULT_TOL) -> list[np.ndarray]:
    """Assembled configurations near the reference: IK (to ||F|| <= tol) at seeded random platform poses."""
    k = robot.kernels
    rng = np.random.default_rng(seed)
    out = []
    x, info = k.new_outputs()
    cs = k.col_scale[k.operational]
    params = k.params(tol=tol)
    for _ in range(8 * n):
        x_op = k.x_ref[k.operational] + rng.normal(scale=spread, size=cs.size) * cs
        if k.ik(x_op, k.x_ref, params, x, info) == 0:
            out.append(x.copy())
        if len(out) == n:
            break
    assert len(out) == n
    return out


@pytest.mark.parametrize(("name", "params"), CASES, ids=[case_id(*c) for c in CASES])
def test_compiled_f_and_ek_equal_the_symbolic_model(name, params):
    """F and E_k of the shared kernels bound to this geometry equal the lambdified symbolic model (1e-12)."""
    r = robot_at(name, params)
    k, view = r.kernels, r.model.view
    L = r.mechanism.length_scale()
    rng = np.random.default_rng(0)
    for _ in range(10):
        x = k.x_ref + rng.normal(scale=0.3, size=k.n_x) * k.col_scale
        np.testing.assert_allclose(k.residual(x), view.f_numeric(x), rtol=AGREE_RTOL, atol=AGREE_RTOL * L)
        np.testing.assert_allclose(k.jacobian(x), view.jacobian_numeric(x), rtol=AGREE_RTOL, atol=AGREE_RTOL * L)


@pytest.mark.parametrize(("name", "params"), CASES, ids=[case_id(*c) for c in CASES])
def test_compiled_ik_and_measures_equal_the_symbolic_model(name, params):
    """IK and sigma_N, A, B (with the det signs) of the kernels equal Newton and the report on the symbolic model.

    Where the inverse kinematics is unique (every leg block square) the joint values equal
    those of a Newton on the symbolic model; where it is not (internal motions, e.g. the
    spins of 3sps-paper-method2) the solution satisfies the symbolic F.
    """
    r = robot_at(name, params)
    k, view, a = r.kernels, r.model.view, r.analysis
    L = r.mechanism.length_scale()
    free = sorted(set(view.active) | set(view.passive))
    unique = all(len(rows) == len(cols) for rows, cols in k.binding.structure.ik_blocks if cols)
    _, info = k.new_outputs()
    for x in _assembled_states(r, 4, seed=1, tol=AGREE_RTOL * L):
        assert np.max(np.abs(view.f_numeric(x))) <= AGREE_RTOL * L
        if unique:
            guess = k.x_ref.copy()
            guess[k.operational] = x[k.operational]
            ref = solve_closure(view.f_numeric, view.jacobian_numeric, guess, free=free, tol=1e-15, scale=L)
            assert ref.converged
            assert np.max(np.abs((x - ref.x) / k.col_scale)) <= 10 * AGREE_RTOL
        k.measure(x, k.default_params, info)
        ms = singularity_report(view, x, expected_ranks=a.expected_ranks, n_redundant=a.n_equations - a.rank_Ek)
        for m, i in (("N", kn.I_SIGMA_N), ("A", kn.I_SIGMA_A), ("B", kn.I_SIGMA_B)):
            sigma = ms.measures[m].sigma  # inf for an empty matrix (rank 0), in both
            assert info[i] == sigma or abs(info[i] - sigma) <= AGREE_RTOL * max(1.0, sigma), m
        for m, i in (("A", kn.I_DET_A), ("B", kn.I_DET_B)):
            if ms.measures[m].det_sign is not None:
                assert int(info[i]) == ms.measures[m].det_sign, m


def test_numpy_reference_implementation_agrees():
    """The numpy version of the elimination (numpy_eliminate) gives the compiled O, A, B."""
    r = robot_at("3sps-paper", {})
    k = r.kernels
    st = k.binding.structure
    flip = kn.orientation_flip(st, st.full_rows(r.model.jacobian_numeric(k.x_ref)))
    for x in _assembled_states(r, 5, seed=2):
        Es, O, A, B, sn = k.eliminated(x)
        Es2, O2, A2, B2, sn2 = kn.numpy_eliminate(st, st.full_rows(r.model.jacobian_numeric(x)), None, flip)
        np.testing.assert_allclose(Es, Es2[k.kept], atol=1e-12)
        np.testing.assert_allclose(A, A2, atol=1e-12)
        np.testing.assert_allclose(B, B2, atol=1e-12)
        assert abs(sn - sn2) < 1e-12


@njit
def _ranked(W, rank):
    n = max(W.shape[0], W.shape[1])
    return numerics.ranked_singular_value(W, rank, np.empty((n, n)), np.empty((n, n)), np.empty(n))


@njit
def _lu(A, b, n):
    return numerics.lu_solve(A, b, n)


def test_small_dense_helpers_match_numpy():
    """The compiled singular values (2x2 closed form, Jacobi) and LU solves match numpy, clustered values included."""
    rng = np.random.default_rng(3)

    def rot(n):
        q, _ = np.linalg.qr(rng.normal(size=(n, n)))
        return q

    for sv in [(1, 1, 1), (1, 1 + 1e-8, 1e-3), (1, 1e-3, 1e-3), (1, 0.5, 0.5), (2, 1e-4, 1e-9)]:
        for _ in range(20):
            W = rot(3) @ np.diag(sv) @ rot(3).T * rng.uniform(0.1, 10)
            s = np.linalg.svd(W, compute_uv=False)
            for rank in (1, 2, 3):
                assert abs(_ranked(W.copy(), rank) - s[rank - 1]) <= 1e-13 * np.linalg.norm(W)
    for sv in [(1, 1), (1, 1 + 1e-9), (1, 1e-7)]:
        W = rot(2) @ np.diag(sv) @ rot(2)
        s = np.linalg.svd(W, compute_uv=False)
        assert abs(_ranked(W.copy(), 2) - s[1]) <= 1e-15 and abs(_ranked(W.copy(), 1) - s[0]) <= 1e-15
    for n in (1, 2, 3, 5):
        A = rng.normal(size=(n, n)) + 3 * np.eye(n)
        b = rng.normal(size=n)
        y = b.copy()
        assert _lu(A.copy(), y, n)
        np.testing.assert_allclose(A @ y, b, atol=1e-12)


def test_batch_equals_single_state_calls():
    """ik_batch gives, state by state, exactly what ik gives."""
    k = robot_at("3sps-paper", {}).kernels
    rng = np.random.default_rng(4)
    X_op = k.x_ref[k.operational] + rng.normal(scale=5.0, size=(50, 3))
    X, INFO = k.new_outputs(50)
    ST = np.empty(50, dtype=np.int64)
    k.ik_batch(X_op, k.x_ref[None, :].copy(), k.default_params, X, INFO, ST)
    x, info = k.new_outputs()
    for i in range(50):
        assert k.ik(X_op[i], k.x_ref, k.default_params, x, info) == ST[i]
        np.testing.assert_array_equal(x, X[i])
        np.testing.assert_array_equal(info, INFO[i])


def test_false_half_turn_root_of_a_link_constraint_is_rejected():
    """A configuration meeting a link constraint by a half-turn has F = 0 but is reported as a false root."""
    r = robot_at("3sps-paper-method2", {})
    k = r.kernels
    x = k.x_ref.copy()
    x[r.model.variable("platform.rz").index] += np.pi
    assert np.linalg.norm(r.model.f_numeric(x)) < 1e-9
    _, info = k.new_outputs()
    status = k.measure(x, k.default_params, info)
    assert status & kn.S_FALSE_ROOT and status & kn.S_NOT_CONVERGED
    assert info[kn.I_FALSE_ROOT] >= 0


# -- generated files ---------------------------------------------------------------------


def test_generated_files_regenerate_identically(tmp_path: Path):
    """Any robot of a topology (other numbers, name and file) regenerates exactly the cached files."""
    r = robot_at("3sps-paper", {})
    state = r.kernels.cache
    text = Path(r.mechanism.source).read_text(encoding="utf-8").replace('name = "3sps-paper"', 'name = "renamed"')
    copy = tmp_path / "elsewhere.toml"
    copy.write_text(text, encoding="utf-8")
    for other in (r, robot_at("3sps-paper", {"side": 47.0, "hx": 41.0}), Robot.load(copy)):
        model = ParametricModel(other.mechanism.topology())
        assert other.kernels.cache.key == state.key
        assert kn.generate_kernel_source(model, other.mechanism, state.key) == state.module_file.read_text("utf-8")
        assert kn.generate_twin_source(model, other.mechanism, state.key) == state.twin_file.read_text("utf-8")


def test_generated_files_have_a_banner_and_are_excluded_from_lint():
    """Both generated files name their generator and their topology's cache key, and opt out of lint."""
    state = robot_at("3sps-paper", {}).kernels.cache
    for path in (state.module_file, state.twin_file):
        head = path.read_text(encoding="utf-8").splitlines()[:6]
        assert head[0].startswith(f"# Generated by {kn.GENERATOR} (generator version {kn.GENERATOR_VERSION})")
        assert head[1].startswith(f"# One robot topology (cache key {state.key}), shared by every robot of it")
        assert "# ruff: noqa" in head


def _imported_modules(path: Path, package: Path) -> set[Path]:
    """Files of ``package`` that the module at ``path`` imports, at any depth of its code."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    here = path.parent.relative_to(package.parent).parts
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.level:
            base = list(here[: len(here) - node.level + 1]) + (node.module.split(".") if node.module else [])
            names = [[*base, a.name] for a in node.names] + [base]
        elif isinstance(node, ast.ImportFrom) and (node.module or "").startswith("kinematics"):
            base = node.module.split(".")
            names = [[*base, a.name] for a in node.names] + [base]
        else:
            continue
        for parts in names:
            target = package.parent.joinpath(*parts)
            if target.with_suffix(".py").is_file():
                found.add(target.with_suffix(".py"))
    return found


def _closure(package: Path, starts: list[str]) -> set[str]:
    todo = [package / s for s in starts]
    seen: set[Path] = set()
    while todo:
        path = todo.pop()
        if path not in seen:
            seen.add(path)
            todo += sorted(_imported_modules(path, package))
    return {p.relative_to(package).as_posix() for p in seen}


def test_sources_hashes_cover_every_module_the_compiled_code_depends_on():
    """MODEL_SOURCES covers what shapes the generated files; SHARED_SOURCES what the shared routines compile."""
    from kinematics.kernels.cache import SHARED_SOURCES

    package = Path(kn.__file__).parent.parent
    model = _closure(package, ["kernels/generator.py", "model/parametric.py"]) - {"exceptions.py"}
    assert model <= set(kn.MODEL_SOURCES), sorted(model - set(kn.MODEL_SOURCES))
    assert "description/topology.py" in model and "model/symbolic.py" in model
    shared = _closure(package, ["kernels/routines.py"])
    assert shared <= set(SHARED_SOURCES), sorted(shared - set(SHARED_SOURCES))
