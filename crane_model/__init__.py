"""offshore-crane-sim core: the MRFEM offshore pedestal crane model.

Public API (docs/interfaces.md)::

    import crane_model as cm
    spec = cm.load_spec()
    model = cm.compile_model(spec, "K3W3J3")
    sim = cm.Simulator(model, load_mass=10000, load_start="deck")
    out = sim.advance(t_end=0.01, hoist_speed_cmd=0.7)
"""

from ._version import __version__
from .api.build import build_simulator
from .api.compile import compile_model, with_sea
from .api.discretization import Discretization, parse_discretization
from .api.equivalent_pedestal import PAPER_TABLE1, equivalent_law, equivalent_pedestal
from .api.modal import Mode, natural_modes, structural_modes
from .api.model import CraneModel
from .api.scenarios import SCENARIOS, run_scenario
from .api.simulate import RolloutResult, SimState, Simulator, rollout
from .api.spec import CraneSpec, load_spec
from .errors import CraneError, InputError, SpecError, StaticsError, StepError
from .kernels.jit import cache_files
from .signals import INPUTS, OUTPUTS, PARAMETERS

__all__ = [
    "PAPER_TABLE1", "SCENARIOS", "INPUTS", "OUTPUTS", "PARAMETERS",
    "CraneError", "CraneModel", "CraneSpec", "Discretization", "InputError", "Mode", "RolloutResult", "SimState",
    "Simulator",
    "SpecError", "StaticsError", "StepError",
    "build_simulator", "cache_files", "compile_model", "equivalent_law", "equivalent_pedestal", "load_spec",
    "natural_modes", "parse_discretization",
    "rollout", "run_scenario", "structural_modes", "with_sea", "__version__",
]

