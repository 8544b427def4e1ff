r"""The registry of formulations: one table read by the pole selection, the command line and the studies.

Each entry says how a formulation is fitted for a given size (number of poles, lags or
states), which keyword options that fit accepts (an option of another formulation is an
error, never silently ignored), how its auxiliary states are counted, and what it needs
installed. A new formulation is one module in rfa plus one :func:`register_formulation` call.

>>> import rfa
>>> [name for name in rfa.formulations()][:3]
['roger', 'ms', 'als']
>>> rfa.get_formulation("roger").states(3, 2)
(6, 6)
"""

from __future__ import annotations

import importlib.util
import inspect
from dataclasses import dataclass, field

__all__ = ["Formulation", "register_formulation", "get_formulation", "formulations", "fit"]

#: options every sweep may pass (select_poles); dropped without error where a formulation has no use for them
SWEEP_OPTIONS = ("restarts", "seed")


@dataclass(frozen=True)
class Formulation:
    """One registered formulation.

    Attributes
    ----------
    name : str
        Registry key (``formulation=`` of :func:`rfa.select_poles`, ``--method`` of ``flutter fit``).
    title : str
        Short human-readable name for tables and plots.
    fit_function : callable
        ``fit_function(table, size, **options) -> rfa.AeroModel``.
    size_name : str
        What the size counts, singular: "pole", "lag", "state", ...
    states : callable
        ``states(size, m) -> (fewest, most)`` auxiliary states of a fit of that size with m
        coordinates (equal when the count is exact; the peers' minimal realizations know
        theirs only after the fit).
    description : str
    options : frozenset of str, callable or None
        Keyword options accepted by ``fit_function``; a callable returns them (read from
        the signature of the function it wraps when asked); None: the keyword-only
        parameters of ``fit_function``.
    continuation : bool
        ``fit_function`` accepts ``previous=`` (the fit of the size below) as a start.
    requires : tuple of str
        Importable modules it needs (an optional extra), checked by :meth:`available`.
    extra : str or None
        The pip extra that installs ``requires``.
    """

    name: str
    title: str
    fit_function: object = field(repr=False)
    size_name: str
    states: object = field(repr=False)
    description: str = ""
    options: object = None
    continuation: bool = False
    requires: tuple = ()
    extra: str | None = None

    def accepted_options(self):
        """The keyword options of the fit (``previous`` excluded)."""
        if callable(self.options):
            return frozenset(self.options())
        if self.options is not None:
            return frozenset(self.options)
        params = inspect.signature(self.fit_function).parameters.values()
        return frozenset(p.name for p in params if p.kind is p.KEYWORD_ONLY and p.name != "previous")

    def available(self):
        """True when every module of ``requires`` is installed."""
        return all(importlib.util.find_spec(mod) is not None for mod in self.requires)

    def check_options(self, options):
        """Raise ``ValueError`` naming options this formulation does not take."""
        bad = sorted(set(options) - self.accepted_options())
        if bad:
            raise ValueError(f"options {bad} apply to other formulations, not to formulation={self.name!r}; "
                             f"its options are {sorted(self.accepted_options())}")

    def fit(self, table, size, *, previous=None, **options):
        """Fit ``table`` with this formulation at ``size``; ``previous`` is used only with continuation.

        Raises
        ------
        ValueError
            An option of another formulation, or the formulation's extra is not installed.
        """
        if not self.available():
            raise ValueError(f"formulation {self.name!r} ({self.title}) needs {', '.join(self.requires)}: "
                             f"pip install 'rfa-flutter[{self.extra}]'" if self.extra else
                             f"formulation {self.name!r} needs {', '.join(self.requires)}")
        self.check_options(options)
        if self.continuation:
            options["previous"] = previous
        return self.fit_function(table, size, **options)

    def sweep_options(self, **candidates):
        """The subset of ``candidates`` (sweep-level options) this formulation takes.

        ``restarts`` and ``seed`` are dropped where unused; any other option it does not
        take must be None (weights, backward tables, bounds) or an error is raised.
        """
        accepted = self.accepted_options()
        out = {}
        for name, value in candidates.items():
            if name in accepted:
                out[name] = value
            elif name not in SWEEP_OPTIONS and value is not None and not (name == "match_steady" and value):
                raise ValueError(f"formulation {self.name!r} ({self.title}) does not take {name}")
        return out


