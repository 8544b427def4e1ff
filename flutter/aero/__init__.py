"""Aerodynamic sources of GAF tables: Theodorsen's section theory and the flat-plate cascade (incompressible and compressible)."""

from .theodorsen import generalized_theodorsen, section_matrix, theodorsen
from .cascade import FlatPlateCascade, cascade_coefficients, reduce_phase_angle
from .compressible_cascade import (CascadeTable, CompressibleCascade, compressible_cascade_coefficients,
                                   cut_on_frequency, cut_on_modes, resonant_phase_angles)
from .strip import strip_complex_mode_table, strip_cut_on, strip_real_basis_table, strip_weights
from ._coefficient_store import CoefficientStore

__all__ = ["theodorsen", "generalized_theodorsen", "section_matrix"]
__all__ += ["FlatPlateCascade", "cascade_coefficients", "reduce_phase_angle"]
__all__ += ["CompressibleCascade", "CascadeTable", "compressible_cascade_coefficients", "cut_on_frequency",
            "cut_on_modes", "resonant_phase_angles"]
__all__ += ["strip_real_basis_table", "strip_complex_mode_table", "strip_weights", "strip_cut_on", "CoefficientStore"]
