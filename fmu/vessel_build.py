"""Build ``Vessel.fmu`` (``crane-sim build-fmu --model vessel``) and the crane-on-vessel system:
``crane_on_vessel.ssp`` (SSP 1.0) and an OSP system structure for libcosim.

The vessel FMU is built as the crane's (fmu/build.py, whose functions this reuses): pythonfmu writes
the model description, the slave module ``vessel_<hash>.py`` and the bundled core and FMI layer
(``crane_core_<hash>``, ``build.bundle_core``: the vessel's bridge is the crane's, ``bridge.py``) go
into the resources, and our linux64 library (fmu/native/fmi2_python.c, with ``integers=True``: the
vessel has Integer parameters) replaces pythonfmu's. The vessel needs no numba kernel: nothing is
compiled at build time.

The system: ``SystemStructure.ssd`` (and ``OspSystemStructure.xml``) connect every one of the
vessel's foot-motion outputs to the crane's base input of the same name and the crane's
base_force_local_* / base_torque_local_* outputs to the vessel's inputs of the same name; the crane
has base_motion = "input", the load hanging, and the vessel's ballast is the crane's static base
wrench for those parameters (computed with the core, crane_model.build_simulator). The example
(examples/ssp) ships these two text files, the .ssp is built by ``crane-sim build-fmu --model vessel
--ssp``: it holds the two FMUs, built artefacts (a few MB, tied to this Python and platform) that
do not belong in the repository.
"""

from __future__ import annotations

import hashlib
import zipfile
from collections.abc import Callable
from pathlib import Path
from xml.sax.saxutils import quoteattr

import crane_model
from crane_model.api.files import written_whole
from crane_model.sea import vessel_motion as vm
from crane_model.signals import BY_NAME

from . import build, vessel
from .build_cache import build_key, cached

FMU_NAME = f"{vessel.MODEL_NAME}.fmu"
SCRIPT = Path(vessel.__file__)
SSP_NAME = "crane_on_vessel.ssp"
EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "ssp"
# the crane of the example: the paper's 10 t load hanging 30 m below the boom head, the boom at 30 deg
CRANE_PARAMETERS = {"base_motion": "input", "load_start": "hanging", "load_mass": 10000.0,
                    "hanging_rope_length": 30.0, "initial_boom_angle": 0.5236, "initial_slew_angle": 0.0}
VESSEL_PARAMETERS = {"vessel": "crane_vessel", "hs": 2.0, "tp": 9.0, "heading": 2.0944, "seed": 1}
STEP = 0.01  # s, the communication step (the crane's RK4 step is 1 ms)
STOP = 60.0


def vessel_hash() -> str:
    digest = hashlib.sha256(build.build_hash().encode())
    digest.update(SCRIPT.read_bytes())
    return digest.hexdigest()[:12]


def build_vessel_fmu(out_dir: str | Path = ".", *, use_cache: bool = True,
                     log: Callable[[str], None] | None = None) -> Path:
    """Write ``Vessel.fmu`` into ``out_dir``; returns its path (from the build cache, as
    :func:`fmu.build.build_fmu`)."""
    return cached("vessel", build_key("vessel"), FMU_NAME, Path(out_dir), _build_vessel_fmu, log, use_cache)


def _build_vessel_fmu(out_dir: Path) -> Path:
    return build.build_with_bundle(out_dir, SCRIPT, "vessel", vessel_hash(), FMU_NAME, integers=True)


# --------------------------------------------------------------------------- the system


def ballast(crane_parameters: dict | None = None) -> dict[str, float]:
    """The vessel's ballast parameters: the crane's static base wrench (vessel axes, at the foot) for
    ``crane_parameters`` (default CRANE_PARAMETERS), from the core's static state."""
    sim = crane_model.build_simulator(crane_parameters or CRANE_PARAMETERS)
    wrench = vm.crane_wrench(sim.outputs())
    # to 0.1 N and 0.1 N m: the example's files stay the same where the static solve's last bits differ
    return {name: round(float(w), 1) + 0.0 for name, w in zip(vessel.BALLAST, wrench, strict=True)}


