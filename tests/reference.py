"""Slow plain-NumPy reference implementations for the tests.

Nothing here calls the numba kernels of vertexflow.  Every cell is taken as an unwrapped
polygon from :func:`cell_polygon`, which walks the cell and applies a minimum image of its
own (:func:`displacement`, plain NumPy, independent of the kernels' ``min_image``), and
the geometry, shape tensors, energy, forces and stresses are computed from their
definitions in docs/model.md, polygon by polygon, with
Python loops where that keeps the formula readable.  Where a different algorithm than the
kernel's is available (fan triangulation for the area moments, per-edge sums for the edge
tensor) it is used on purpose, so that the tests compare two independent computations.

Conventions (docs/model.md): vertices counterclockwise, stress positive in tension, Q stored as
full symmetric traceless 2x2 tensors.
"""

from __future__ import annotations

import numpy as np

import vertexflow as vf

I2 = np.eye(2)
#: Circumradius of the regular hexagon of unit area, R = sqrt(2 / (3 sqrt 3)).
R_UNIT_HEX = float(np.sqrt(2.0 / (3.0 * np.sqrt(3.0))))


# --------------------------------------------------------------------------- polygons
def displacement(box, a, b) -> np.ndarray:
    """Minimum-image vectors ``b - a`` in ``box`` (Lees-Edwards: the y image first, shifting
    x by strain * Ly, then the x image), by rounding instead of the kernels' loops."""
    d = np.asarray(b, dtype=np.float64) - np.asarray(a, dtype=np.float64)
    if not box.periodic:
        return d
    d = d.copy()
    ny = np.floor(d[..., 1] / box.Ly + 0.5)
    d[..., 1] -= ny * box.Ly
    d[..., 0] -= ny * box.strain * box.Ly
    d[..., 0] -= np.floor(d[..., 0] / box.Lx + 0.5) * box.Lx
    return d


def cell_polygon(tissue, cell: int) -> np.ndarray:
    """The unwrapped vertex positions (k, 2) of ``cell``, its first vertex in the box."""
    pts = tissue.positions[tissue.cell_vertices(cell)]
    steps = displacement(tissue.box, pts, np.roll(pts, -1, axis=0))[:-1]
    return np.vstack([pts[:1], pts[:1] + np.cumsum(steps, axis=0)])


