"""What the tests of the Foxglove layouts share: the panels a layout places and Foxglove's message paths."""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

LAYOUTS = Path(__file__).resolve().parents[2] / "docs" / "foxglove"


def load(name: str) -> dict[str, Any]:
    """``docs/foxglove/<name>``, every panel of its tree configured and every configured panel placed."""
    layout = json.loads((LAYOUTS / name).read_text())
    assert sorted(leaves(layout["layout"])) == sorted(layout["configById"]), name
    return layout


def leaves(node) -> list[str]:
    return [node] if isinstance(node, str) else leaves(node["first"]) + leaves(node["second"])


def split(path: str) -> tuple[str, str]:
    """``(topic, rest)`` of a message path such as ``/crane_sim/load_z.data``."""
    topic, rest = re.match(r"(/[\w/]+)(.*)$", path).groups()
    return topic, rest


def resolve(message: Any, path: str) -> list[Any]:
    """The values of a Foxglove message path (``.field``, ``[:]``, ``{field=="text"}``) in a decoded
    message (attributes, or the keys of a dict)."""
    def get(value, name):
        return value[name] if isinstance(value, dict) else getattr(value, name)

    values = [message]
    for part in re.findall(r'\.\w+|\[:\]|\{\w+=="[^"]*"\}', path):
        if part == "[:]":
            values = [item for v in values for item in v]
        elif part.startswith("{"):
            field, text = re.fullmatch(r'\{(\w+)=="([^"]*)"\}', part).groups()
            values = [v for v in values if get(v, field) == text]
        else:
            values = [get(v, part[1:]) for v in values]
    return values


def named(layout: dict[str, Any]) -> tuple[set[str], list[tuple[str, str]], set[str]]:
    """What a layout names: the 3D panels' topics, the series' ``(panel, path)``, the followed frames."""
    topics, paths, frames = set(), [], set()
    for panel, config in layout["configById"].items():
        topics |= set(config.get("topics", {}))
        paths += [(panel, series["value"]) for series in config.get("paths", [])]
        if "followTf" in config:
            frames.add(config["followTf"])
    return topics, paths, frames
