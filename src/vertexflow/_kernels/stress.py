"""Stress kernel: the Batchelor cell stress and the area-weighted tissue stress
(docs/model.md, "Stress")."""

from __future__ import annotations


from . import kernel

from .forces import A0, BETA, K_A, K_P, P0


@kernel
def cell_stress_kernel(area, perimeter, q_edge, q_active, params, out):
    """Fill ``out`` (C, 3) with (xx, xy, yy) of the Batchelor cell stress; return the
    area-weighted tissue stress as a tuple (xx, xy, yy)."""
    txx = 0.0
    txy = 0.0
    tyy = 0.0
    total = 0.0
    for c in range(area.shape[0]):
        a = area[c]
        p = perimeter[c]
        line = params[K_P] * p * (p - params[P0]) / a
        iso = params[K_A] * (a - params[A0]) + 0.5 * line
        dev_xx = line * q_edge[c, 0] - params[BETA] * q_active[c, 0]
        dev_xy = line * q_edge[c, 1] - params[BETA] * q_active[c, 1]
        out[c, 0] = iso + dev_xx
        out[c, 1] = dev_xy
        out[c, 2] = iso - dev_xx
        txx += a * out[c, 0]
        txy += a * out[c, 1]
        tyy += a * out[c, 2]
        total += a
    return txx / total, txy / total, tyy / total