def _connections() -> list[tuple[str, str, str, str]]:
    """(start element, start connector, end element, end connector), name to name both ways."""
    return ([("vessel", name, "crane", name) for name in vm.OUTPUT_NAMES]
            + [("crane", name, "vessel", name) for name in vm.WRENCH_INPUTS])


def _values(crane_parameters: dict, vessel_parameters: dict) -> dict[str, dict[str, object]]:
    return {"crane": dict(crane_parameters), "vessel": {**vessel_parameters, **ballast(crane_parameters)}}


def _typed_value(value: object, prefix: str = "") -> str:
    """A value element of SSP's ssv (``prefix`` "ssv:") or of the OSP format (no prefix)."""
    if isinstance(value, str):
        return f"<{prefix}String value={quoteattr(value)}/>"
    if isinstance(value, int) and not isinstance(value, bool):
        return f'<{prefix}Integer value="{value}"/>'
    return f'<{prefix}Real value="{float(value)!r}"/>'


def system_structure_ssd(crane_parameters: dict | None = None, vessel_parameters: dict | None = None,
                         step: float = STEP, stop: float = STOP) -> str:
    """SSP 1.0 SystemStructure.ssd: the two FMUs (resources/OffshoreCrane.fmu, resources/Vessel.fmu),
    their parameter values and the connections both ways."""
    values = _values(crane_parameters or CRANE_PARAMETERS, vessel_parameters or VESSEL_PARAMETERS)
    kinds = _kinds()
    lines = ['<?xml version="1.0" encoding="UTF-8"?>',
             '<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"',
             '    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"',
             '    xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues"',
             '    xmlns:osp="http://opensimulationplatform.com/SSP/OSPAnnotations"',
             '    version="1.0" name="crane_on_vessel"',
             '    generationTool="offshore-crane-sim (crane-sim build-fmu --model vessel --ssp)">',
             '  <ssd:System name="crane_on_vessel"',
             '      description="The offshore crane on its vessel, coupled two-way: foot motion to the crane, '
             'base wrench to the vessel">',
             '    <ssd:Elements>']
    for element, source in (("crane", "resources/OffshoreCrane.fmu"), ("vessel", "resources/Vessel.fmu")):
        lines.append(f'      <ssd:Component name="{element}" type="application/x-fmu-sharedlibrary" source="{source}">')
        lines.append('        <ssd:Connectors>')
        for name, (kind, causality) in kinds[element].items():
            lines.append(f'          <ssd:Connector name="{name}" kind="{causality}"><ssc:{kind}/></ssd:Connector>')
        lines.append('        </ssd:Connectors>')
        lines.append('        <ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>')
        lines.append('          <ssv:ParameterSet version="1.0" name="start"><ssv:Parameters>')
        for name, value in values[element].items():
            lines.append(f'            <ssv:Parameter name="{name}">{_typed_value(value, "ssv:")}</ssv:Parameter>')
        lines.append('          </ssv:Parameters></ssv:ParameterSet>')
        lines.append('        </ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>')
        lines.append('      </ssd:Component>')
    lines.append('    </ssd:Elements>')
    lines.append('    <ssd:Connections>')
    for a, ca, b, cb in _connections():
        lines.append(f'      <ssd:Connection startElement="{a}" startConnector="{ca}" endElement="{b}" '
                     f'endConnector="{cb}"/>')
    # libcosim's SSP loader (src/cosim/ssp/ssp_parser.cpp) takes its algorithm from this annotation
    lines += ['    </ssd:Connections>', '  </ssd:System>',
              f'  <ssd:DefaultExperiment startTime="0.0" stopTime="{float(stop)!r}">',
              '    <ssd:Annotations><ssc:Annotation type="com.opensimulationplatform">',
              f'      <osp:Algorithm><osp:FixedStepAlgorithm baseStepSize="{float(step)!r}"/></osp:Algorithm>',
              '    </ssc:Annotation></ssd:Annotations>',
              '  </ssd:DefaultExperiment>',
              '</ssd:SystemStructureDescription>']
    return "\n".join(lines) + "\n"


