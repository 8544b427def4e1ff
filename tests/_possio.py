r"""Independent references for the isolated compressible flat plate (used by test_compressible_cascade).

1. Possio's integral equation solved in real space: the kernel from the Hankel-function
   pressure field of a lumped lift, and a Gauss-Jacobi collocation of the pressure jump
   with its leading-edge singularity built in (no lattice, no duct modes).
2. panelaero's doublet-lattice method on a very high aspect-ratio rectangular wing, the
   coefficients of its mid-span strip.

Conventions are those of :mod:`flutter.aero.cascade`: semichord 1, chord from -1 to 1,
q = [h/b, alpha], lift up, moment nose up about x = a, coefficients on the chord.

Possio kernel
-------------
With :math:`\beta^2 = 1 - M^2`, :math:`\kappa = Mk/\beta`, :math:`a = kM^2/\beta^2`, the
pressure of a unit lumped lift at the origin is
:math:`p = \tfrac{i\kappa}{4\beta} e^{iax} H^{(2)}_1(\kappa\tilde r)\,y/\tilde r`,
:math:`\tilde r^2 = x^2/\beta^2 + y^2` (the convected Helmholtz equation made a Helmholtz
equation by :math:`p = e^{iax}\psi`, :math:`x = \beta\tilde x`), and the upwash on the
chord line follows from :math:`(ik + \partial_x) v = -\partial_y p`:

.. math::
    v(X) = \frac{\beta}{2\pi} e^{-ikX}\,
           \mathrm{f.p.}\!\int_{-\infty}^{X} \frac{g(x)}{x^2}\,dx, \qquad
    g(x) = -\frac{i\pi}{2}\, z H^{(2)}_1(z)\, e^{i(k + a)x}, \quad z = \kappa|x|/\beta,

a Hadamard finite part at x = 0, where :math:`g = 1 + i(k+a)x - (\kappa^2/2\beta^2)x^2\log|x| + \dots`.
The singular terms are integrated in closed form, the rest by composite Gauss-Legendre
(Bessel series near 0), the tail beyond x = -A along a rotated contour.

Collocation
-----------
:math:`\Delta p = \sqrt{(1-\xi)/(1+\xi)}\,f(\xi)`; f at the zeros
:math:`\xi_j = \cos(2j\pi/(2n+1))` of the fourth-kind Chebyshev polynomial :math:`W_n`,
weights :math:`(2\pi/(2n+1))(1 - \xi_j)`, upwash collocated at the zeros
:math:`x_i = \cos((2i-1)\pi/(2n+1))` of :math:`V_n`: this rule integrates the Cauchy part
:math:`-\beta/(2\pi(x - \xi))` exactly for polynomial f. The log part
:math:`(ik/2\pi\beta)\log|x-\xi|` is integrated by singularity subtraction with
:math:`\int\sqrt{(1-\xi)/(1+\xi)}\log|x - \xi|\,d\xi = \pi(x - \log 2)`.
Converges like :math:`n^{-3}` (about 1e-5 at n = 32, k = 1).
"""

import numpy as np
from scipy.integrate import quad
from scipy.special import digamma, factorial, hankel2, hankel2e


