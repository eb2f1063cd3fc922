"""Linear programs that are solved again after a small change, from where the last solve ended.

Kelley's cutting planes (forces.py) add rows to one LP round after round, the preload that
holds the most weight (load_capacity.most_holding) adds cases as columns and rows, and every
gravity case is the same LP under new caps (row bounds).  HiGHS keeps its last basis across
such changes (highspy, HiGHS' own Python interface), so the next solve starts from the last
optimum (a dual simplex after added rows or changed bounds) and takes a few iterations instead
of hundreds.  Without highspy (a Python that lacks it) every solve is a fresh scipy linprog, the
same HiGHS started cold: the same optimal values, slower.

An LP here: minimize cost . x, lower <= x <= upper, row_lower <= A x <= row_upper, where each
row is either an equality or has only an upper bound.
"""
import numpy as np
from scipy import sparse
from scipy.optimize import linprog

from ..errors import WireWBError

try:
    import highspy
except ImportError:          # the fallback below gives the same answers
    highspy = None


class LP:
    """An LP over `len(cost)` columns with bounds (lower, upper); rows and columns are added,
    row upper bounds changed, and ``solve`` answers the current LP (raises WireWBError when it
    has no optimum, with `what` in the message).  `warm`: False solves cold even with highspy."""

    def __init__(self, cost, lower, upper, what="LP", warm=True):
        self.what = what
        self.warm = warm and highspy is not None
        self.cost = np.zeros(0)
        self.lower, self.upper = np.zeros(0), np.zeros(0)
        self.rows, self.row_upper, self.equal = [], np.zeros(0), np.zeros(0, dtype=bool)
        if self.warm:
            self.highs = highspy.Highs()
            self.highs.setOptionValue("output_flag", False)
        self.add_columns(cost, lower, upper)

    @property
    def width(self):
        return len(self.cost)

    def add_columns(self, cost, lower, upper):
        """Columns that are zero in the rows so far; their indices."""
        cost = np.asarray(cost, dtype=float)
        first = self.width
        self.cost = np.concatenate([self.cost, cost])
        self.lower = np.concatenate([self.lower, np.broadcast_to(np.asarray(lower, dtype=float), cost.shape)])
        self.upper = np.concatenate([self.upper, np.broadcast_to(np.asarray(upper, dtype=float), cost.shape)])
        if self.warm:
            infinite = highspy.kHighsInf
            self.highs.addCols(len(cost), cost, np.maximum(self.lower[first:], -infinite),
                               np.minimum(self.upper[first:], infinite), 0, np.zeros(len(cost), dtype=np.int32),
                               np.zeros(0, dtype=np.int32), np.zeros(0))
        return np.arange(first, self.width)

    def add_rows(self, matrix, upper, equal=False):
        """Rows A x <= upper (A x = upper when `equal`) over the first columns (the others: 0);
        their indices."""
        matrix = _csr(matrix)
        upper = np.ascontiguousarray(np.broadcast_to(np.asarray(upper, dtype=float), (matrix.shape[0],)))
        first = len(self.row_upper)
        self.row_upper = np.concatenate([self.row_upper, upper])
        self.equal = np.concatenate([self.equal, np.full(len(upper), equal)])
        if self.warm:
            lower = upper if equal else np.full(len(upper), -highspy.kHighsInf)
            self.highs.addRows(len(upper), lower, upper, len(matrix.data), matrix.indptr[:-1], matrix.indices,
                               matrix.data)
        else:
            self.rows.append(matrix)
        return np.arange(first, len(self.row_upper))

    def set_row_upper(self, rows, upper):
        """New upper bounds of rows added as A x <= upper."""
        rows = np.asarray(rows, dtype=np.int32)
        self.row_upper[rows] = upper
        if self.warm:
            for row, value in zip(rows.tolist(), self.row_upper[rows].tolist()):
                self.highs.changeRowBounds(row, -highspy.kHighsInf, value)

    def set_column(self, column, rows, values):
        """New entries of `column` in `rows` (rows added before)."""
        if self.warm:
            for row, value in zip(np.asarray(rows).tolist(), np.asarray(values, dtype=float).tolist()):
                self.highs.changeCoeff(row, column, value)
            return
        matrix = self._stacked().tolil()
        matrix[np.asarray(rows), column] = np.asarray(values, dtype=float)[:, None]
        self.rows = [matrix.tocsr()]

    def basis(self):
        """Where the last solve ended (None when solving cold), for ``set_basis``."""
        return self.highs.getBasis() if self.warm else None      # a copy: later solves leave it

    def set_basis(self, basis):
        """Start the next solve from `basis` (``basis()`` of this LP, perhaps with other entries)."""
        if self.warm and basis is not None:
            self.highs.setBasis(basis)

    def _stacked(self):
        """The rows kept for the cold solve as one matrix over every column."""
        return sparse.vstack([sparse.csr_matrix((r.data, r.indices, r.indptr), shape=(r.shape[0], self.width))
                              for r in self.rows] or [sparse.csr_matrix((0, self.width))], format="csr")

    def solve(self):
        """x at the current LP's optimum."""
        if self.warm:
            self.highs.run()
            status = self.highs.getModelStatus()
            if status != highspy.HighsModelStatus.kOptimal:      # once more from no basis at all
                self.highs.clearSolver()
                self.highs.run()
                status = self.highs.getModelStatus()
            if status != highspy.HighsModelStatus.kOptimal:
                raise WireWBError("the %s failed (%s)" % (self.what, self.highs.modelStatusToString(status)))
            return np.array(self.highs.getSolution().col_value)
        rows = self._stacked()
        inequal, equal = ~self.equal, self.equal
        result = linprog(self.cost, A_ub=rows[inequal] if inequal.any() else None,
                         b_ub=self.row_upper[inequal] if inequal.any() else None,
                         A_eq=rows[equal] if equal.any() else None,
                         b_eq=self.row_upper[equal] if equal.any() else None,
                         bounds=np.column_stack([self.lower, self.upper]), method="highs")
        if result.status != 0:
            raise WireWBError("the %s failed (%s)" % (self.what, result.message))
        return result.x


def _csr(matrix):
    """`matrix` (dense or sparse) as CSR with int32 indices, without scipy's checks on dense
    blocks (the cutting planes come dense, a few hundred a round)."""
    if sparse.issparse(matrix):
        matrix = sparse.csr_matrix(matrix)
        return sparse.csr_matrix((matrix.data, matrix.indices.astype(np.int32), matrix.indptr.astype(np.int32)),
                                 shape=matrix.shape)
    dense = np.atleast_2d(np.asarray(matrix, dtype=float))
    rows, columns = np.nonzero(dense)
    starts = np.searchsorted(rows, np.arange(dense.shape[0] + 1)).astype(np.int32)
    return sparse.csr_matrix((dense[rows, columns], columns.astype(np.int32), starts), shape=dense.shape)
