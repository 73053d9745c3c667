"""Reading a scenario: YAML, command-line overrides, validation, and one-line errors."""

from __future__ import annotations

import copy
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import yaml
from pydantic import ValidationError

from undulate.scenario.schema import Scenario


class ScenarioError(ValueError):
    """A scenario that cannot be used; the message names file, field and what is expected."""


def _format_location(loc: Iterable[Any]) -> str:
    parts: list[str] = []
    for item in loc:
        if isinstance(item, int):
            parts.append(f"[{item}]")
        else:
            parts.append(("." if parts else "") + str(item))
    return "".join(parts) or "(top level)"


def format_validation_error(error: ValidationError, source: str) -> str:
    """One line per problem: `source: field.path: message (got value)`."""
    lines = []
    for item in error.errors():
        # Pydantic adds the tag of a wrapped validator to the path; drop those that are not keys.
        loc = [p for p in item["loc"] if not (isinstance(p, str) and p.startswith("function-"))]
        got = item.get("input")
        shown = "" if item["type"] in {"missing"} or isinstance(got, dict) else f" (got {got!r})"
        lines.append(f"{source}: {_format_location(loc)}: {item['msg']}{shown}")
    return "\n".join(lines)


def parse_override(text: str) -> tuple[list[str | int], Any]:
    """Split ``key.path=value``; the value is read as YAML (so 0.5, true, [1, 2] work)."""
    key, sep, raw = text.partition("=")
    if not sep or not key.strip():
        raise ScenarioError(f"override {text!r}: expected key.path=value")
    try:
        value = yaml.safe_load(raw) if raw.strip() else ""
    except yaml.YAMLError as error:
        raise ScenarioError(f"override {text!r}: the value is not valid YAML ({error})") from None
    path: list[str | int] = [int(p) if p.isdigit() else p for p in key.strip().split(".")]
    return path, value


def set_path(data: dict[str, Any], path: list[str | int], value: Any, label: str) -> None:
    """Set a dotted path in nested dicts and lists, creating mappings on the way."""
    node: Any = data
    for i, part in enumerate(path[:-1]):
        nxt = path[i + 1]
        if isinstance(node, list):
            if not isinstance(part, int) or part >= len(node):
                raise ScenarioError(f"{label}: {part!r} is not an index of a {len(node)}-item list")
            node = node[part]
            continue
        if not isinstance(node, dict):
            raise ScenarioError(f"{label}: {'.'.join(map(str, path[:i]))} is not a mapping")
        if part not in node or node[part] is None:
            node[part] = [] if isinstance(nxt, int) else {}
        node = node[part]
    last = path[-1]
    if isinstance(node, list):
        if not isinstance(last, int) or last >= len(node):
            raise ScenarioError(f"{label}: {last!r} is not an index of a {len(node)}-item list")
        node[last] = value
    elif isinstance(node, dict):
        node[last] = value
    else:
        raise ScenarioError(f"{label}: {'.'.join(map(str, path[:-1]))} is not a mapping")


def apply_overrides(raw: Mapping[str, Any], overrides: Iterable[str]) -> dict[str, Any]:
    """A copy of `raw` with each ``key.path=value`` applied, before validation."""
    data = copy.deepcopy(dict(raw))
    for text in overrides:
        path, value = parse_override(text)
        set_path(data, path, value, f"override {text!r}")
    return data


def read_yaml(path: str | Path) -> dict[str, Any]:
    """The mapping in a YAML file, or a ScenarioError naming the file and the line."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as error:
        raise ScenarioError(f"{path}: cannot read ({error.strerror or error})") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as error:
        mark = getattr(error, "problem_mark", None)
        where = f":{mark.line + 1}:{mark.column + 1}" if mark is not None else ""
        problem = getattr(error, "problem", None) or str(error).splitlines()[0]
        raise ScenarioError(f"{path}{where}: malformed YAML: {problem}") from None
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ScenarioError(f"{path}: expected a mapping of sections, got {type(data).__name__}")
    return data


def validate_scenario(data: Mapping[str, Any], source: str = "scenario") -> Scenario:
    """Validate plain data into a Scenario, or raise a ScenarioError naming each bad field."""
    try:
        return Scenario.model_validate(dict(data))
    except ValidationError as error:
        raise ScenarioError(format_validation_error(error, source)) from None


def load_scenario(path: str | Path, overrides: Iterable[str] = ()) -> Scenario:
    """Read, override and validate a scenario file."""
    data = apply_overrides(read_yaml(path), overrides)
    return validate_scenario(data, str(path))