def possio_kernel(X, k, M, A=3.0, panel=0.02, order=10):
    """Upwash at chordwise distances X (array, semichords, |X| < A) per unit lumped lift at 0."""
    X = np.asarray(X, dtype=float)
    beta = np.sqrt(1.0 - M * M)
    kap = M * k / beta
    a = k * M * M / beta**2
    lam = k + a
    g1 = 1j * lam
    g2 = -kap**2 / (2 * beta**2)
    mm = np.arange(12)
    cser = (-1.0) ** mm / (factorial(mm) * factorial(mm + 1))
    psis = digamma(mm + 1) + digamma(mm + 2)

    def g(x):
        z = kap * np.abs(x) / beta
        return -(1j * np.pi / 2) * z * hankel2(1, z) * np.exp(1j * lam * x)

    def r(x):  # (g - 1 - g1 x)/x^2 - g2 log|x|, continuous at 0
        x = np.asarray(x, dtype=float)
        out = np.empty(x.shape, dtype=complex)
        z = kap * np.abs(x) / beta
        big = z > 0.5
        xb = x[big]
        out[big] = (g(xb) - 1 - g1 * xb) / xb**2 - g2 * np.log(np.abs(xb))
        xs, zs = x[~big], z[~big]
        h = (zs[..., None] / 2) ** (2 * mm + 1)
        J1 = (h * cser).sum(-1)
        S = (h * cser * psis).sum(-1)
        kb = kap / beta
        with np.errstate(divide="ignore", invalid="ignore"):
            # G - 1 = -(i pi/2) z J1 - z log(z/2) J1 + (z/2) S, over x^2 (z/x = kap/beta)
            Gm1 = kb**2 * (-(1j * np.pi / 2) * J1 / zs - np.log(zs / 2) * J1 / zs + 0.5 * S / zs)
            Gm1 = np.where(zs > 0, Gm1, 0.0)
            logpart = np.where(xs != 0, g2 * np.log(np.abs(xs)), 0.0)
        lx = lam * xs
        n2 = np.arange(2, 20)
        em = ((1j * lx[..., None]) ** n2 / factorial(n2)).sum(-1) / np.where(xs == 0, 1, xs) ** 2
        far = np.abs(lx) > 0.2
        em[far] = (np.expm1(1j * lx[far]) - 1j * lx[far]) / xs[far] ** 2
        out[~big] = Gm1 * np.exp(1j * lx) + em - logpart
        return out

    # tail int_{-inf}^{-A} g/x^2: x = -A - u, u -> -i y turns e^{-i Lam u} into e^{-Lam y}
    Lam = k + a + kap / beta

    def s(u):
        x = -A - u
        z = kap * (A + u) / beta
        return -(1j * np.pi / 2) * z * hankel2e(1, z) / x**2

    fy = lambda y: s(-1j * y) * np.exp(-Lam * y) * (-1j)  # noqa: E731
    re = quad(lambda y: fy(y).real, 0, np.inf, epsabs=1e-14, epsrel=1e-12, limit=200)[0]
    im = quad(lambda y: fy(y).imag, 0, np.inf, epsabs=1e-14, epsrel=1e-12, limit=200)[0]
    tail = np.exp(-1j * Lam * A) * (re + 1j * im)
    # cumulative integral of r from -A to each X (breakpoints at 0, the panels and the X)
    xg, wg = np.polynomial.legendre.leggauss(order)
    idx = np.argsort(X)
    Xs = X[idx]
    br = np.unique(np.concatenate([np.arange(-A, Xs.max() + panel, panel), [0.0], Xs]))
    br = br[(br >= -A) & (br <= Xs.max())]
    br = br[(np.abs(br) > 1e-9) | (br == 0.0)]
    lo, hi = br[:-1], br[1:]
    mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
    vals = (r(mid[:, None] + half[:, None] * xg[None, :]) * wg[None, :]).sum(1) * half
    cum = np.concatenate([[0.0], np.cumsum(vals)])
    R = np.interp(Xs, br, cum.real) + 1j * np.interp(Xs, br, cum.imag)
    F = lambda x: x * np.log(np.abs(x)) - x  # noqa: E731
    tot = tail + R + (-1.0 / Xs - 1.0 / A) + g1 * (np.log(np.abs(Xs)) - np.log(A)) + g2 * (F(Xs) - F(-A))
    v = (beta / (2 * np.pi)) * np.exp(-1j * k * Xs) * tot
    out = np.empty_like(v)
    out[idx] = v
    return out


