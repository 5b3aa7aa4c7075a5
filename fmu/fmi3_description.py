"""The FMI 3.0 co-simulation model description of ``OffshoreCrane``, from the signal table.

The same variables as the FMI 2.0 description (``offshore_crane.OffshoreCrane.to_xml``): names,
value references (the signal table's order: parameters, inputs, outputs), causalities, units,
display units, ranges, starts and the outputs' direct dependencies; FMI 3.0 adds the independent
variable ``time`` (value reference after the others).  Reals are ``Float64``, the strings
``String`` with a ``Start`` element, ``load_on_deck`` a ``Boolean``.
"""

from __future__ import annotations

import math
from xml.dom import minidom
from xml.etree.ElementTree import Element, SubElement, tostring

from crane_model import __version__
from crane_model.signals import INPUTS, OUTPUTS, PARAMETERS

from . import offshore_crane as oc

LOG_CATEGORIES = ("logStatusWarning", "logStatusDiscard", "logStatusError", "logStatusFatal", "logAll")


def _number(value: float) -> str:
    return repr(float(value))


def model_description_fmi3(instantiation_token: str, *, generation_tool: str, serializable: bool = True) -> str:
    """The FMI 3.0 model description (UTF-8 XML text)."""
    root = Element("fmiModelDescription", {
        "fmiVersion": "3.0", "modelName": oc.MODEL_NAME, "instantiationToken": instantiation_token,
        "description": oc.OffshoreCrane.description, "author": oc.OffshoreCrane.author,
        "license": oc.OffshoreCrane.license, "version": __version__, "generationTool": generation_tool,
        "variableNamingConvention": "structured"})
    flag = "true" if serializable else "false"
    SubElement(root, "CoSimulation", {
        "modelIdentifier": oc.MODEL_NAME, "canHandleVariableCommunicationStepSize": "true",
        "canGetAndSetFMUState": flag, "canSerializeFMUState": flag, "canBeInstantiatedOnlyOncePerProcess": "false",
        "hasEventMode": "false", "providesIntermediateUpdate": "false",
        "canReturnEarlyAfterIntermediateUpdate": "false", "needsExecutionTool": "false"})
    signals = (*PARAMETERS, *INPUTS, *OUTPUTS)
    units = sorted({s.unit for s in signals if s.unit and s.kind == "real"})
    unit_defs = SubElement(root, "UnitDefinitions")
    for unit in units:
        u = SubElement(unit_defs, "Unit", name=unit)
        SubElement(u, "BaseUnit", {k: str(v) for k, v in oc.BASE_UNITS[unit].items()})
        if unit in oc.DISPLAY_UNITS:
            name, factor = oc.DISPLAY_UNITS[unit]
            SubElement(u, "DisplayUnit", name=name, factor=_number(factor))
    categories = SubElement(root, "LogCategories")
    for name in LOG_CATEGORIES:
        SubElement(categories, "Category", name=name)
    SubElement(root, "DefaultExperiment", startTime="0.0", stopTime=_number(oc.STOP_TIME),
               stepSize=_number(oc.COMMUNICATION_STEP))
    variables = SubElement(root, "ModelVariables")
    vr_of = {}
    for vr, sig in enumerate(signals):
        vr_of[sig.name] = vr
        causality = "parameter" if sig in PARAMETERS else "input" if sig in INPUTS else "output"
        attrs = {"name": sig.name, "valueReference": str(vr), "causality": causality, "description": sig.description}
        if causality == "parameter":
            attrs["variability"] = "fixed"
        elif sig.kind == "bool":
            attrs["variability"] = "discrete"
        else:
            attrs["variability"] = "continuous"
        if sig.kind == "real":
            if causality != "output":
                attrs["start"] = _number(sig.default)
            if sig.unit:
                attrs["unit"] = sig.unit
                if sig.unit in oc.DISPLAY_UNITS:
                    attrs["displayUnit"] = oc.DISPLAY_UNITS[sig.unit][0]
            if math.isfinite(sig.minimum):
                attrs["min"] = _number(sig.minimum)
            if math.isfinite(sig.maximum):
                attrs["max"] = _number(sig.maximum)
            SubElement(variables, "Float64", attrs)
        elif sig.kind == "bool":
            SubElement(variables, "Boolean", attrs)
        else:
            element = SubElement(variables, "String", attrs)
            SubElement(element, "Start", value=str(sig.default))
    time_vr = len(signals)
    variables.insert(0, Element("Float64", {"name": "time", "valueReference": str(time_vr),
                                            "causality": "independent", "variability": "continuous",
                                            "description": "simulation time", "unit": "s"}))
    structure = SubElement(root, "ModelStructure")
    for sig in OUTPUTS:
        SubElement(structure, "Output", valueReference=str(vr_of[sig.name]),
                   dependencies=" ".join(str(vr_of[n]) for n in sorted(sig.depends_on, key=vr_of.get)))
    for sig in OUTPUTS:  # calculated at initialization from every parameter and input
        SubElement(structure, "InitialUnknown", valueReference=str(vr_of[sig.name]))
    return minidom.parseString(tostring(root, encoding="unicode")).toprettyxml(indent="  ", encoding="UTF-8").decode()
