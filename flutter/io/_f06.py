r"""Nastran ``.f06`` output: the REAL EIGENVALUES table and the FLUTTER SUMMARY of a PK/PKNL run.

An ``.f06`` file is paged: each page starts with a three-line header (a line with ``1`` in
column 1, the title and ``PAGE n``; the subtitle; a line with ``0`` in column 1, the label
and ``SUBCASE n`` on the right). A table that runs over a page goes on after the next page
header, its column headings (and, for the flutter summary, its POINT line) printed again.
The readers here skip page headers wherever they fall, take the subcase from them and join
the parts of a table.

Damping. Nastran's PK flutter summary prints for each root :math:`p = \omega(\gamma + i)`
(rad/s, "COMPLEX EIGENVALUE") the damping :math:`g = 2\gamma = 2\operatorname{Re}p /
\operatorname{Im}p` and the frequency :math:`\operatorname{Im}p / 2\pi` (Hz). The project
writes :math:`p = i\omega(1 + ia)`, so its damping factor is

.. math:: a = -\operatorname{Re}p / \operatorname{Im}p = -g/2 ,

negative (g > 0) for flutter. For a non-oscillatory root (:math:`\operatorname{Im}p = 0`,
KFREQ = 0) Nastran prints another measure, :math:`g = 2\operatorname{Re}p\,(c/V)/\ln 2`
(c = REFC/2), and the damping factor is infinite (-inf growing, +inf decaying), as in
:attr:`flutter.FlutterResult.damping`.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rfa.io import atomic_write

from .._system import AeroelasticSystem

__all__ = ["FlutterSummary", "read_f06_eigenvalues", "read_f06_flutter", "damping_factor_from_g",
           "g_from_damping_factor", "write_f06"]

_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[EeDd][-+]?\d+)?"
_EIGEN_ROW = re.compile(r"^\s*(\d+)\s+(\d+)" + (r"\s+(" + _NUMBER + r")") * 5 + r"\s*$")
_SUBCASE = re.compile(r"\bSUBCASE\s+(\d+)\s*$")
_POINT = re.compile(r"POINT\s*=\s*(\d+)")
_MACH = re.compile(r"MACH NUMBER\s*=\s*(" + _NUMBER + ")")
_DENSITY = re.compile(r"DENSITY RATIO\s*=\s*(" + _NUMBER + ")")
_METHOD = re.compile(r"METHOD\s*=\s*(\w+)")
_LN2 = np.log(2.0)


def damping_factor_from_g(g):
    r"""The project's damping factor a from Nastran's damping g: a = -g/2.

    Nastran's g = 2 Re p / Im p, the project's a = -Re p / Im p (flutter when a < 0, g > 0).

    Examples
    --------
    >>> import flutter
    >>> float(flutter.io.damping_factor_from_g(0.03))
    -0.015
    """
    return -0.5 * np.asarray(g, dtype=float)


def g_from_damping_factor(a):
    """Nastran's damping g from the project's damping factor a: g = -2a."""
    return -2.0 * np.asarray(a, dtype=float)


def _page_header(line):
    return line[:1] == "1" and "PAGE" in line


def _lines(path):
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"f06 file {str(path)!r} does not exist")
    return path.read_bytes().decode("latin-1").splitlines()


def _body(path):
    """(index, line, subcase) of every line of an f06 outside its page headers.

    A page starts with a line whose carriage control is '1' and that names the PAGE; the two
    lines after it are the page's title lines, one of which ends with 'SUBCASE n' (the subcase
    in force for the page's body until the next page says otherwise).
    """
    sub, skip = None, 0
    for n, line in enumerate(_lines(path)):
        if _page_header(line):
            skip = 2
            continue
        if skip:
            skip -= 1
            m = _SUBCASE.search(line)
            if m:
                sub = int(m.group(1))
            continue
        yield n, line, sub


# ---------------------------------------------------------------------------------- eigenvalues
def read_f06_eigenvalues(path, *, reference_length, density, subcase=None):
    r"""An aeroelastic system from the REAL EIGENVALUES table of an ``.f06`` file.

    The generalized mass and stiffness of the normal modes give diagonal K and M (no
    damping), in the order of the table.

    Parameters
    ----------
    path : str or os.PathLike
        The ``.f06`` file.
    reference_length : float
        c of the aerodynamic tables, REFC/2 for Nastran's QHH (k = omega (REFC/2) / V).
    density : float
        Air density of the flutter analysis (RHOREF times the density ratio).
    subcase : int, optional
        Subcase of the table when the file has several tables that differ.

    Returns
    -------
    flutter.AeroelasticSystem
        K = diag(generalized stiffness), M = diag(generalized mass), shapes (m, m); labels
        ``"mode 1"``, ... from the MODE NO. column.

    Raises
    ------
    FileNotFoundError
        A missing file.
    ValueError
        No REAL EIGENVALUES table; several different tables and no (or an unknown)
        ``subcase``; a mode with a generalized mass that is not positive (eigenvectors not
        computed?).

    Notes
    -----
    Rigid-body modes have eigenvalues near zero of either sign (-3.0E-08 is typical): their
    stiffness is kept as printed. The table prints 7 significant digits; KHH and MHH written
    with OUTPUT4 are exact (:func:`flutter.io.system_from_op4`).

    Examples
    --------
    >>> import os, tempfile, numpy as np, flutter
    >>> path = os.path.join(tempfile.mkdtemp(), "modes.f06")
    >>> system = flutter.AeroelasticSystem(np.diag([0.0, 4.0]), np.eye(2), reference_length=1.0, density=1.2)
    >>> flutter.io.write_f06(path, system=system)
    >>> flutter.io.read_f06_eigenvalues(path, reference_length=1.0, density=1.2).in_vacuo_frequencies()
    array([0., 2.])
    """
    tables = []  # (subcase, first line, rows)
    current = None
    for n, line, sub in _body(path):
        if "R E A L   E I G E N V A L U E S" in line:
            if current is None or (current[0] != sub):
                current = [sub, n + 1, []]
                tables.append(current)
            continue
        if current is None:
            continue
        row = _EIGEN_ROW.match(line)
        if row:
            mode = int(row.group(1))
            if current[2] and mode <= current[2][-1][0]:  # numbering starts again: another table
                current = [sub, n + 1, []]
                tables.append(current)
            current[2].append((mode, *(float(row.group(j).upper().replace("D", "E")) for j in range(3, 8))))
            continue
        text = line.strip()
        if not current[2] or not text or text.startswith(("MODE", "NO.", "(", "SUPERELEMENT")) \
                or text.strip("0 ") == "":
            continue  # headings (before the first row any line is one)
        current = None  # the table ended
    tables = [t for t in tables if t[2]]
    if not tables:
        raise ValueError(f"{path}: no REAL EIGENVALUES table (with rows MODE, ORDER, EIGENVALUE, RADIANS, CYCLES, "
                         "GENERALIZED MASS, GENERALIZED STIFFNESS)")
    if subcase is not None:
        chosen = [t for t in tables if t[0] == subcase]
        if not chosen:
            raise ValueError(f"{path}: no REAL EIGENVALUES table for subcase {subcase} (subcases: "
                             f"{sorted({t[0] for t in tables}, key=str)})")
        tables = chosen
    distinct = []
    for t in tables:
        if not any(t[2] == d[2] for d in distinct):
            distinct.append(t)
    if len(distinct) > 1:
        where = ", ".join(f"line {t[1]} (subcase {t[0]}, {len(t[2])} modes)" for t in distinct)
        raise ValueError(f"{path}: {len(distinct)} different REAL EIGENVALUES tables: {where}; pass subcase=")
    rows = np.array([r[1:] for r in distinct[0][2]])
    modes = [r[0] for r in distinct[0][2]]
    mass, stiffness = rows[:, 3], rows[:, 4]
    bad = np.flatnonzero(~(mass > 0))
    if bad.size:
        raise ValueError(f"{path}: generalized mass {mass[bad[0]]:g} of mode {modes[bad[0]]} (table at line "
                         f"{distinct[0][1]}) is not positive: were the eigenvectors computed?")
    return AeroelasticSystem(np.diag(stiffness), np.diag(mass), reference_length=reference_length, density=density,
                             labels=[f"mode {j}" for j in modes])


# ---------------------------------------------------------------------------------- flutter summary
@dataclass(frozen=True, eq=False)
class FlutterSummary:
    r"""One POINT of a FLUTTER SUMMARY: a branch of roots over the velocities of a subcase.

    Attributes
    ----------
    subcase : int or None
        From the page headers.
    point : int
        POINT number (Nastran's branch, in mode order).
    method : str
        "PK", "PKNL", ...
    mach, density_ratio : ndarray, shape (n,)
        Per row (constant for PK, from the header; per row for PKNL).
    kfreq : ndarray, shape (n,)
        Reduced frequency omega (REFC/2) / V.
    velocity : ndarray, shape (n,)
        As printed (V / VREF when PARAM VREF is set).
    damping : ndarray, shape (n,)
        Nastran's g (= 2 Re p / Im p for oscillatory roots).
    frequency : ndarray, shape (n,)
        Hz.
    eigenvalue : ndarray, shape (n,), complex
        p, rad/s.
    line : int
        Line of the FLUTTER SUMMARY heading of the first part (1-based).
    """

    subcase: int | None
    point: int
    method: str
    mach: np.ndarray
    density_ratio: np.ndarray
    kfreq: np.ndarray
    velocity: np.ndarray
    damping: np.ndarray
    frequency: np.ndarray
    eigenvalue: np.ndarray
    line: int

    @property
    def damping_factor(self):
        r"""The project's damping factor a = -Re p / Im p = -g/2, shape (n,); -inf (growing) or
        +inf (decaying) for a non-oscillatory root (Im p = 0), 0 for p = 0."""
        re, w = self.eigenvalue.real, np.abs(self.eigenvalue.imag)
        with np.errstate(divide="ignore", invalid="ignore"):
            a = np.where(w > 0, -re / np.where(w > 0, w, 1.0), -np.sign(re) * np.inf)
        return np.where((w == 0) & (re == 0), 0.0, a)

    @property
    def omega(self):
        """Aeroelastic frequency |Im p|, rad/s, shape (n,)."""
        return np.abs(self.eigenvalue.imag)

    def __repr__(self):
        return (f"FlutterSummary(subcase={self.subcase}, point={self.point}, method={self.method!r}, "
                f"mach={self.mach[0]:g}, rows={self.velocity.size})")


def read_f06_flutter(path):
    r"""Every FLUTTER SUMMARY of an ``.f06`` file (PK and PKNL layouts).

    Parameters
    ----------
    path : str or os.PathLike

    Returns
    -------
    list of FlutterSummary
        One per (subcase, POINT), in file order; a table split by page breaks is one summary.

    Raises
    ------
    FileNotFoundError
        A missing file.
    ValueError
        No FLUTTER SUMMARY; a row of a summary that is not numbers (named by line).

    Notes
    -----
    PK layout: ``POINT = p  MACH NUMBER = M  DENSITY RATIO = r  METHOD = PK`` then rows of
    KFREQ, 1./KFREQ, VELOCITY, DAMPING, FREQUENCY, Re p, Im p. PKNL: ``POINT = p  METHOD =
    PKNL`` then rows of KFREQ, 1./KFREQ, DENSITY, MACH NO., VELOCITY, DAMPING, FREQUENCY, Re p,
    Im p. Convert g with :func:`damping_factor_from_g` or use
    :attr:`FlutterSummary.damping_factor`.

    Examples
    --------
    >>> import os, tempfile, numpy as np, flutter
    >>> from flutter.cases import typical_section
    >>> case = typical_section()
    >>> res = flutter.pk(case.system, case.gaf(np.linspace(0, 2, 21)), np.linspace(1.0, 2.0, 3))
    >>> path = os.path.join(tempfile.mkdtemp(), "run.f06")
    >>> flutter.io.write_f06(path, results=res)
    >>> [s.point for s in flutter.io.read_f06_flutter(path)]
    [1, 2]
    """
    summaries = []  # dicts being filled
    in_summary, current, columns = False, None, 0
    for n, line, sub in _body(path):
        if "FLUTTER  SUMMARY" in line or "F L U T T E R   S U M M A R Y" in line:
            in_summary, heading = True, n + 1
            continue
        if not in_summary:
            continue
        point = _POINT.search(line)
        if point:
            mach, dens, meth = _MACH.search(line), _DENSITY.search(line), _METHOD.search(line)
            key = (sub, int(point.group(1)), _num(mach.group(1)) if mach else None,
                   _num(dens.group(1)) if dens else None, meth.group(1).upper() if meth else "")
            last = summaries[-1] if summaries else None
            if last is not None and last["key"] == key:
                current = last  # the same table continued on a new page
            else:
                current = dict(key=key, line=heading, rows=[])
                summaries.append(current)
            columns = 0
            continue
        text = line.strip()
        if current is not None and text.startswith("KFREQ"):
            columns = 9 if "MACH" in text else 7
            continue
        if current is not None and columns and text and text[0] in "+-.0123456789":
            tokens = text.split()
            try:
                values = [_num(t) for t in tokens]
            except ValueError:
                raise ValueError(f"{path}, line {n + 1}: a row of FLUTTER SUMMARY point {current['key'][1]} that is "
                                 f"not {columns} numbers: {text[:60]!r}") from None
            if len(values) != columns:
                raise ValueError(f"{path}, line {n + 1}: {len(values)} numbers in a row of FLUTTER SUMMARY point "
                                 f"{current['key'][1]}, expected {columns}")
            current["rows"].append(values)
            continue
        if text.startswith("CONFIGURATION") or not text:
            continue
        in_summary, current, columns = False, None, 0  # something else: the summary ended
    out = []
    for s in summaries:
        if not s["rows"]:
            continue
        sub_, point, mach, dens, method = s["key"]
        r = np.array(s["rows"])
        if r.shape[1] == 9:  # PKNL: density and Mach per row
            kf, _, dens_, mach_, V, g, f, re, im = r.T
        else:
            kf, _, V, g, f, re, im = r.T
            mach_, dens_ = np.full(r.shape[0], np.nan if mach is None else mach), \
                np.full(r.shape[0], np.nan if dens is None else dens)
        out.append(FlutterSummary(sub_, point, method, mach_, dens_, kf, V, g, f, re + 1j * im, s["line"]))
    if not out:
        raise ValueError(f"{path}: no FLUTTER SUMMARY with rows (a PK or PKNL flutter run prints one per point)")
    return out


def _num(text):
    return float(text.upper().replace("D", "E"))


# ---------------------------------------------------------------------------------- writing
class _Pages:
    """Nastran-style pages: a three-line header, then at most ``length`` lines of body."""

    def __init__(self, title, subtitle, label, subcase, length):
        self.title, self.subtitle, self.label, self.subcase, self.length = title, subtitle, label, subcase, length
        self.out, self.page, self.used = [], 0, length

    def new_page(self):
        self.page += 1
        self.out.append(f"1    {self.title[:70]:<70s}     rfa-flutter (Nastran layout)   PAGE {self.page:5d}")
        self.out.append(f"      {self.subtitle[:100]}")
        label = f"0     {self.label[:80]:<80s}"
        self.out.append(label + (f"{'SUBCASE ' + str(self.subcase):>38s}" if self.subcase is not None else ""))
        self.used = 0

    def block(self, heading, rows):
        """Print heading lines then rows, starting a page (and repeating the heading) when one is full."""
        if self.used + len(heading) + 1 > self.length:
            self.new_page()
        self.out += heading
        self.used += len(heading)
        for row in rows:
            if self.used >= self.length:
                self.new_page()
                self.out += heading
                self.used += len(heading)
            self.out.append(row)
            self.used += 1


def write_f06(path, *, system=None, results=None, mach=0.0, density_ratio=1.0, velocity_scale=1.0,
              subcase=1, title="rfa-flutter", subtitle="FLUTTER ANALYSIS", label="PK METHOD", lines_per_page=50):
    r"""Write a REAL EIGENVALUES table and a FLUTTER SUMMARY in Nastran's ``.f06`` layout (atomically).

    For handing the project's results to tools that read Nastran output (and for testing the
    readers): pages with three-line headers, tables continued over page breaks with their
    headings repeated, as Nastran prints them.

    Parameters
    ----------
    path : str or os.PathLike
    system : flutter.AeroelasticSystem, optional
        A modal system (diagonal K and M): its REAL EIGENVALUES table.
    results : flutter.FlutterResult, optional
        A p-k (or other) sweep: one FLUTTER SUMMARY point per branch, PK layout, with
        KFREQ = omega c / V (c from ``results.info["reference_length"]``, else the
        system's), g = 2 Re p / Im p.
    mach, density_ratio : float
        Printed in the POINT lines.
    velocity_scale : float
        VREF: velocities are printed as V / VREF.
    subcase : int or None
    title, subtitle, label : str
        Page header texts.
    lines_per_page : int
        Body lines per page (Nastran prints about 50).

    Raises
    ------
    ValueError
        Neither system nor results; a system with non-diagonal K or M; no reference length
        for KFREQ.
    """
    if system is None and results is None:
        raise ValueError("write_f06 needs a system (REAL EIGENVALUES) or results (FLUTTER SUMMARY)")
    pages = _Pages(title, subtitle, label, subcase, int(lines_per_page))
    if system is not None:
        K, M = np.asarray(system.K), np.asarray(system.M)
        for name, X in (("K", K), ("M", M)):
            off = X - np.diag(np.diag(X))
            if np.iscomplexobj(X) or np.abs(off).max(initial=0.0) > 1e-12 * np.abs(X).max(initial=0.0):
                raise ValueError(f"the REAL EIGENVALUES table describes normal modes: the system's {name} must be "
                                 "real and diagonal (transform to its in-vacuo modes first)")
        k, m = np.diag(K).real, np.diag(M).real
        lam = k / m
        rad = np.sqrt(np.abs(lam))
        heading = ["", f"{'':46s}R E A L   E I G E N V A L U E S",
                   "   MODE    EXTRACTION      EIGENVALUE            RADIANS             CYCLES            GENERALIZED"
                   "         GENERALIZED",
                   "    NO.       ORDER                                                                       MASS      "
                   "        STIFFNESS"]
        rows = [f"{j + 1:9d}{j + 1:10d}{lam[j]:20.6E}{rad[j]:20.6E}{rad[j] / (2 * np.pi):20.6E}{m[j]:20.6E}{k[j]:20.6E}"
                for j in range(lam.size)]
        pages.new_page()
        pages.block(heading, rows)
    if results is not None:
        c = results.info.get("reference_length", getattr(system, "reference_length", None))
        if c is None:
            raise ValueError("KFREQ needs the reference length: results.info['reference_length'] or a system")
        V = np.asarray(results.velocity, dtype=float)
        p = np.asarray(results.eigenvalues)
        pages.new_page()
        for j in range(p.shape[1]):
            pj = np.where(p[:, j].imag < 0, p[:, j].conj(), p[:, j])
            w = pj.imag
            kf = w * c / V
            with np.errstate(divide="ignore", invalid="ignore"):
                g = np.where(w > 0, 2 * pj.real / np.where(w > 0, w, 1.0), 2 * pj.real * c / (V * _LN2))
                inv = np.where(kf > 0, 1.0 / np.where(kf > 0, kf, 1.0), 9.9999996e24)
            heading = [f"0{'':55s}FLUTTER  SUMMARY",
                       f"{'':25s}CONFIGURATION = AEROSG2D     XY-SYMMETRY = ASYMMETRIC     XZ-SYMMETRY = ASYMMETRIC",
                       f"       POINT = {j + 1:4d}     MACH NUMBER = {mach:7.4f}     DENSITY RATIO = {density_ratio:11.4E}"
                       "     METHOD = PK", "", "",
                       "       KFREQ            1./KFREQ         VELOCITY            DAMPING         FREQUENCY     "
                       "       COMPLEX   EIGENVALUE"]
            rows = [f"{kf[i]:14.4f}{inv[i]:20.7E}{V[i] / velocity_scale:18.7E}{g[i]:18.7E}{w[i] / (2 * np.pi):18.7E}"
                    f"{pj[i].real:18.7E}{pj[i].imag:18.7E}" for i in range(V.size)]
            if j:
                pages.new_page()
            pages.block(heading, rows)
    with atomic_write(path, "w") as fh:
        fh.write("\n".join(pages.out) + "\n")