_REGISTRY: dict[str, Formulation] = {}


def register_formulation(formulation, *, replace=False):
    """Add a :class:`Formulation` to the registry (``replace=True`` to redefine an entry)."""
    if not isinstance(formulation, Formulation):
        raise ValueError(f"expected an rfa.Formulation, got {type(formulation).__name__}")
    if formulation.name in _REGISTRY and not replace:
        raise ValueError(f"formulation {formulation.name!r} is already registered (replace=True to redefine it)")
    _REGISTRY[formulation.name] = formulation
    return formulation


def get_formulation(name):
    """The registered :class:`Formulation` called ``name``; ``ValueError`` listing the known ones otherwise."""
    if isinstance(name, Formulation):
        return name
    try:
        return _REGISTRY[name]
    except (KeyError, TypeError):
        raise ValueError(f"formulation must be one of {', '.join(map(repr, _REGISTRY))}, got {name!r}") from None


def formulations(*, available=False):
    """Registered formulations by name, in registration order (``available=True``: installed ones only)."""
    return {name: f for name, f in _REGISTRY.items() if not available or f.available()}


def fit(table, formulation, size, **options):
    """Fit ``table`` with a registered formulation at ``size`` (poles, lags or states: see the registry).

    Parameters
    ----------
    table : rfa.GAFTable
    formulation : str
        A name of :func:`rfa.formulations`.
    size : int
    **options
        Options of that formulation only (:meth:`Formulation.accepted_options`).

    Returns
    -------
    rfa.AeroModel

    Examples
    --------
    >>> import numpy as np, rfa
    >>> k = np.linspace(0.0, 2.0, 12)
    >>> s = 1j * k
    >>> tab = rfa.GAFTable(k, (1.0 + s / (s + 0.4))[:, None, None], 1.0)
    >>> model = rfa.fit(tab, "ms", 1, restarts=1)
    >>> model.n_states, round(float(model.poles[0]), 6)
    (1, -0.4)
    """
    return get_formulation(formulation).fit(table, size, **options)


# ------------------------------------------------------------------ the project's formulations
def _fit_ms(table, n_poles, *, previous=None, **options):
    from ._minimum_state import fit_minimum_state
    from ._model import MinimumStateModel

    if (isinstance(previous, MinimumStateModel) and previous.n_states == n_poles - 1
            and not previous.has_complex_poles and previous.n_modes == table.n_modes):
        options.setdefault("initial", previous)
    return fit_minimum_state(table, n_poles, method="nls", **options)


def _fit_als(table, n_poles, **options):
    from ._minimum_state import fit_minimum_state

    return fit_minimum_state(table, n_poles, method="als", **options)


def _fit_roger(table, n_lags, *, previous=None, **options):
    from ._roger_lags import fit_roger_optimized

    return fit_roger_optimized(table, n_lags, previous=previous, **options)


def _ms_options():
    from ._minimum_state import fit_minimum_state

    params = inspect.signature(fit_minimum_state).parameters.values()
    return frozenset(p.name for p in params if p.kind is p.KEYWORD_ONLY) - {"method", "als_iterations"}


def _one_per(size, m):
    return size, size


def _m_per(size, m):
    return m * size, m * size


register_formulation(Formulation(
    "roger", "Roger (optimised lags)", _fit_roger, "lag", _m_per,
    description="A0 + s A1 + s^2 A2 + sum_j s/(s + b_j) A_{2+j}: lags optimised (variable projection), "
                "lag matrices by convex least squares (cvxpy + Clarabel); m states per lag",
    options=frozenset({"pole_bounds", "weights", "match_steady", "backward_table", "complex_coefficients",
                       "solver_options", "max_iter", "lag_separation"}),
    continuation=True))