def possio_plate(k, M, a=0.0, n=32):
    """Isolated-plate coefficients [[C_Lh, C_Lalpha], [C_Mh, C_Malpha]] by Gauss-Jacobi collocation, k > 0."""
    j = np.arange(1, n + 1)
    th = 2 * j * np.pi / (2 * n + 1)
    xi = np.cos(th)
    w = (2 * np.pi / (2 * n + 1)) * (1 - np.cos(th))
    x = np.cos((2 * j - 1) * np.pi / (2 * n + 1))
    beta = np.sqrt(1 - M * M)
    X = x[:, None] - xi[None, :]
    K = possio_kernel(X.ravel(), k, M).reshape(X.shape)
    clog = 1j * k / (2 * np.pi * beta)
    LG = np.log(np.abs(X))
    Ks = K + beta / (2 * np.pi * X) - clog * LG  # continuous remainder
    lam = np.array([1.0 / np.prod((xi[i] - np.delete(xi, i)) * 2.0) for i in range(n)])  # barycentric weights
    L = (lam[None, :] / X) / (lam[None, :] / X).sum(1, keepdims=True)  # Lagrange basis of the nodes at x_i
    I = np.pi * (x - np.log(2.0))
    Amat = w[None, :] * (-beta / (2 * np.pi * X) + Ks + clog * LG) + clog * (I - (w[None, :] * LG).sum(1))[:, None] * L
    rhs = np.column_stack([1j * k * np.ones(n), -(1 + 1j * k * (x - a))])
    f = np.linalg.solve(Amat, rhs)
    return np.array([(w[:, None] * f).sum(0), -0.5 * (w[:, None] * (xi - a)[:, None] * f).sum(0)])


def dlm_strip(k, M, a=0.0, n_chord=12, width=0.25, growth=1.15, half_span=400.0, method="parabolic"):
    """Mid-span strip of panelaero's DLM on a rectangular wing of span 2 * half_span semichords.

    Boxes: n_chord equal boxes along the chord; spanwise widths ``width`` (chords) at mid-span,
    growing geometrically by ``growth`` towards the tips.
    """
    state = np.geterr()
    try:
        from panelaero import DLM
    finally:
        np.seterr(**state)
    x = np.linspace(-1.0, 1.0, n_chord + 1)
    e = [0.5 * 2 * width]
    while e[-1] < half_span:
        e.append(e[-1] + 2 * width * growth ** len(e))
    y = np.concatenate([-np.array(e[::-1]), np.array(e)])
    ns = y.size - 1
    P = np.array([[[x[i], y[j], 0], [x[i + 1], y[j], 0], [x[i + 1], y[j + 1], 0], [x[i], y[j + 1], 0]]
                  for j in range(ns) for i in range(n_chord)], dtype=float)
    l1, l2, b1 = P[:, 1] - P[:, 0], P[:, 2] - P[:, 3], P[:, 3] - P[:, 0]
    lm = 0.5 * (l1 + l2)
    grid = {"n": len(P), "l": lm[:, 0].copy(), "A": np.abs(lm[:, 0] * b1[:, 1]), "N": np.tile([0, 0, 1.0], (len(P), 1)),
            "offset_l": P[:, 0] + 0.25 * lm + 0.5 * b1, "offset_k": P[:, 0] + 0.5 * lm + 0.5 * b1,
            "offset_j": P[:, 0] + 0.75 * lm + 0.5 * b1, "offset_P1": P[:, 0] + 0.25 * l1, "offset_P3": P[:, 3] + 0.25 * l2}
    xj, xl, dx = grid["offset_j"][:, 0].copy(), grid["offset_l"][:, 0].copy(), grid["l"].copy()
    with np.errstate(all="ignore"):
        Q = DLM.calc_Qjj(grid, M, k, method=method)  # delta cp = Q w, w = normalwash = -(upwash of the surface)
    mid = slice((ns // 2) * n_chord, (ns // 2 + 1) * n_chord)
    out = np.zeros((2, 2), dtype=complex)
    for col, (h, al) in enumerate([(1.0, 0.0), (0.0, 1.0)]):
        cp = Q @ (-(1j * k * h - al * (1 + 1j * k * (xj - a))))
        out[0, col] = (cp[mid] * dx[mid]).sum() / 2.0
        out[1, col] = -(cp[mid] * dx[mid] * (xl[mid] - a)).sum() / 4.0
    return out
