"""The direct solver of gearmod.compliance.fe3d.solve_spd (issue 17 item 7): CHOLMOD (scikit-sparse) against
SuperLU on a small SPD system, its missing-package error, and ``auto``'s choice. No mesh: the system is a
shifted 3-D grid Laplacian built with scipy (SPD by construction)."""

from __future__ import annotations

import sys

import numpy as np
import pytest

from gearmod.errors import GearmodInputError


def _spd(n: int = 12):
    import scipy.sparse as sp

    lap = sp.diags([-1.0, 2.0, -1.0], [-1, 0, 1], shape=(n, n))
    eye = sp.identity(n)
    A = (sp.kron(sp.kron(lap, eye), eye) + sp.kron(sp.kron(eye, lap), eye) + sp.kron(sp.kron(eye, eye), lap)
         + 1e-3 * sp.identity(n**3))
    B = np.random.default_rng(7).normal(size=(n**3, 5))
    return A.tocsc(), B


def test_cholmod_agrees_with_superlu():
    pytest.importorskip("sksparse.cholmod")
    from gearmod.compliance import fe3d

    A, B = _spd()
    Xc, ic = fe3d.solve_spd(A, B, "cholmod")
    Xs, _ = fe3d.solve_spd(A, B, "superlu")
    assert ic["solver"] == "cholmod" and ic["t_factor_s"] >= 0.0 and ic["t_solve_s"] >= 0.0
    # both direct factorisations of a system with condition number ~ 12 / 1e-3 ≈ 1e4: agreement to 1e-10
    # relative leaves 5 orders of magnitude above double rounding (1e-16 × 1e4 = 1e-12)
    assert np.abs(Xc - Xs).max() <= 1e-10 * np.abs(Xs).max()
    assert np.linalg.norm(A @ Xc - B) <= 1e-10 * np.linalg.norm(B)
    assert fe3d._auto_method(A.shape[0]) == "cholmod"  # auto picks CHOLMOD when it is importable


def test_cholmod_missing_names_solver(monkeypatch):
    from gearmod.compliance import fe3d

    monkeypatch.setitem(sys.modules, "sksparse", None)  # import of sksparse.cholmod then raises ImportError
    monkeypatch.setitem(sys.modules, "sksparse.cholmod", None)
    A, B = _spd(4)
    with pytest.raises(GearmodInputError) as exc:
        fe3d.solve_spd(A, B, "cholmod")
    assert exc.value.field == "solver" and "scikit-sparse" in exc.value.reason
    assert fe3d._auto_method(A.shape[0]) != "cholmod"
    X, info = fe3d.solve_spd(A, B, "auto")  # auto falls back (SuperLU below AMG_MIN_DOFS)
    assert info["solver"] == "superlu" and np.linalg.norm(A @ X - B) <= 1e-10 * np.linalg.norm(B)
