"""One builder: a ready :class:`Simulator` from a flat parameter mapping.

Every adapter (the FMU, the ROS node, replay, ``crane-sim run``, the log writer, the benchmarks)
builds its simulator here, from the parameter names of the signal table (``signals.PARAMETERS``).
The builder splits the mapping into the model's parameters (``discretization``, ``pedestal_model``,
``spec_file``: fixed by :func:`compile_model`) and the simulation's, resolves the built-in spec, and
caches compiled models by (spec content, discretization, pedestal model), so FMU instances, node resets
and replays share one model.
"""

from __future__ import annotations

import hashlib
import json
import threading
from collections import OrderedDict
from collections.abc import Mapping
from typing import Any

from ..errors import CraneError, InputError, SpecError
from ..signals import BY_NAME, PARAMETER_NAMES
from .compile import compile_model
from .discretization import parse_discretization
from .model import CraneModel
from .simulate import DEFAULTS, MODEL_PARAMETERS, Simulator
from .spec import CraneSpec, load_spec, spec_to_dict

__all__ = ["build_simulator", "model_for", "spec_digest", "spec_for", "split_parameters"]

MODEL_CACHE_SIZE = 32  # compiled models kept (a K9W9J9 model is some 100 kB)
_MODELS: OrderedDict[tuple[str, str, str], CraneModel] = OrderedDict()
_LOCK = threading.Lock()  # FMU instances may be built from several threads of one host


def spec_digest(spec: CraneSpec) -> str:
    """SHA-256 of the spec's canonical JSON form: two specs with equal values have equal digests."""
    text = json.dumps(spec_to_dict(spec), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


def split_parameters(params: Mapping[str, Any] | None) -> tuple[dict[str, Any], dict[str, Any]]:
    """``(model parameters, simulation parameters)`` of a flat mapping; a name not in the signal table
    is refused by name."""
    if params is None:
        params = {}
    if not isinstance(params, Mapping):
        raise InputError(f"`parameters`: not a mapping, got {type(params).__name__}; expected "
                         f"{{parameter name: value}}")
    clean: dict[str, Any] = {}
    for name, value in params.items():
        if name not in PARAMETER_NAMES:
            raise InputError(f"`{name}`: unknown parameter, got {value!r}; expected one of: "
                             f"{', '.join(PARAMETER_NAMES)}")
        clean[name] = value
    model = {name: clean.pop(name) for name in MODEL_PARAMETERS if name in clean}
    return model, clean


def spec_for(spec_file: Any) -> CraneSpec:
    """The spec a ``spec_file`` parameter names: empty (or None) = the built-in reference crane.

    A file that is no usable spec raises InputError naming `spec_file`, its value and the problems."""
    if spec_file is None:
        spec_file = ""
    if not isinstance(spec_file, str):
        raise InputError(f"`spec_file`: not a string, got {spec_file!r}; expected {BY_NAME['spec_file'].expected()}")
    try:
        return load_spec(spec_file or None)
    except SpecError as exc:  # its problems name the file, not the parameter that gave it
        raise InputError(f"`spec_file`: not a usable crane spec, got {spec_file!r}: "
                         f"{'; '.join(exc.problems)}") from exc
    except (CraneError, OSError) as exc:
        raise InputError(f"`spec_file`: not a usable crane spec, got {spec_file!r}: {exc}") from exc


def model_for(spec: CraneSpec, discretization: str = DEFAULTS["discretization"],
              pedestal_model: str = DEFAULTS["pedestal_model"]) -> CraneModel:
    """The compiled model of (spec, discretization, pedestal model), from the cache when built before."""
    if not isinstance(discretization, str):
        raise InputError(f"`discretization`: not a string, got {discretization!r}; expected "
                         f"{BY_NAME['discretization'].expected()}")
    if not isinstance(pedestal_model, str) or pedestal_model not in BY_NAME["pedestal_model"].choices:
        raise InputError(f"`pedestal_model`: not allowed, got {pedestal_model!r}; expected "
                         f"{BY_NAME['pedestal_model'].expected()}")
    key = (spec_digest(spec), parse_discretization(discretization).name, pedestal_model)
    with _LOCK:
        model = _MODELS.get(key)
        if model is not None:
            _MODELS.move_to_end(key)
            return model
    model = compile_model(spec, key[1], pedestal_model=pedestal_model)
    with _LOCK:
        _MODELS[key] = model
        while len(_MODELS) > MODEL_CACHE_SIZE:
            _MODELS.popitem(last=False)
    return model


def build_simulator(params: Mapping[str, Any] | None = None, *, spec: CraneSpec | None = None,
                    inputs: Mapping[str, float] | None = None, start_time: float = 0.0) -> Simulator:
    """A simulator at the static initial state that ``params`` describe (signal-table names).

    ``spec`` gives the crane directly (replay of a log that carries its spec); otherwise the
    ``spec_file`` parameter names it (empty: the reference crane).  ``inputs`` are held from the
    start; ``start_time`` is where the base and deck motions are evaluated for the statics."""
    model_params, sim_params = split_parameters(params)
    if spec is None:
        spec = spec_for(model_params.get("spec_file", ""))
    elif not isinstance(spec, CraneSpec):
        raise InputError(f"`spec`: not a CraneSpec, got {type(spec).__name__}; expected load_spec()'s result")
    model = model_for(spec, model_params.get("discretization", DEFAULTS["discretization"]),
                      model_params.get("pedestal_model", DEFAULTS["pedestal_model"]))
    return Simulator(model, inputs=dict(inputs) if inputs else None, start_time=start_time, **sim_params)
