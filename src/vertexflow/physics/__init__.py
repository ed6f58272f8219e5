"""The physics room: the active vertex model, its forces and stresses, and T1 transitions."""

from .forces import forces_from_cell_stress
from .model import VertexModel
from .stress import cell_stress, tissue_stress
from .t1 import T1_RULES, T1Records, apply_t1_rule, flippable_edges, t1_flip, t1_rule_code

__all__ = ["VertexModel", "forces_from_cell_stress", "cell_stress", "tissue_stress", "T1_RULES",
           "T1Records", "apply_t1_rule", "flippable_edges", "t1_flip", "t1_rule_code"]
