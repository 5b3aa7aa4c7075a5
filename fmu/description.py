"""The FMI 3.0 model description of the crane, one for both FMI 3.0 FMUs (the Python one and the native
one), from the same signal table as the FMI 2.0 one.

The variables are the FMI 2.0 FMU's, with the same value references (pythonfmu's, so the same
Python slave answers both, and the native FMU's C layer indexes them the same), names, causalities,
variabilities, units, display units, ranges, start values and descriptions, in FMI 3.0's form
(``Float64``, ``Boolean``, ``String`` with a ``Start`` element); FMI 3.0 adds the independent variable
``time``, after every other.  The model structure declares the outputs' direct dependencies
(``Signal.depends_on``) by value reference, and every output as an initial unknown depending on all
knowns, as in FMI 2.0.  No date: a build of the same sources writes the same file.
"""

from __future__ import annotations

import math
from xml.etree.ElementTree import Element, SubElement, indent, tostring

from pythonfmu import Fmi2Causality

from crane_model.signals import INPUTS, OUTPUTS, PARAMETERS

from .offshore_crane import MODEL_NAME, OffshoreCrane
from .units import DISPLAY_UNITS, fmi_number, unit_definitions

TYPE_OF = {"real": "Float64", "bool": "Boolean", "string": "String"}


def _start(sig) -> str:
    if sig.kind == "bool":
        return "true" if sig.default else "false"
    return sig.default if sig.kind == "string" else fmi_number(sig.default)


GENERATION_TOOL = "offshore-crane-sim fmu/description.py"


def fmi3_description(token: str, *, generation_tool: str = GENERATION_TOOL) -> str:
    """``modelDescription.xml`` (UTF-8 XML text) of an FMI 3.0 FMU whose instantiation token is ``token``."""
    slave = OffshoreCrane(instance_name="describe", resources=None, visible=False)
    signal_of = {sig.name: sig for sig in (*PARAMETERS, *INPUTS, *OUTPUTS)}
    root = Element("fmiModelDescription", {
        "fmiVersion": "3.0", "modelName": MODEL_NAME, "instantiationToken": token,
        "description": OffshoreCrane.description, "author": OffshoreCrane.author, "version": OffshoreCrane.version,
        "license": OffshoreCrane.license, "generationTool": generation_tool,
        "variableNamingConvention": "structured"})
    SubElement(root, "CoSimulation", {
        "modelIdentifier": MODEL_NAME, "canHandleVariableCommunicationStepSize": "true",
        "canGetAndSetFMUState": "true", "canSerializeFMUState": "true", "hasEventMode": "false",
        "canBeInstantiatedOnlyOncePerProcess": "false", "providesIntermediateUpdate": "false",
        "canReturnEarlyAfterIntermediateUpdate": "false", "needsExecutionTool": "false"})
    root.append(unit_definitions(signal_of.values()))
    categories = SubElement(root, "LogCategories")
    for category, description in slave.log_categories.items():
        SubElement(categories, "Category", name=category, description=description)
    ex = OffshoreCrane.default_experiment  # class attributes: pythonfmu sets the instance's to None
    SubElement(root, "DefaultExperiment", startTime=fmi_number(ex.start_time), stopTime=fmi_number(ex.stop_time),
               stepSize=fmi_number(ex.step_size))
    variables = SubElement(root, "ModelVariables")
    time_vr = len(slave.vars)
    SubElement(variables, "Float64", name="time", valueReference=str(time_vr), causality="independent",
               variability="continuous", description="simulation time", unit="s")
    vr_of = {}
    for vr, var in slave.vars.items():
        sig = signal_of[var.name]
        vr_of[var.name] = vr
        attrib = {"name": var.name, "valueReference": str(vr), "description": sig.description,
                  "causality": var.causality.name, "variability": var.variability.name}
        if var.causality == Fmi2Causality.parameter:
            attrib["initial"] = "exact"
        if sig.kind == "real":
            if sig.unit:
                attrib["unit"] = sig.unit
                if sig.unit in DISPLAY_UNITS:
                    attrib["displayUnit"] = DISPLAY_UNITS[sig.unit][0]
            if math.isfinite(sig.minimum):
                attrib["min"] = fmi_number(sig.minimum)
            if math.isfinite(sig.maximum):
                attrib["max"] = fmi_number(sig.maximum)
        has_start = var.causality != Fmi2Causality.output
        if has_start and sig.kind != "string":
            attrib["start"] = _start(sig)
        element = SubElement(variables, TYPE_OF[sig.kind], attrib)
        if has_start and sig.kind == "string":
            SubElement(element, "Start", value=_start(sig))
    structure = SubElement(root, "ModelStructure")
    outputs = list(OUTPUTS)
    for sig in outputs:  # the inputs each output depends on directly
        SubElement(structure, "Output", valueReference=str(vr_of[sig.name]),
                   dependencies=" ".join(str(vr) for vr in sorted(vr_of[n] for n in sig.depends_on)))
    for sig in outputs:  # calculated at initialization from every parameter and input: no dependencies
        SubElement(structure, "InitialUnknown", valueReference=str(vr_of[sig.name]))
    indent(root)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + tostring(root, encoding="unicode") + "\n"