register_formulation(Formulation(
    "ms", "MS-NLS (CasADi)", _fit_ms, "pole", _one_per,
    description="Karpel's minimum state, n_p real poles shared by all elements, the whole fit by IPOPT "
                "(CasADi), poles bounded and separated; one state per pole",
    options=_ms_options, continuation=True))
register_formulation(Formulation(
    "als", "MS-ALS (Appendix A)", _fit_als, "pole", _one_per,
    description="Karpel's minimum state by the alternating least squares of Tran et al. (2003), Appendix A, "
                "from random fixed poles (the paper's baseline); one state per pole",
    options=frozenset({"restarts", "seed", "pole_bounds", "weights", "match_steady", "initial_poles",
                       "complex_coefficients", "als_iterations", "backward_table"})))


# ------------------------------------------------------------------ new formulations and the peers
def _fit_extended(table, n_states, **options):
    from ._matrix_pade import fit_matrix_pade

    return fit_matrix_pade(table, n_states, **options)


def _fit_vf(table, n_poles, **options):
    from ._peers import fit_vector_fitting

    return fit_vector_fitting(table, n_poles, **options)


def _fit_aaa(table, n_poles, **options):
    from ._peers import fit_aaa

    return fit_aaa(table, n_poles, **options)


def _fit_ms_complex(table, n_states, *, previous=None, **options):
    from ._minimum_state import fit_minimum_state

    options.setdefault("complex_pairs", n_states // 2)
    options.setdefault("split_pairs", True)
    return fit_minimum_state(table, n_states, method="nls", **options)


def _ms_complex_options():
    return _ms_options() - {"initial"}


def _pole_states(size, m):
    return size, m * size


register_formulation(Formulation(
    "extended", "EMMP (lags per column)", _fit_extended, "state", _one_per,
    description="extended modified matrix Pade (Tiffany & Adams 1988): each column of A has its own lags, "
                "optimised by variable projection and given greedily; one state per lag",
    options=frozenset({"lags_per_column", "pole_bounds", "weights", "match_steady", "backward_table",
                       "complex_coefficients", "max_iter", "lag_separation"})))
register_formulation(Formulation(
    "vf", "vector fitting (scikit-rf)", _fit_vf, "pole", _pole_states,
    description="scikit-rf vector fitting of (A - A0)/s with common poles, residues realized minimally "
                "(rank by SVD, rtol 1e-8): rank of each residue states per pole; real-mode tables",
    options=frozenset({"complex_pairs", "rank_tol", "max_iterations", "weights", "match_steady"}),
    requires=("skrf",), extra="peers"))
register_formulation(Formulation(
    "aaa", "AAA (scipy)", _fit_aaa, "pole", lambda size, m: (1, m * size),
    description="scipy AAA poles of a random combination of the elements (stable ones inside the pole bounds "
                "kept), residues by "
                "least squares on J, realized minimally (rank by SVD, rtol 1e-8)",
    options=frozenset({"rank_tol", "seed", "pole_bounds", "weights", "match_steady", "backward_table"}),
    requires=("scipy.interpolate",), extra="peers"))


def _has_complex_pole_nls():
    from ._minimum_state import fit_minimum_state

    return "complex_pairs" in inspect.signature(fit_minimum_state).parameters


if _has_complex_pole_nls():  # the NLS core with complex-conjugate pole pairs (Re r < 0 as constraints)
    register_formulation(Formulation(
        "ms-complex", "MS-NLS complex poles", _fit_ms_complex, "state", _one_per,
        description="Karpel's minimum state with complex-conjugate pole pairs (up to n // 2 pairs by default, "
                    "option complex_pairs; overdamped pairs split into real poles when that lowers J, "
                    "split_pairs), CasADi NLS with Re r < 0, pairs kept apart; one state per real pole, "
                    "two per pair",
        options=_ms_complex_options))