def cross2(a, b):
    """z component of a x b for 2-vectors (or stacks of them)."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def polygon_area(poly) -> float:
    """Signed shoelace area, positive for counterclockwise vertices."""
    poly = np.asarray(poly, dtype=float)
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def polygon_perimeter(poly) -> float:
    poly = np.asarray(poly, dtype=float)
    return float(np.sum(np.linalg.norm(np.roll(poly, -1, axis=0) - poly, axis=1)))


def polygon_edges(poly) -> np.ndarray:
    """Edge vectors r_{k+1} - r_k, (k, 2)."""
    poly = np.asarray(poly, dtype=float)
    return np.roll(poly, -1, axis=0) - poly


def edge_shape_tensor(poly) -> np.ndarray:
    """Q = (sum_k l_k t_k (x) t_k) / P - I/2, edge by edge."""
    s = np.zeros((2, 2))
    per = 0.0
    for e in polygon_edges(poly):
        length = float(np.hypot(*e))
        t = e / length
        s += length * np.outer(t, t)
        per += length
    return s / per - 0.5 * I2


def vertex_inertia_tensor(poly) -> np.ndarray:
    """Q = 1/2 [M / tr M - I/2], M = sum_i rho_i (x) rho_i about the vertex mean."""
    poly = np.asarray(poly, dtype=float)
    rho = poly - poly.mean(axis=0)
    m = sum(np.outer(r, r) for r in rho)
    return 0.5 * (m / np.trace(m) - 0.5 * I2)


def area_moments(poly):
    """(area, area centroid, second moment J = int (r - c)(r - c)^T d^2r) of a simple polygon.

    Computed by a signed fan triangulation from the vertex mean (independent of the kernel's
    Green's-theorem sums): a triangle (a, b, c) of signed area T has centroid (a+b+c)/3 and
    int r r^T = T/12 [s s^T + a a^T + b b^T + c c^T], s = a + b + c.  Signed triangles make
    this exact for non-convex polygons too.
    """
    poly = np.asarray(poly, dtype=float)
    apex = poly.mean(axis=0)
    pts = poly - apex  # work about the apex for accuracy
    area = 0.0
    first = np.zeros(2)
    second = np.zeros((2, 2))
    a = np.zeros(2)
    for b, c in zip(pts, np.roll(pts, -1, axis=0)):
        t = 0.5 * cross2(b - a, c - a)
        s = a + b + c
        area += t
        first += t * s / 3.0
        second += t / 12.0 * (np.outer(s, s) + np.outer(a, a) + np.outer(b, b) + np.outer(c, c))
    centroid = first / area
    j = second - area * np.outer(centroid, centroid)
    return area, centroid + apex, j


def area_inertia_tensor(poly) -> np.ndarray:
    """Q = 5/8 [I/2 - M / tr M], M = int (|r|^2 I - r (x) r) d^2r about the area centroid."""
    _, _, j = area_moments(poly)
    m = np.trace(j) * I2 - j
    return 0.625 * (0.5 * I2 - m / np.trace(m))


SHAPE_FUNCS = {
    "edge": edge_shape_tensor,
    "vertex_inertia": vertex_inertia_tensor,
    "area_inertia": area_inertia_tensor,
}


def shape_tensor(poly, name: str = "edge") -> np.ndarray:
    return SHAPE_FUNCS[name](poly)


def elongation(q) -> float:
    """q = sqrt(2 tr Q^2) of one 2x2 tensor."""
    q = np.asarray(q, dtype=float)
    return float(np.sqrt(2.0 * np.trace(q @ q)))


def dA_dr(poly) -> np.ndarray:
    """dA/dr_i = 1/2 (y+ - y-, x- - x+) for every vertex, (k, 2)."""
    poly = np.asarray(poly, dtype=float)
    nxt = np.roll(poly, -1, axis=0)
    prv = np.roll(poly, 1, axis=0)
    return 0.5 * np.stack([nxt[:, 1] - prv[:, 1], prv[:, 0] - nxt[:, 0]], axis=1)


def dP_dr(poly) -> np.ndarray:
    """dP/dr_i = t(i-1 -> i) - t(i -> i+1) for every vertex, (k, 2)."""
    poly = np.asarray(poly, dtype=float)
    e_out = np.roll(poly, -1, axis=0) - poly
    e_in = poly - np.roll(poly, 1, axis=0)
    t_out = e_out / np.linalg.norm(e_out, axis=1)[:, None]
    t_in = e_in / np.linalg.norm(e_in, axis=1)[:, None]
    return t_in - t_out


def rotation(theta: float) -> np.ndarray:
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s], [s, c]])


# --------------------------------------------------------------------------- tissues
def cells(tissue):
    """(vertex indices, unwrapped polygon) of every cell."""
    return [(tissue.cell_vertices(c), cell_polygon(tissue, c)) for c in range(tissue.n_cells)]


def areas(tissue) -> np.ndarray:
    return np.array([polygon_area(p) for _, p in cells(tissue)])


def perimeters(tissue) -> np.ndarray:
    return np.array([polygon_perimeter(p) for _, p in cells(tissue)])


def shape_tensors(tissue, name: str = "edge") -> np.ndarray:
    return np.array([shape_tensor(p, name) for _, p in cells(tissue)])


def vertex_means(tissue) -> np.ndarray:
    """Vertex mean of every unwrapped polygon (not wrapped into the box)."""
    return np.array([p.mean(axis=0) for _, p in cells(tissue)])


def energy(tissue, model) -> float:
    e = 0.0
    for _, poly in cells(tissue):
        a, p = polygon_area(poly), polygon_perimeter(poly)
        e += 0.5 * model.K_A * (a - model.A0) ** 2 + 0.5 * model.K_P * (p - model.P0) ** 2
    return e


def cell_forces(tissue, model, part: str = "total", q_override=None):
    """Per-cell vertex forces: a list of (vertex indices, polygon, F (k, 2)).

    ``part`` is "passive" (-dE/dr), "active" (beta Q . dA/dr) or "total".  The active part
    uses the reference shape tensor ``model.shape_tensor`` unless ``q_override`` (C, 2, 2)
    gives the tensors to use.
    """
    out = []
    for c, (verts, poly) in enumerate(cells(tissue)):
        a, p = polygon_area(poly), polygon_perimeter(poly)
        da, dp = dA_dr(poly), dP_dr(poly)
        f = np.zeros_like(poly)
        if part in ("passive", "total"):
            f -= model.K_A * (a - model.A0) * da + model.K_P * (p - model.P0) * dp
        if part in ("active", "total"):
            q = shape_tensor(poly, model.shape_tensor) if q_override is None else q_override[c]
            f += model.beta * da @ q.T  # row i: Q . dA/dr_i
        out.append((verts, poly, f))
    return out


def forces(tissue, model, part: str = "total") -> np.ndarray:
    """Vertex forces (V, 2), the per-cell forces summed onto the vertices."""
    total = np.zeros((tissue.n_verts, 2))
    for verts, _, f in cell_forces(tissue, model, part):
        np.add.at(total, verts, f)
    return total


def forces_of_cell_stress(tissue, sigma) -> np.ndarray:
    """F_i = -sum_J sigma_J . dA_J/dr_i for per-cell stresses sigma (C, 2, 2)."""
    total = np.zeros((tissue.n_verts, 2))
    for c, (verts, poly) in enumerate(cells(tissue)):
        np.add.at(total, verts, -dA_dr(poly) @ np.asarray(sigma[c]).T)
    return total


def batchelor(poly, f) -> np.ndarray:
    """-(1/A) sum_i F_i (x) r_i of one cell's own forces, r_i the unwrapped vertices."""
    poly = np.asarray(poly, dtype=float)
    return -sum(np.outer(fi, ri) for fi, ri in zip(f, poly)) / polygon_area(poly)


def net_force(f) -> np.ndarray:
    return np.asarray(f).sum(axis=0)


def net_torque(poly, f) -> float:
    return float(np.sum(cross2(poly, f)))


def finite_difference_forces(tissue, energy_fn, h: float = 1e-5) -> np.ndarray:
    """-dE/dr_i by central differences, moving one coordinate at a time (in place, restored)."""
    out = np.zeros((tissue.n_verts, 2))
    pos = tissue.positions
    for i in range(tissue.n_verts):
        for k in range(2):
            x0 = pos[i, k]
            pos[i, k] = x0 + h
            ep = energy_fn(tissue)
            pos[i, k] = x0 - h
            em = energy_fn(tissue)
            pos[i, k] = x0
            out[i, k] = -(ep - em) / (2.0 * h)
    return out


# --------------------------------------------------------------------------- test tissues
def free_polygon(poly) -> "vf.Tissue":
    """A single free cell with the given counterclockwise vertices."""
    poly = np.asarray(poly, dtype=float)
    return vf.from_arrays(poly, [list(range(len(poly)))])


def regular_hexagon(R: float = R_UNIT_HEX, lam1: float = 1.0, lam2: float = 1.0,
                    theta: float = 0.0) -> np.ndarray:
    """Regular hexagon of circumradius R with vertices at angles 0, 60, ..., 300 degrees
    (two edges parallel to x, the orientation of supplement Eq. Q_lambda), stretched by
    (lam1, lam2) along (x, y) and then rotated by ``theta``."""
    ang = np.deg2rad(60.0 * np.arange(6))
    pts = R * np.stack([np.cos(ang), np.sin(ang)], axis=1) * [lam1, lam2]
    return pts @ rotation(theta).T


def rectangle(a: float, b: float, centre=(0.0, 0.0)) -> np.ndarray:
    cx, cy = centre
    return np.array([[cx - a / 2, cy - b / 2], [cx + a / 2, cy - b / 2],
                     [cx + a / 2, cy + b / 2], [cx - a / 2, cy + b / 2]])


def with_positions(tissue, positions, box=None):
    """A copy of ``tissue`` with new positions (wrapped into ``box``) and optionally a new box."""
    out = tissue.copy()
    out.box = tissue.box if box is None else box
    pos = np.array(positions, dtype=float)
    if out.box.periodic:
        b = out.box
        ny = np.floor(pos[:, 1] / b.Ly)
        pos[:, 1] -= ny * b.Ly
        pos[:, 0] -= ny * b.strain * b.Ly
        pos[:, 0] -= np.floor(pos[:, 0] / b.Lx) * b.Lx
    out.positions = np.ascontiguousarray(pos)
    return out


def translated(tissue, shift):
    """The tissue moved rigidly by ``shift``, positions wrapped back into the box."""
    return with_positions(tissue, tissue.positions + np.asarray(shift, dtype=float))


def sheared(tissue, strain: float):
    """The periodic tissue under the affine simple shear x -> x + strain * y, in a
    Lees-Edwards box of that strain (topology unchanged)."""
    box = vf.Box.periodic_box(tissue.box.Lx, tissue.box.Ly, strain)
    pos = tissue.positions.copy()
    pos[:, 0] += strain * pos[:, 1]
    return with_positions(tissue, pos, box)


def crossing_cells(tissue) -> np.ndarray:
    """Indices of the cells whose unwrapped polygon leaves the primary box."""
    b = tissue.box
    out = []
    for c, (_, poly) in enumerate(cells(tissue)):
        if (poly[:, 0].min() < 0 or poly[:, 0].max() >= b.Lx
                or poly[:, 1].min() < 0 or poly[:, 1].max() >= b.Ly):
            out.append(c)
    return np.asarray(out, dtype=int)


def free_square_sheet(n: int = 2, noise: float = 0.05, seed: int = 0):
    """A free n x n sheet of unit squares with Gaussian vertex noise."""
    rng = np.random.default_rng(seed)
    xs, ys = np.meshgrid(np.arange(n + 1.0), np.arange(n + 1.0), indexing="xy")
    pos = np.stack([xs.ravel(), ys.ravel()], axis=1) + rng.normal(0, noise, ((n + 1) ** 2, 2))
    idx = lambda i, j: j * (n + 1) + i  # noqa: E731
    polys = [[idx(i, j), idx(i + 1, j), idx(i + 1, j + 1), idx(i, j + 1)]
             for j in range(n) for i in range(n)]
    return vf.from_arrays(pos, polys)


def with_short_edge(tissue, h, length):
    """The tissue with the edge of half-edge ``h`` shrunk about its midpoint to ``length``."""
    out = tissue.copy()
    s, t = out.he_src[h], out.he_tgt[h]
    d = out.box.displacement(out.positions[s], out.positions[t])
    mid = out.positions[s] + 0.5 * d
    u = d / np.hypot(*d)
    out.positions[s] = mid - 0.5 * length * u
    out.positions[t] = mid + 0.5 * length * u
    out.validate()
    return out


def scrambled(tissue, seed=0):
    """``tissue`` with half-edges and vertices in random order (cells keep their numbers)."""
    rng = np.random.default_rng(seed)
    new_h = rng.permutation(tissue.n_half_edges)
    new_v = rng.permutation(tissue.n_verts)
    old_h = np.argsort(new_h)
    old_v = np.argsort(new_v)
    t = tissue
    return vf.Tissue(t.positions[old_v], new_v[t.he_src[old_h]], new_v[t.he_tgt[old_h]],
                     t.he_cell[old_h], new_h[t.he_next[old_h]], new_h[t.he_prev[old_h]],
                     new_h[t.he_twin[old_h]], new_h[t.cell_he], box=t.box)