def _kinds() -> dict[str, dict[str, tuple[str, str]]]:
    """The connectors of each element: name -> (SSP type, kind), connected variables and parameters."""
    ssp_type = {"real": "Real", "string": "String", "bool": "Boolean"}
    crane = {name: (ssp_type[BY_NAME[name].kind], "parameter") for name in CRANE_PARAMETERS}
    crane.update({name: ("Real", "input") for name in vm.OUTPUT_NAMES})
    crane.update({name: ("Real", "output") for name in vm.WRENCH_INPUTS})
    ves = {name: ("String" if name == "vessel" else "Integer" if name in vessel.INTEGERS else "Real", "parameter")
           for name in (*VESSEL_PARAMETERS, *vessel.BALLAST)}
    ves.update({name: ("Real", "output") for name in vm.OUTPUT_NAMES})
    ves.update({name: ("Real", "input") for name in vm.WRENCH_INPUTS})
    return {"crane": crane, "vessel": ves}


def osp_system_structure(crane_parameters: dict | None = None, vessel_parameters: dict | None = None,
                         step: float = STEP, crane_fmu: str = "OffshoreCrane.fmu",
                         vessel_fmu: str = "Vessel.fmu") -> str:
    """OspSystemStructure.xml for libcosim: the same system as the SSD, the FMUs beside it."""
    values = _values(crane_parameters or CRANE_PARAMETERS, vessel_parameters or VESSEL_PARAMETERS)
    lines = ['<?xml version="1.0" encoding="utf-8"?>',
             '<!-- the crane on its vessel, coupled two-way: written by fmu/vessel_build.py -->',
             '<OspSystemStructure xmlns="http://opensimulationplatform.com/MSMI/OSPSystemStructure" version="0.1">',
             '  <StartTime>0.0</StartTime>', f'  <BaseStepSize>{float(step)!r}</BaseStepSize>',
             '  <Algorithm>fixedStep</Algorithm>', '  <Simulators>']
    for element, source in (("crane", crane_fmu), ("vessel", vessel_fmu)):
        lines.append(f'    <Simulator name="{element}" source="{source}" stepSize="{float(step)!r}">')
        lines.append('      <InitialValues>')
        for name, value in values[element].items():
            lines.append(f'        <InitialValue variable="{name}">{_typed_value(value)}</InitialValue>')
        lines += ['      </InitialValues>', '    </Simulator>']
    lines += ['  </Simulators>', '  <Connections>']
    for a, ca, b, cb in _connections():
        lines.append(f'    <VariableConnection><Variable simulator="{a}" name="{ca}"/>'
                     f'<Variable simulator="{b}" name="{cb}"/></VariableConnection>')
    lines += ['  </Connections>', '</OspSystemStructure>']
    return "\n".join(lines) + "\n"


def build_system(out_dir: str | Path = ".", *, use_cache: bool = True,
                 log: Callable[[str], None] | None = None) -> Path:
    """Build both FMUs into ``out_dir`` and write ``crane_on_vessel.ssp`` (SystemStructure.ssd and the
    FMUs under resources/) and ``OspSystemStructure.xml`` beside them; returns the .ssp's path."""
    out_dir = Path(out_dir)
    crane_fmu = build.build_fmu(out_dir, use_cache=use_cache, log=log)
    vessel_fmu = build_vessel_fmu(out_dir, use_cache=use_cache, log=log)
    ssd = system_structure_ssd()
    (out_dir / "OspSystemStructure.xml").write_text(osp_system_structure(), encoding="utf-8")
    target = out_dir / SSP_NAME
    with written_whole(target) as partial, zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("SystemStructure.ssd", ssd)
        z.write(crane_fmu, f"resources/{crane_fmu.name}")
        z.write(vessel_fmu, f"resources/{vessel_fmu.name}")
    return target


def write_example(folder: str | Path = EXAMPLE) -> list[Path]:
    """Write the example's SystemStructure.ssd and OspSystemStructure.xml (examples/ssp)."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for name, text in (("SystemStructure.ssd", system_structure_ssd()), ("OspSystemStructure.xml",
                                                                          osp_system_structure())):
        (folder / name).write_text(text, encoding="utf-8")
        written.append(folder / name)
    return written


if __name__ == "__main__":  # python -m fmu.vessel_build: rewrite examples/ssp's two system files
    for path in write_example():
        print(f"wrote {path}")
