r"""Fit error of a rational model on a GAF table (Tran et al. 2003, Appendix A)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._fitdata import FitData, element_normalisation
from ._model import as_model

__all__ = ["FitError", "fit_error"]


@dataclass(frozen=True)
class FitError:
    r"""How well a rational model reproduces a table.

    Attributes
    ----------
    J : float
        :math:`J = (\sum_{ij} e_{ij})^{1/2}` of Appendix A, :math:`M_{ij} = \max(1, \max_k |A_{ij}|^2)`.
    J_modal : float
        The same sum with the modal normalisation :math:`M_{ij} = \max(P_{ij}^2, 10^{-4} P_{ii} P_{jj})`
        (:mod:`rfa._fitdata`, the default of the fits): unlike J it does not change with the
        units of the table or the scaling of its modes.
    e : ndarray, shape (m, m)
        Per-element errors :math:`e_{ij}`.
    relative_error : ndarray, shape (m, m)
        :math:`\max_k |A_{ij} - \hat A_{ij}| / \max(\max_k |A_{ij}|,\ \epsilon \max_{ijk} |A|)`
        per element: elements smaller than the fraction :math:`\epsilon` (``floor``) of the
        table's largest entry (numerically zero couplings of orthogonal modes, say) are
        measured against that floor.
    max_relative_error : float
        Largest entry of ``relative_error``.
    worst : tuple of int
        (k index into ``table.k``, i, j) where the largest relative error occurs.
    worst_k : float
        The reduced frequency of ``worst``, negative when it is a point of the backward
        table (s = -ik, see ``backward_table``).
    n_states : int
        Auxiliary states of the model, for error-versus-states comparisons.

    ``float(err)`` is J.
    """

    J: float
    e: np.ndarray
    relative_error: np.ndarray
    max_relative_error: float
    worst: tuple
    n_states: int
    worst_k: float = float("nan")
    J_modal: float = float("nan")

    def __float__(self):
        return float(self.J)

    def __repr__(self):
        return (f"FitError(J={self.J:.4g}, J_modal={self.J_modal:.4g}, max_relative_error={self.max_relative_error:.4g}, "
                f"worst={self.worst}, n_states={self.n_states})")

    def as_dict(self):
        """JSON-able summary (J, max relative error, worst point, states)."""
        return {"J": float(self.J), "J_modal": float(self.J_modal), "max_relative_error": float(self.max_relative_error),
                "worst": [int(x) for x in self.worst], "n_states": int(self.n_states)}


def fit_error(model, table, *, weights=None, floor=1e-3, backward_table=None):
    r"""Compare ``model`` with ``table`` on the cost of Appendix A.

    Parameters
    ----------
    model : rfa.AeroModel
        Any rational model (Roger, minimum state, ...; see :func:`rfa.as_model`).
    table : rfa.GAFTable
        Tabulated A(ik) with the model's number of coordinates.
    weights : array_like, optional
        :math:`w_{ijk}` as in the fits (shape (nk,), (m, m) or (nk, m, m)); default ones.
    floor : float
        :math:`\epsilon` of ``relative_error``, in [0, 1).
    backward_table : rfa.GAFTable, optional
        Complex-mode tables (phase number 0 < n < N/2): the table of phase number N - n
        on the same k: the errors then also count the points s = -ik against
        :math:`\overline{A_{N-n}(ik)}` (both travelling directions, as fitted with the
        same argument of the fitting functions).

    Returns
    -------
    FitError

    Notes
    -----
    .. math::
        e_{ij} = \frac{1}{M_{ij}} \sum_k |w_{ijk}(A_{ij}(ik_k) - \hat A_{ij}(ik_k))|^2,
        \quad M_{ij} = \max(1, \max_k |A_{ij}(ik_k)|^2), \quad J = \Big(\sum_{ij} e_{ij}\Big)^{1/2}.

    ``J_modal`` replaces M_ij by the modal normalisation of the fits, which is the same
    in any units and for any scaling of the modes (``J`` of a table in Nastran's units,
    entries of 1e-3, measures absolute errors). Either is dominated by the large number
    of small elements of big tables and does not track the accuracy of a flutter
    prediction; look at ``relative_error`` of the elements that matter (or weight them).

    Examples
    --------
    >>> import numpy as np, rfa
    >>> k = np.linspace(0, 1, 5)
    >>> tab = rfa.GAFTable(k, (1 + 1j * k)[:, None, None], reference_length=1.0)
    >>> exact = rfa.MinimumStateModel([[1.0]], [[1.0]], [[0.0]], np.zeros((1, 0)), [], np.zeros((0, 1)), 1.0)
    >>> rfa.fit_error(exact, tab).J
    0.0
    """
    try:
        model = as_model(model)
    except ValueError:
        raise ValueError(f"model must be an rfa rational model (rfa.AeroModel), got {type(model).__name__}") from None
    if not (np.isfinite(floor) and 0 <= floor < 1):
        raise ValueError(f"floor must be in [0, 1), got {floor!r}")
    data = FitData(table, weights=weights, match_steady=False, backward_table=backward_table,
                   complex_coefficients=True if backward_table is not None else None, normalisation="appendix-a")
    if model.n_modes != data.m:
        raise ValueError(f"model has {model.n_modes} coordinates but the table has {data.m}")
    values = model(data.s)
    e = data.element_errors(values)
    e_modal = e * data.M / element_normalisation(data.A, "modal")
    diff = np.abs(data.A - values)
    peak = np.max(np.abs(data.A), axis=0)
    ref = np.maximum(peak, max(floor * float(np.max(peak)), np.finfo(float).tiny))
    rel_k = diff / ref[None]
    rel = np.max(rel_k, axis=0)
    n, i, j = (int(x) for x in np.unravel_index(int(np.argmax(rel_k)), rel_k.shape))
    worst_k = float(data.k[n])
    n_table = int(np.searchsorted(table.k, abs(worst_k)))  # backward points sit at -k of the same grid
    return FitError(J=float(np.sqrt(np.sum(e))), e=e, relative_error=rel, max_relative_error=float(np.max(rel)),
                    worst=(n_table, i, j), n_states=int(model.n_states), worst_k=worst_k,
                    J_modal=float(np.sqrt(np.sum(e_modal))))
