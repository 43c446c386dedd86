"""tyre-modal solver: FE models of tyres, their modes about loaded states, and rotating models.

The physics only: numpy, scipy and scikit-fem. Data flows one way (docs/design.md):
preset -> :func:`build_model` -> :func:`solve_inflation` (static state) -> :func:`compute_modes`
(:class:`ModalBasis`) -> rotating model and responses.
"""

from .eigen.modes import ModalBasis, compute_modes, mac
from .fe.model import FEModel, build_model
from .interop.mesh_preset import MeshPreset  # registers the preset kind "mesh"
from .interop.plane_preset import PlaneMeshPreset  # registers the kind "plane-mesh"
from .presets import PresetError, RingPreset, TorusPreset, list_presets, load_preset
from .static.equilibrium import ConvergenceError, Equilibrium, solve_inflation

__all__ = [
    "ConvergenceError",
    "Equilibrium",
    "FEModel",
    "MeshPreset",
    "ModalBasis",
    "PlaneMeshPreset",
    "PresetError",
    "RingPreset",
    "TorusPreset",
    "build_model",
    "compute_modes",
    "list_presets",
    "load_preset",
    "mac",
    "solve_inflation",
]

__version__ = "0.1.0"
