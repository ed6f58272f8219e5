"""The paper's theory of the single cell and the mean-field tissue, as plain functions.

Everything here is closed form or the root of a scalar equation; nothing simulates.  The
equations are those of the main text (Eqs. 6-8: ``G_aff``, ``beta_1``, ``E_eff``) and of
the supplement, Sec. II (the stress-free hexagon and the stability of a single cell), with
one correction stated in docs/theory.md: the supplement's "exact" single-cell curve solves
affine equations whose vertex forces do not balance, so it is not given here.  The true
equilibria of a free cell form one-parameter families: centrally symmetric equiangular
hexagons (:func:`single_cell_equilibrium`) up to the edge collapse, parallelograms
(:func:`collapsed_cell`) past it.

Units: lengths sqrt(A0), areas A0, stresses and moduli K_A A0, energies K_A A0^2; ``K_P``
in K_A A0 and ``P0`` in sqrt(A0), as everywhere in vertexflow (docs/model.md).  Every
function takes the model parameters ``K_P, P0, K_A, A0`` by keyword with the paper's
defaults (:mod:`vertexflow.defaults`).

Two flavours of the mean-field formulas exist in the paper and both are offered through
``exact``: ``exact=True`` uses the stress-free regular hexagon of the actual parameters
(radius R_h from the supplement's cubic; the supplement's Eq. for beta_1 and its
Fig. S4b), ``exact=False`` the incompressible limit ``A = A0``, ``P = P0*`` of the main
text (Eqs. 6 and 7).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import defaults
from .errors import ParameterError
from .validation import require_number

#: sqrt(8 sqrt 3): the perimeter of a regular hexagon of unit area, i.e. the shape index
#: P0* = 3.7224 of the hexagonal rigidity transition (main text, below Eq. 6).
SHAPE_INDEX_HEXAGON = float(np.sqrt(8.0 * np.sqrt(3.0)))


def _params(K_P, P0, K_A, A0) -> tuple[float, float, float, float]:
    return (require_number("K_P", K_P, minimum=0, strict=True),
            require_number("P0", P0, minimum=0),
            require_number("K_A", K_A, minimum=0, strict=True),
            require_number("A0", A0, minimum=0, strict=True))


def p0_star(A0: float = defaults.A0) -> float:
    """P0* = sqrt(8 sqrt 3 A0), the perimeter of the regular hexagon of area A0
    (sqrt(A0)); 3.7224 for A0 = 1 (main text, below Eq. 6)."""
    return SHAPE_INDEX_HEXAGON * np.sqrt(require_number("A0", A0, minimum=0, strict=True))


@dataclass(frozen=True)
class Hexagon:
    """A regular hexagon: circumradius ``R`` (sqrt(A0)), ``area`` (A0), ``perimeter``
    (sqrt(A0))."""

    R: float
    area: float
    perimeter: float

    @classmethod
    def of_radius(cls, R: float) -> "Hexagon":
        return cls(float(R), 1.5 * np.sqrt(3.0) * R * R, 6.0 * float(R))


def stress_free_hexagon(K_P: float = defaults.K_P, P0: float = defaults.P0,
                        K_A: float = defaults.K_A, A0: float = defaults.A0,
                        exact: bool = True) -> Hexagon:
    """The regular hexagon whose Batchelor stress vanishes (supplement Sec. II.A).

    With A = (3 sqrt 3 / 2) R^2 and P = 6 R, the isotropic stress
    K_A (A - A0) + K_P P (P - P0) / (2 A) vanishes at the one positive root of

    .. math:: \\tfrac94 K_A R^3 + (6 K_P - \\tfrac{\\sqrt3}{2} K_A A_0) R - K_P P_0 = 0

    (the supplement's cubic, there with K_A = A0 = 1).  For K_P = 0.02, P0 = 1:
    R_h = 0.588782, A_h = 0.900659, P_h = 3.532690.  ``exact=False`` gives the
    incompressible limit K_P -> 0, the hexagon of area A0 (R = 0.6204 sqrt(A0)).
    """
    K_P, P0, K_A, A0 = _params(K_P, P0, K_A, A0)
    if not exact:
        return Hexagon.of_radius(np.sqrt(2.0 * A0 / (3.0 * np.sqrt(3.0))))
    roots = np.roots([2.25 * K_A, 0.0, 6.0 * K_P - 0.5 * np.sqrt(3.0) * K_A * A0, -K_P * P0])
    positive = roots[(np.abs(roots.imag) < 1e-12) & (roots.real > 0)].real
    if positive.size == 0:
        raise ParameterError(
            f"no regular hexagon is stress-free at K_P = {K_P:g}, P0 = {P0:g}, K_A = {K_A:g}, "
            f"A0 = {A0:g}: the perimeter tension beats the area pressure at every size; "
            "lower --kp or raise --p0")
    return Hexagon.of_radius(positive.max())


def beta_1(K_P: float = defaults.K_P, P0: float = defaults.P0, K_A: float = defaults.K_A,
           A0: float = defaults.A0, exact: bool = True) -> float:
    """Activity above which the regular hexagon elongates (K_A A0).

    ``exact=True``: the supplement's stability condition (Sec. II.A),
    beta_1 = 8 sqrt 3 K_P (1 - P0 / (6 R_h)) = K_P P_h (P_h - P0) / A_h with the
    stress-free hexagon of :func:`stress_free_hexagon`; 0.198681 for K_P = 0.02, P0 = 1.
    ``exact=False``: its incompressible limit, main text Eq. 7,
    beta_1 = K_P P0* (P0* - P0); 0.202680 for the same parameters.
    """
    h = stress_free_hexagon(K_P, P0, K_A, A0, exact=exact)
    return float(K_P * h.perimeter * (h.perimeter - P0) / h.area)


def effective_energy(q, beta: float, K_P: float = defaults.K_P, P0: float = defaults.P0,
                     K_A: float = defaults.K_A, A0: float = defaults.A0, exact: bool = True):
    """The mean-field potential of a cell's elongation q (main text Eq. 8; supplement
    Sec. II.B), K_A A0^2:

    .. math:: E_{\\rm eff}(q) = \\tfrac13 [\\beta_1 - \\beta] A_0 q^2
              + \\tfrac1{18} K_P P_0^* (2 P_0^* - P_0) q^4

    ``beta_1`` is :func:`beta_1` (``exact`` chooses which); the quartic coefficient is
    the paper's, from the expansion about P0*.  ``q`` may be an array.
    """
    beta = require_number("beta", beta)
    b1 = beta_1(K_P, P0, K_A, A0, exact=exact)
    ps = p0_star(A0)
    q = np.asarray(q, dtype=np.float64)
    return (b1 - beta) * A0 * q ** 2 / 3.0 + K_P * ps * (2.0 * ps - P0) * q ** 4 / 18.0


def q_min(beta: float, K_P: float = defaults.K_P, P0: float = defaults.P0,
          K_A: float = defaults.K_A, A0: float = defaults.A0, exact: bool = True) -> float:
    """The minimum of :func:`effective_energy` (main text, after Eq. 8; supplement
    Sec. II.B): 0 for beta <= beta_1, else

    .. math:: q_{\\min} = \\sqrt{3 (\\beta - \\beta_1) A_0 / [K_P P_0^* (2 P_0^* - P_0)]}.

    A pitchfork; it holds close to beta_1 only (it is 0.266 at beta = 0.21, where the
    true single-cell equilibrium has q = 0.215).
    """
    beta = require_number("beta", beta)
    b1 = beta_1(K_P, P0, K_A, A0, exact=exact)
    ps = p0_star(A0)
    if P0 >= 2.0 * ps:
        raise ParameterError(f"P0 = {P0!r}: the quartic term of E_eff needs P0 < 2 P0* = "
                             f"{2.0 * ps:.4f} to have a minimum")
    return float(np.sqrt(max(beta - b1, 0.0) * 3.0 * A0 / (K_P * ps * (2.0 * ps - P0))))


def G_aff(beta: float, K_P: float = defaults.K_P, P0: float = defaults.P0,
          K_A: float = defaults.K_A, A0: float = defaults.A0, exact: bool = True) -> float:
    """Affine shear modulus of an isotropic hexagonal tissue (main text Eq. 6), K_A A0:

    .. math:: G_{\\rm aff} = \\tfrac38 [K_P P (P - P_0) / A - \\beta]
              = \\tfrac38 (\\beta_1 - \\beta)

    with the hexagon's A and P (the stress-free hexagon for ``exact=True``; A = A0 and
    P = P0* as in the main text for ``exact=False``).  Negative above beta_1, where the
    isotropic state is unstable.
    """
    beta = require_number("beta", beta)
    return 0.375 * (beta_1(K_P, P0, K_A, A0, exact=exact) - beta)


def G_nonaffine(beta: float, K_P: float = defaults.K_P, P0: float = defaults.P0,
                K_A: float = defaults.K_A, A0: float = defaults.A0, exact: bool = True) -> float:
    """The measured (non-affine) modulus of the honeycomb, 2/3 G_aff (main text, after
    Eq. 6), K_A A0; with ``exact=True`` it is (beta_1 - beta)/4."""
    return 2.0 * G_aff(beta, K_P, P0, K_A, A0, exact=exact) / 3.0


# ------------------------------------------------------------------ the free single cell
@dataclass(frozen=True)
class CellEquilibrium:
    """An equilibrium of a free cell at one beta (:func:`single_cell_equilibrium`).

    A centrally symmetric equiangular hexagon (all angles 120 degrees): ``pairs`` holds
    the lengths (sqrt(A0)) of its three pairs of opposite edges, along 0, 60 and 120
    degrees.  ``q`` is its edge-tensor elongation, ``L_min`` its shortest edge,
    ``theta_M`` its smallest interior angle in degrees (120, or 60 once a pair has
    vanished) and ``n_edges`` its number of edges of nonzero length.
    """

    beta: float
    area: float
    perimeter: float
    pairs: tuple

    @property
    def q(self) -> float:
        """q = sqrt(1 - 8 sqrt3 A / P^2) (the same for every member of the family)."""
        return float(np.sqrt(max(1.0 - 8.0 * np.sqrt(3.0) * self.area / self.perimeter ** 2, 0.0)))

    @property
    def L_min(self) -> float:
        return float(min(self.pairs))

    @property
    def n_edges(self) -> int:
        return 2 * sum(1 for x in self.pairs if x > 0)

    @property
    def theta_M(self) -> float:
        return 120.0 if min(self.pairs) > 0 else 60.0

    def polygon(self) -> np.ndarray:
        """Counterclockwise vertices (6, 2) about the origin, the first edge along x."""
        angles = np.deg2rad(60.0 * np.arange(6))
        directions = np.stack([np.cos(angles), np.sin(angles)], axis=1)
        steps = np.array(self.pairs * 2)[:, None] * directions
        points = np.vstack([[0.0, 0.0], np.cumsum(steps, axis=0)[:-1]])
        return points - points.mean(axis=0)


def _elongated_branch(beta, K_P, P0, K_A, A0, phi=0.0) -> tuple[float, float, tuple]:
    """(A, P, pairs) on the elongated branch; a pair length < 0 past the collapse.

    The pairs x_k sum to P/2 and x y + y z + z x = 2 A / sqrt 3 (the area of the
    hexagon is (sqrt 3 / 2)(x y + y z + z x)): a circle about (P/6)(1, 1, 1) of radius
    rho = (2/3) sqrt(P^2/4 - 2 sqrt3 A), x_k = P/6 - rho cos(phi - 2 pi k / 3).
    """
    A = A0 - beta / (2.0 * K_A)
    P = 0.5 * (P0 + np.sqrt(P0 * P0 + 4.0 * beta * A / K_P))
    s = 0.5 * P
    rho = 2.0 * np.sqrt(max(s * s - 2.0 * np.sqrt(3.0) * A, 0.0)) / 3.0
    pairs = tuple(float(s / 3.0 - rho * np.cos(phi - 2.0 * np.pi * k / 3.0)) for k in range(3))
    return A, P, pairs


def single_cell_equilibrium(beta: float, K_P: float = defaults.K_P, P0: float = defaults.P0,
                            K_A: float = defaults.K_A, A0: float = defaults.A0,
                            phi: float = 0.0) -> CellEquilibrium:
    """An equilibrium of one free cell at activity beta (docs/theory.md; supplement
    Sec. II, corrected).

    Below :func:`beta_1` it is the stress-free regular hexagon.  Above it, the cell's
    Batchelor stress (supplement Sec. II.A) vanishes only if

    .. math:: A = A_0 - \\beta / (2 K_A), \\qquad K_P P (P - P_0) = \\beta A,

    and the vertex forces balance for every centrally symmetric equiangular hexagon of
    that A and P: a one-parameter family (the angle ``phi``), all members with the same
    q = sqrt(1 - 8 sqrt3 A / P^2): 0.215, 0.344, 0.424, 0.483 at beta = 0.21, 0.23, 0.25,
    0.27 for K_P = 0.02, P0 = 1.  ``phi = 0`` (default) is the mirror-symmetric member
    with two short edges and four equal long ones, whose short edges vanish first, at
    :func:`edge_collapse_beta` (0.2769), leaving the 60-degree calisson (q = 1/2); past
    it the cell is a parallelogram of :func:`collapsed_cell`.  A beta at which the chosen
    member has lost a pair of edges is refused here.
    """
    beta = require_number("beta", beta)
    phi = require_number("phi", phi)
    K_P, P0, K_A, A0 = _params(K_P, P0, K_A, A0)
    if beta <= beta_1(K_P, P0, K_A, A0):
        h = stress_free_hexagon(K_P, P0, K_A, A0)
        return CellEquilibrium(beta, h.area, h.perimeter, (h.perimeter / 6.0,) * 3)
    A, P, pairs = _elongated_branch(beta, K_P, P0, K_A, A0, phi)
    if min(pairs) < -1e-12:
        raise ParameterError(
            f"beta = {beta!r}: this free cell has lost its shortest edges (they vanish at "
            f"beta = {edge_collapse_beta(K_P, P0, K_A, A0):.6f} for phi = 0); its shape then "
            "is a parallelogram of collapsed_cell(beta) (docs/theory.md)")
    return CellEquilibrium(beta, A, P, tuple(max(x, 0.0) for x in pairs))


@dataclass(frozen=True)
class Parallelogram:
    """The free cell past the edge collapse (:func:`collapsed_cell`): a parallelogram of
    sides ``ratio`` z and z with ``ratio`` z + z = P/2 (sqrt(A0)) and acute angle
    ``theta_M`` (degrees); a rhombus for ``ratio = 1``."""

    beta: float
    area: float
    perimeter: float
    ratio: float
    theta_M: float

    @property
    def sides(self) -> tuple[float, float]:
        z = self.perimeter / (2.0 * (1.0 + self.ratio))
        return self.ratio * z, z

    @property
    def q(self) -> float:
        """Edge-tensor elongation; cos(theta_M) for the rhombus."""
        y, z = self.sides
        t = np.radians(self.theta_M)
        t1, t2 = np.array([1.0, 0.0]), np.array([np.cos(t), np.sin(t)])
        Q = 2.0 * (y * np.outer(t1, t1) + z * np.outer(t2, t2)) / self.perimeter - 0.5 * np.eye(2)
        return float(np.sqrt(2.0 * np.sum(Q * Q)))

    def polygon(self) -> np.ndarray:
        """Counterclockwise vertices (4, 2) about the origin, the side ``ratio`` z along x."""
        y, z = self.sides
        t = np.radians(self.theta_M)
        e = np.array([z * np.cos(t), z * np.sin(t)])
        points = np.array([[0.0, 0.0], [y, 0.0], [y + e[0], e[1]], e])
        return points - points.mean(axis=0)


def collapsed_cell(beta: float, K_P: float = defaults.K_P, P0: float = defaults.P0,
                   K_A: float = defaults.K_A, A0: float = defaults.A0,
                   ratio: float = 1.0) -> Parallelogram:
    """The free cell after two opposite edges have vanished (beta >= the edge collapse).

    The zero-stress conditions still fix A = A0 - beta/(2 K_A) and K_P P (P - P0) =
    beta A, and every parallelogram of that area and perimeter balances its vertex
    forces: sides y = ratio z and z with y + z = P/2 and sin(theta_M) = A / (y z).  So
    the shape is a one-parameter family again and depends on the path.  The rhombus
    (``ratio = 1``, default) has the smallest angle and the largest q: 60 degrees (the
    calisson) at the collapse, 53.8 at beta = 0.30 for K_P = 0.02, P0 = 1, where the
    paper reports theta_M of about 60 degrees (supplement Sec. II.C).
    """
    beta = require_number("beta", beta)
    ratio = require_number("ratio", ratio, minimum=1.0)
    K_P, P0, K_A, A0 = _params(K_P, P0, K_A, A0)
    collapse = edge_collapse_beta(K_P, P0, K_A, A0)
    if beta < collapse or beta >= 2.0 * K_A * A0:
        raise ParameterError(f"beta = {beta!r}; the free cell is a parallelogram only from the "
                             f"edge collapse at {collapse:.6f} up to 2 K_A A0 = {2 * K_A * A0:g}")
    A, P, _ = _elongated_branch(beta, K_P, P0, K_A, A0)
    z = P / (2.0 * (1.0 + ratio))
    sine = A / (ratio * z * z)
    if sine > 1.0:
        raise ParameterError(f"ratio = {ratio!r}: no parallelogram of area {A:.4f} and perimeter "
                             f"{P:.4f} has sides this unequal at beta = {beta!r}")
    return Parallelogram(beta, A, P, ratio, float(np.degrees(np.arcsin(sine))))


def edge_collapse_beta(K_P: float = defaults.K_P, P0: float = defaults.P0,
                       K_A: float = defaults.K_A, A0: float = defaults.A0) -> float:
    """The activity at which the free cell's two short edges vanish (K_A A0): the root
    of P^2 = 32 A / sqrt 3 (q = 1/2) on the branch of :func:`single_cell_equilibrium`;
    0.2769 for K_P = 0.02, P0 = 1 (the paper's beta_2^(1) of about 0.27)."""
    from scipy.optimize import brentq  # here, so that `import vertexflow` stays fast

    K_P, P0, K_A, A0 = _params(K_P, P0, K_A, A0)
    lo, hi = beta_1(K_P, P0, K_A, A0), 2.0 * K_A * A0  # A > 0 needs beta < 2 K_A A0
    if not 0.0 < lo < hi:
        raise ParameterError(
            f"P0 = {P0!r}: the regular cell is not a stable solid here (beta_1 = {lo:.4g}), so it "
            f"has no edge collapse; the single-cell theory needs 0 <= P0 < P0* = {p0_star(A0):.4f}")
    short = lambda b: min(_elongated_branch(b, K_P, P0, K_A, A0)[2])  # noqa: E731
    with np.errstate(invalid="ignore", over="ignore"):  # an overflow is reported below
        end, start = short(hi * (1 - 1e-9)), short(lo)
    if not (np.isfinite(end) and np.isfinite(start)):
        raise ParameterError(f"K_P = {K_P!r}, P0 = {P0!r}, K_A = {K_A!r}, A0 = {A0!r}: the "
                             "free cell's equilibrium overflows in floating point; use "
                             "parameters of order 1 (lengths in sqrt(A0), stresses in K_A A0)")
    if end > 0:
        raise ParameterError(f"K_P = {K_P!r}, P0 = {P0!r}: the short edges never vanish "
                             "before the cell's area does")
    return float(brentq(short, lo, hi * (1 - 1e-9), xtol=1e-12))


def table(K_P: float = defaults.K_P, P0: float = defaults.P0, K_A: float = defaults.K_A,
          A0: float = defaults.A0, betas=(0.21, 0.23, 0.25, 0.27)) -> dict:
    """Every number of this module for one parameter set, as a dict of plain floats
    (what ``vertexflow theory`` prints): the stress-free hexagon, beta_1 (exact and
    incompressible), G_aff and 2/3 G_aff at beta = 0, the edge collapse, and q_min and
    the free cell (phi = 0 below the collapse, the rhombus past it) at each of ``betas``."""
    K_P, P0, K_A, A0 = _params(K_P, P0, K_A, A0)
    h = stress_free_hexagon(K_P, P0, K_A, A0)
    kw = dict(K_P=K_P, P0=P0, K_A=K_A, A0=A0)
    collapse = edge_collapse_beta(**kw)
    rows = []
    for b in betas:
        b = require_number("beta", b)
        eq = (single_cell_equilibrium(b, **kw) if b <= collapse
              else collapsed_cell(b, **kw) if b < 2.0 * K_A * A0 else None)
        rows.append({"beta": b, "q_min": q_min(b, **kw),
                     "q_min_incompressible": q_min(b, exact=False, **kw),
                     "q_equilibrium": None if eq is None else eq.q,
                     "short_edge": None if eq is None else getattr(eq, "L_min", 0.0),
                     "theta_M": None if eq is None else eq.theta_M})
    return {
        "params": kw, "P0_star": p0_star(A0), "R_h": h.R, "A_h": h.area, "P_h": h.perimeter,
        "beta_1": beta_1(**kw), "beta_1_incompressible": beta_1(exact=False, **kw),
        "G_aff_0": G_aff(0.0, **kw), "G_nonaffine_0": G_nonaffine(0.0, **kw),
        "G_aff_0_incompressible": G_aff(0.0, exact=False, **kw),
        "edge_collapse_beta": collapse, "betas": rows,
    }
