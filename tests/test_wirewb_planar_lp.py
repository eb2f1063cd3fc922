"""LPs solved again from their last basis (planar/lp.py) against the same LPs solved cold."""
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from scipy.optimize import linprog

from WireWorkbench.errors import WireWBError
from WireWorkbench.planar import lp as lp_module
from WireWorkbench.planar.lp import LP

pytestmark = pytest.mark.skipif(lp_module.highspy is None, reason="highspy is not installed")


def changed_lps(seed):
    """The same sequence of changes on a warm and a cold LP: rows, bounds, columns and rows on
    them, a column's entries, a basis kept and started from; yields (warm, cold) after each."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(3, 12))
    cost = -rng.uniform(0.1, 1.0, n)
    lps = [LP(cost, 0.0, 4.0, warm=warm) for warm in (True, False)]
    ub, ub_rhs = rng.normal(size=(2 * n, n)), rng.uniform(0.5, 2.0, 2 * n)
    eq = rng.normal(size=(1, n))
    for lp in lps:
        lp.add_rows(ub[:n], ub_rhs[:n])
        lp.add_rows(eq, 0.0, equal=True)
    yield lps
    for lp in lps:
        lp.add_rows(ub[n:], ub_rhs[n:])
    yield lps
    lowered = rng.choice(n, size=max(1, n // 3), replace=False)
    for lp in lps:
        lp.set_row_upper(lowered, ub_rhs[lowered] * 0.3)
    yield lps
    extra = rng.normal(size=(2, n + 2))
    extra[:, n:] = rng.uniform(0.5, 1.0, (2, 2))       # the unbounded new column stays bounded
    for lp in lps:
        lp.add_columns([-0.5, -0.2], 0.0, [1.0, np.inf])
        lp.add_rows(extra, [1.0, 0.5])
    yield lps
    column = rng.normal(size=n)
    for lp in lps:
        lp.set_column(1, np.arange(n), column)
    yield lps
    for lp in lps:                     # a basis kept, the LP changed, then started from it
        kept = lp.basis()
        lp.set_row_upper([0, 1], ub_rhs[:2] * 2.0)
        lp.set_basis(kept)
    yield lps


def dense_rows(cold):
    """The rows a cold LP keeps, as one dense matrix over all its columns."""
    return np.vstack([np.hstack([r.toarray(), np.zeros((r.shape[0], cold.width - r.shape[1]))]) for r in cold.rows])


def reference(cold):
    """The LP's optimum by scipy, cold, from the rows the cold LP keeps."""
    rows, inequal = dense_rows(cold), ~cold.equal
    answer = linprog(cold.cost, A_ub=rows[inequal], b_ub=cold.row_upper[inequal], A_eq=rows[cold.equal],
                     b_eq=cold.row_upper[cold.equal], bounds=np.column_stack([cold.lower, cold.upper]),
                     method="highs")
    assert answer.status == 0
    return answer.fun


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10_000))
def test_warm_solves_reach_the_cold_optimum_after_every_change(seed):
    for warm, cold in changed_lps(seed):
        hot, fresh = warm.solve(), cold.solve()
        assert warm.cost @ hot == pytest.approx(reference(cold), abs=1e-7)
        assert cold.cost @ fresh == pytest.approx(reference(cold), abs=1e-7)


def test_rows_for_the_cold_solver_are_kept_only_without_highspy():
    warm = LP([-1.0, -1.0], 0.0, 1.0)
    warm.add_rows([[1.0, 1.0]], 1.5)
    assert warm.warm and warm.rows == [] and warm.solve().sum() == pytest.approx(1.5)


@pytest.mark.parametrize("warm", [True, False])
def test_an_infeasible_lp_says_which_lp_failed(warm):
    lp = LP([1.0], 0.0, 1.0, "gravity LP", warm=warm)
    lp.add_rows([[1.0]], -1.0)
    with pytest.raises(WireWBError, match="the gravity LP failed"):
        lp.solve()


def test_a_warm_solve_that_fails_is_tried_once_more_from_no_basis(monkeypatch):
    lp = LP([-1.0, -2.0], 0.0, 3.0)
    lp.add_rows([[1.0, 1.0]], 4.0)
    lp.solve()
    statuses = [lp_module.highspy.HighsModelStatus.kUnknown]     # as HiGHS may after many changes
    real_status, real_clear, cleared = lp.highs.getModelStatus, lp.highs.clearSolver, []
    monkeypatch.setattr(lp.highs, "getModelStatus", lambda: statuses.pop() if statuses else real_status())
    monkeypatch.setattr(lp.highs, "clearSolver", lambda: cleared.append(real_clear()))
    assert lp.solve() @ [-1.0, -2.0] == pytest.approx(-7.0) and len(cleared) == 1
