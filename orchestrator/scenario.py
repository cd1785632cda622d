"""Scenario files: safe YAML loading, schema validation, command-line overrides, the resolved scenario.

Every problem is a ScenarioError naming the file, the key (dotted path), what was expected and, for a
mistyped key, the closest allowed one. Relative FMU paths resolve against the scenario file's folder.
Checks that need the FMUs (ports, units, step sizes) are in ``wiring``.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import re

import yaml

from orchestrator.errors import ScenarioError, suggest


class _Loader(yaml.SafeLoader):
    """PyYAML's safe loader, also reading ``1e-6`` and ``2e5`` (no dot) as floats, as YAML 1.2 does."""


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789"))


def safe_load(text: str) -> Value:
    return yaml.load(text, Loader=_Loader)  # noqa: S506 - a SafeLoader subclass

Value = Any

# ---- schema ------------------------------------------------------------------------------------------------
# A schema node is one of:
#   ("record", {key: (node, required, default)})   a mapping with fixed keys
#   ("map", node)                                  a mapping with free keys (names), each value a node
#   ("list", node)                                 a list
#   ("leaf", checker, expected_text)               a scalar checked by checker(value) -> bool


def _is_number(value: Value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _positive(value: Value) -> bool:
    return _is_number(value) and value > 0


def _non_negative_int(value: Value) -> bool:
    return isinstance(value, int) and not isinstance(value, bool) and value >= 0


def _positive_int(value: Value) -> bool:
    return _non_negative_int(value) and value > 0


def whole_in(low: int, high: int) -> Callable[[Value], bool]:
    return lambda v: isinstance(v, int) and not isinstance(v, bool) and low <= v <= high


def _string(value: Value) -> bool:
    return isinstance(value, str) and value != ""


def _scalar(value: Value) -> bool:
    return isinstance(value, (bool, int, float, str))


def leaf(check: Callable[[Value], bool], expected: str, convert: Callable[[Value], Value] | None = None) -> tuple:
    return ("leaf", check, expected, convert)


def _one_of(*choices: str) -> tuple:
    return ("leaf", lambda v: v in choices, "one of " + ", ".join(choices), None)


NUMBER = leaf(_is_number, "a number", float)
POSITIVE = leaf(_positive, "a positive number", float)
COUNT = leaf(_non_negative_int, "a whole number >= 0")
POSITIVE_INT = leaf(_positive_int, "a whole number > 0")
STRING = leaf(_string, "a non-empty string")
BOOL = leaf(lambda v: isinstance(v, bool), "true or false")
SCALAR = leaf(_scalar, "a number, true/false or a string (a number may carry a unit: '15 deg')")
OPTIONAL_POSITIVE = leaf(lambda v: v is None or _positive(v), "a positive number or null", float)
TIME = leaf(lambda v: _is_number(v) and v >= 0, "a time >= 0 in s", float)

# Limits on what a scenario may ask for: beyond them a run would not end in any useful time, or a buffer would not
# fit in memory (every limit is a ScenarioError naming the key, before anything runs).
MAX_STEPS = 10**8  # communication steps of a run, (stop_time - start_time) / base step; also a sample_hold period
MAX_ACTUATION_DELAY = 10**5  # controller steps
MAX_DELAY_SAMPLES = 10**6  # a delay stage's samples
MAX_BUTTERWORTH_ORDER = 8
# a scenario's name names its results folder (results/<name>): one plain path component
NAME_PATTERN = re.compile(r"[A-Za-z0-9_-][A-Za-z0-9_.-]*")
MAX_NAME_LENGTH = 128

PARAMETERS = ("map", SCALAR)

NON_NEGATIVE = leaf(lambda v: _is_number(v) and v >= 0, "a number >= 0", float)
ONE_OF_INITIAL = _one_of("steady", "zero")  # a filter's initial state

INTENT_ITEM: tuple = ("record", {
    "at": (TIME, False, None),
    "ramp": (("list", TIME), False, None),
    "value": (SCALAR, True, None),
})

# The master's ordering (README, "Co-simulation semantics"): gauss_seidel, a controller's outputs after
# doStep(t_k, h) reach the plant over [t_k, t_k+1) (zero delay: the reference controllers are written for it);
# jacobi, they are the controller's values at t_k+1 and reach the plant from t_k+1 (an FMI 2.0 FMU whose
# outputs are its state at the end of the step, e.g. Reference-FMUs' Stair).
ALGORITHMS = ("gauss_seidel", "jacobi")

CONTROLLER: tuple = ("record", {
    "fmu": (STRING, True, None),
    "step": (OPTIONAL_POSITIVE, False, None),
    "parameters": (PARAMETERS, False, {}),
    "actuation_delay": (leaf(whole_in(0, MAX_ACTUATION_DELAY), f"a whole number of controller steps from 0 to "
                              f"{MAX_ACTUATION_DELAY}"), False, 0),
    "output_timing": (_one_of(*ALGORITHMS), False, None),  # default: the scenario's algorithm
})

CONNECTION: tuple = ("record", {
    "from": (STRING, True, None),
    "to": (STRING, True, None),
    "conversion": (("record", {"gain": (NUMBER, False, 1.0), "offset": (NUMBER, False, 0.0)}), False, None),
})

# The Poincaré section and the fixed-point search of ``python -m orchestrator orbit`` (docs/orbit.md).
ORBIT: tuple = ("record", {
    "section": (("record", {
        "output": (STRING, True, None),  # a plant output
        "equals": (NUMBER, False, None),  # the section: the output becomes this value; without it: it changes
    }), True, None),
    "states": (("list", STRING), True, None),  # the plant's continuous states that span the map
    "period": (POSITIVE_INT, False, 1),  # section crossings per period
    "constraints": (COUNT, False, 1),  # functions of those states the section fixes (removed by the reduction)
    "settle": (COUNT, False, 10),  # periods walked from the scenario's start before the search
    "max_period_time": (POSITIVE, False, 10.0),  # s: no crossing within it is an error
    "tolerance": (POSITIVE, False, 1e-9),  # Newton stops at this residual (max over states of |P(x) - x| / scale)
    "max_iterations": (POSITIVE_INT, False, 20),
    "perturbation": (POSITIVE, False, 1e-6),  # relative finite-difference step (times the state's scale)
    "basin_periods": (POSITIVE_INT, False, 30),  # --basin: periods a perturbed start has to return
})

SCHEMA: tuple = ("record", {
    "name": (STRING, False, None),
    "description": (leaf(lambda v: isinstance(v, str), "a string"), False, ""),
    "plant": (("record", {
        "fmu": (STRING, True, None),
        "interface": (_one_of("model_exchange", "co_simulation"), False, "model_exchange"),
        "parameters": (PARAMETERS, False, {}),
        "relative_tolerance": (POSITIVE, False, 1e-6),
        "max_step": (OPTIONAL_POSITIVE, False, None),
    }), True, None),
    "controllers": (("map", CONTROLLER), False, {}),
    "auto_connect": (BOOL, False, True),
    "connections": (("list", CONNECTION), False, []),
    "sensors": (("map", ("list", ("stage",))), False, {}),
    "intent": (("map", ("list", INTENT_ITEM)), False, {}),
    "start_time": (TIME, False, 0.0),
    "stop_time": (POSITIVE, True, None),  # finite: .inf and .nan are refused
    "step": (OPTIONAL_POSITIVE, False, None),
    "seed": (COUNT, False, 0),
    "record": (("list", STRING), False, None),
    "record_events": (BOOL, False, True),
    "stop_on_fall": (BOOL, False, True),
    "report": (BOOL, False, True),
    "strict": (BOOL, False, False),
    "algorithm": (_one_of(*ALGORITHMS), False, "gauss_seidel"),
    "metrics": (("record", {
        "body_mass": (POSITIVE, False, 75.0),
        "contact_threshold": (POSITIVE, False, 20.0),
        "skip_strides": (COUNT, False, 2),
    }), False, {}),
    "orbit": (ORBIT, False, None),
})


def _check_stage(file: str, key: str, raw: Value) -> dict[str, Value]:
    if not isinstance(raw, dict):
        raise ScenarioError(file, key, f"got {raw!r}", "a mapping with a 'type' key")
    from orchestrator.sensors import STAGES  # the stages' keys are theirs (sensors imports this module)

    kind = raw.get("type")
    if kind not in STAGES:
        raise ScenarioError(file, f"{key}.type", f"unknown sensor stage {kind!r}",
                            "one of " + ", ".join(STAGES), suggest(str(kind), STAGES))
    rest = {k: v for k, v in raw.items() if k != "type"}
    stage = {"type": kind, **_check_record(file, key, rest, STAGES[kind].fields)}
    problem = STAGES[kind].problem(stage)
    if problem is not None:
        raise ScenarioError(file, key, *problem)
    return stage


def _check_record(file: str, key: str, raw: Value, fields: dict[str, tuple]) -> dict[str, Value]:
    if not isinstance(raw, dict):
        raise ScenarioError(file, key or "(top level)", f"got {type(raw).__name__} {raw!r}",
                            "a mapping with keys " + ", ".join(fields))
    out: dict[str, Value] = {}
    for name in raw:
        if name not in fields:
            raise ScenarioError(file, _join(key, str(name)), "unknown key", "one of " + ", ".join(fields),
                                suggest(str(name), fields))
    for name, (node, required, default) in fields.items():
        if name in raw and raw[name] is not None:
            out[name] = _check(file, _join(key, name), raw[name], node)
        elif required:
            raise ScenarioError(file, _join(key, name), "missing", _describe(node))
        elif node[0] == "record" and default is not None:
            out[name] = _check_record(file, _join(key, name), {}, node[1])
        else:
            out[name] = copy.deepcopy(default)
    return out


def _describe(node: tuple) -> str:
    kind = node[0]
    if kind == "leaf":
        return node[2]
    if kind == "record":
        return "a mapping with keys " + ", ".join(node[1])
    if kind == "map":
        return "a mapping of names"
    if kind == "list":
        return "a list"
    return "a sensor stage"


def _check(file: str, key: str, raw: Value, node: tuple) -> Value:
    kind = node[0]
    if kind == "leaf":
        if not node[1](raw):
            raise ScenarioError(file, key, f"got {raw!r}", node[2])
        return node[3](raw) if node[3] is not None else raw
    if kind == "record":
        return _check_record(file, key, raw, node[1])
    if kind == "map":
        if not isinstance(raw, dict):
            raise ScenarioError(file, key, f"got {raw!r}", "a mapping of names")
        return {str(name): _check(file, _join(key, str(name)), value, node[1]) for name, value in raw.items()}
    if kind == "list":
        if not isinstance(raw, list):
            raise ScenarioError(file, key, f"got {raw!r}", "a list")
        return [_check(file, f"{key}[{i}]", item, node[1]) for i, item in enumerate(raw)]
    return _check_stage(file, key, raw)


def _join(key: str, name: str) -> str:
    return f"{key}.{name}" if key else name


# ---- the validated scenario ----------------------------------------------------------------------------------


@dataclass
class ControllerSpec:
    name: str
    fmu: Path
    step: float | None
    parameters: dict[str, Value]
    actuation_delay: int
    output_timing: str = "gauss_seidel"  # gauss_seidel or jacobi (ALGORITHMS)


@dataclass
class ConnectionSpec:
    source: str  # "instance.port"
    target: str
    gain: float | None = None  # a declared conversion (None: units must match or convert)
    offset: float = 0.0
    key: str = ""  # where it came from, for messages


@dataclass
class IntentEvent:
    start: float
    end: float  # == start for a step
    value: Value


@dataclass
class Scenario:
    file: str
    name: str
    data: dict[str, Value]  # the validated, resolved mapping (written beside the results)
    plant_fmu: Path
    plant_interface: str
    plant_parameters: dict[str, Value]
    relative_tolerance: float
    max_step: float | None
    controllers: dict[str, ControllerSpec]
    auto_connect: bool
    connections: list[ConnectionSpec]
    sensors: dict[str, list[dict[str, Value]]]
    intent: dict[str, list[IntentEvent]]
    start_time: float
    stop_time: float
    step: float | None
    seed: int
    record: list[str] | None
    record_events: bool
    stop_on_fall: bool
    report: bool
    metrics: dict[str, Value] = field(default_factory=dict)
    swapped: set[str] = field(default_factory=set)  # controllers replaced with --controller
    # the scenario's own FMU of each swapped controller (its file's value, resolved; None: the file named none), so
    # that the wiring can compare the swap with the scenario's default wiring
    original_fmus: dict[str, Path | None] = field(default_factory=dict)
    strict: bool = False  # wiring warnings that may hide a mistake (a unit against no unit) are errors
    orbit: dict[str, Value] | None = None  # the orbit: block (orchestrator.orbit), None without one


def number_text(value: float) -> str:
    """A number for messages: 6 significant digits, exponents without '+' or leading zeros (2e302, 1e-5)."""
    text = f"{value:.6g}"
    mantissa, e, exponent = text.partition("e")
    return f"{mantissa}e{int(exponent)}" if e else text


def check_run_length(file: str, start: float, stop: float, base: float, step_origin: str = "step") -> None:
    """A run of more than MAX_STEPS communication steps is refused (key stop_time)."""
    steps = (stop - start) / base
    if not math.isfinite(steps) or steps > MAX_STEPS:
        since = "" if start == 0 else f" (from start_time {number_text(start)} s)"
        raise ScenarioError(file, "stop_time", f"{number_text(stop - start)} s{since} at a {number_text(base)} s "
                            f"step ({step_origin}) is {number_text(steps)} steps; at most {number_text(MAX_STEPS)}",
                            f"at most {number_text(MAX_STEPS)} communication steps: an earlier stop_time or a "
                            "longer step")


def check_name(file: str, name: Value, from_file_name: bool = False) -> None:
    """A scenario name names its results folder results/<name>: one plain path component, never a way out of
    results/. An explicit ``name:`` takes letters, digits, '_', '-' and '.', not first; the default (the scenario
    file's name without .yaml) only has to not start with '.' (it holds no '/' anyway; '..yaml' would give '.')."""
    if from_file_name:
        if name.startswith(".") or name == "":
            raise ScenarioError(file, "name", f"the file name gives the default name {name!r}, which would not "
                                "name a folder below results/", "a name: key, e.g. name: stand")
        return
    if not NAME_PATTERN.fullmatch(name) or ".." in name or len(name) > MAX_NAME_LENGTH:
        raise ScenarioError(file, "name", f"{name!r} is not a plain name (it names the results folder "
                            f"results/<name>)", f"up to {MAX_NAME_LENGTH} letters, digits, '_', '-' and '.', not "
                            "starting with '.', without '/', '\\' or '..', e.g. walk_40s")


def _resolve_path(base: Path, text: str) -> Path:
    path = Path(text).expanduser()
    return path if path.is_absolute() else (base / path).resolve()


def _intent_events(file: str, key: str, items: list[dict[str, Value]]) -> list[IntentEvent]:
    events: list[IntentEvent] = []
    previous_end = -math.inf
    for i, item in enumerate(items):
        where = f"{key}[{i}]"
        if (item["at"] is None) == (item["ramp"] is None):
            raise ScenarioError(file, where, "give exactly one of 'at' (a step) and 'ramp' ([start, end])",
                                "{at: 1.0, value: true} or {ramp: [10, 15], value: 1.4}")
        if item["ramp"] is not None:
            if len(item["ramp"]) != 2 or item["ramp"][1] <= item["ramp"][0]:
                raise ScenarioError(file, f"{where}.ramp", f"got {item['ramp']!r}", "[start, end] with end > start")
            if isinstance(item["value"], (bool, str)):
                raise ScenarioError(file, f"{where}.value", f"cannot ramp to {item['value']!r}", "a number")
            start, end = float(item["ramp"][0]), float(item["ramp"][1])
        else:
            start = end = float(item["at"])
        if start < previous_end:
            raise ScenarioError(file, where, f"starts at {start} s, before the previous item ends ({previous_end} s)",
                                "items in time order")
        previous_end = end
        events.append(IntentEvent(start, end, item["value"]))
    return events


def build(file: str, data: dict[str, Value], base: Path) -> Scenario:
    """Validates a raw mapping and builds the Scenario; paths resolve against ``base``."""
    checked = _check_record(file, "", data, SCHEMA[1])
    checked["plant"]["fmu"] = str(_resolve_path(base, checked["plant"]["fmu"]))
    controllers: dict[str, ControllerSpec] = {}
    for name, spec in checked["controllers"].items():
        if name == "plant" or "." in name:
            raise ScenarioError(file, f"controllers.{name}", "reserved or dotted name", "a plain name such as 'knee'")
        spec["fmu"] = str(_resolve_path(base, spec["fmu"]))
        controllers[name] = ControllerSpec(name, Path(spec["fmu"]), spec["step"], spec["parameters"],
                                           spec["actuation_delay"], spec["output_timing"] or checked["algorithm"])
    connections = []
    for i, raw in enumerate(checked["connections"]):
        conversion = raw["conversion"]
        connections.append(ConnectionSpec(raw["from"], raw["to"],
                                          None if conversion is None else float(conversion["gain"]),
                                          0.0 if conversion is None else float(conversion["offset"]),
                                          f"connections[{i}]"))
    if checked["stop_time"] <= checked["start_time"]:
        raise ScenarioError(file, "stop_time", f"{checked['stop_time']} is not after start_time",
                            f"a time > {checked['start_time']}")
    if checked["step"] is not None:  # else the base step comes from the FMUs: wiring checks it then
        check_run_length(file, checked["start_time"], checked["stop_time"], checked["step"])
    intent = {name: _intent_events(file, f"intent.{name}", items) for name, items in checked["intent"].items()}
    if checked["name"] is not None:
        check_name(file, checked["name"])
    else:
        checked["name"] = Path(file).stem
        check_name(file, checked["name"], from_file_name=True)
    return Scenario(
        file=file, name=checked["name"], data=checked, plant_fmu=Path(checked["plant"]["fmu"]),
        plant_interface=checked["plant"]["interface"], plant_parameters=checked["plant"]["parameters"],
        relative_tolerance=checked["plant"]["relative_tolerance"], max_step=checked["plant"]["max_step"],
        controllers=controllers, auto_connect=checked["auto_connect"], connections=connections,
        sensors=checked["sensors"], intent=intent, start_time=checked["start_time"],
        stop_time=checked["stop_time"], step=checked["step"], seed=checked["seed"], record=checked["record"],
        record_events=checked["record_events"], stop_on_fall=checked["stop_on_fall"], report=checked["report"],
        metrics=checked["metrics"], strict=checked["strict"], orbit=checked["orbit"])


# ---- loading and overrides -----------------------------------------------------------------------------------


def read_yaml(path: Path) -> dict[str, Value]:
    if not path.is_file():
        raise ScenarioError(str(path), "(file)", "scenario file not found", "an existing YAML file")
    try:
        data = safe_load(path.read_text())
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}" if mark else "(file)"
        raise ScenarioError(str(path), where, f"not valid YAML: {getattr(exc, 'problem', exc)}",
                            "a YAML mapping") from None
    if not isinstance(data, dict):
        raise ScenarioError(str(path), "(top level)", f"got {type(data).__name__}", "a YAML mapping")
    return data


def _set_path(data: dict[str, Value], key: str, value: Value, origin: str) -> None:
    """Sets a dotted key; below a 'parameters' mapping the rest of the key is one (dotted) name, below 'intent' and
    'sensors' the port name runs up to a list index."""
    parts = key.split(".")
    node: Value = data
    schema: tuple = SCHEMA
    path: list[str] = []
    i = 0
    while i < len(parts):
        part = parts[i]
        last = i == len(parts) - 1
        if schema is PARAMETERS:
            part, last = ".".join(parts[i:]), True
        kind = schema[0]
        if kind == "record":
            if part not in schema[1]:
                raise ScenarioError(origin, ".".join(path + [part]), "unknown key", "one of " + ", ".join(schema[1]),
                                    suggest(part, schema[1]))
            child_schema = schema[1][part][0]
        elif kind == "map":
            child_schema = schema[1]
            if child_schema[0] == "list":
                # keys of intent and sensors are port names, which may hold dots (torque_ext.knee): the key runs
                # up to a list index or to the end
                end = next((j for j in range(i + 1, len(parts)) if parts[j].isdigit()), len(parts))
                part, last = ".".join(parts[i:end]), end == len(parts)
                i = end - 1
        elif kind == "list":
            if not part.isdigit() or not isinstance(node, list) or int(part) >= len(node):
                raise ScenarioError(origin, ".".join(path + [part]), "no such list item",
                                    f"an index below {len(node) if isinstance(node, list) else 0}")
            child_schema = schema[1]
        else:
            child_schema = ("leaf",)
        path.append(part)
        if isinstance(node, list):
            if last:
                node[int(part)] = value
                return
            node = node[int(part)]
        else:
            if not isinstance(node, dict):
                raise ScenarioError(origin, ".".join(path), "cannot set a key below a value", "a mapping")
            if last:
                node[part] = value
                return
            if node.get(part) is None:
                node[part] = [] if child_schema[0] == "list" else {}
            node = node[part]
        schema = child_schema
        i += 1


def apply_sets(data: dict[str, Value], assignments: list[str]) -> None:
    for text in assignments:
        origin = f"--set {text}"
        key, sep, raw_value = text.partition("=")
        if not sep or not key.strip():
            raise ScenarioError(origin, "(argument)", "no '=' in the assignment", "KEY=VALUE, e.g. stop_time=20")
        try:
            value = safe_load(raw_value) if raw_value.strip() else ""
        except yaml.YAMLError:
            value = raw_value
        _set_path(data, key.strip(), value, origin)


def apply_controller_swaps(data: dict[str, Value], swaps: list[str], cwd: Path) -> set[str]:
    """Swaps controller FMUs; returns the swapped names (their parameters are kept where the new FMU has them)."""
    swapped: set[str] = set()
    controllers = data.get("controllers") or {}
    for text in swaps:
        origin = f"--controller {text}"
        name, sep, path = text.partition("=")
        if not sep or not name or not path:
            raise ScenarioError(origin, "(argument)", "not NAME=FMU", "e.g. --controller knee=fmus/powered_knee.fmu")
        if name not in controllers:
            raise ScenarioError(origin, f"controllers.{name}", "no such controller in the scenario",
                                "one of " + (", ".join(controllers) or "(none)"), suggest(name, controllers))
        entry = controllers[name] if isinstance(controllers[name], dict) else {}
        entry["fmu"] = str(_resolve_path(cwd, path))
        entry.pop("step", None)  # the step belonged to the previous FMU: take the new one's default
        controllers[name] = entry
        swapped.add(name)
    return swapped


def load(path: Path | str, sets: list[str] | None = None, controllers: list[str] | None = None,
         cwd: Path | None = None) -> Scenario:
    """Reads, overrides (--controller first, then --set) and validates a scenario file."""
    path = Path(path)
    data = read_yaml(path)
    originals = _original_fmus(data, controllers or [], path.resolve().parent)
    swapped = apply_controller_swaps(data, controllers or [], cwd or Path.cwd())
    apply_sets(data, sets or [])
    try:
        scenario = build(str(path), data, path.resolve().parent)
    except ScenarioError as exc:  # say so when the bad value came from the command line
        origin = next((text for text in sets or [] if exc.key == text.partition("=")[0].strip()
                       or exc.key.startswith(text.partition("=")[0].strip() + ".")
                       or exc.key.startswith(text.partition("=")[0].strip() + "[")), None)
        if origin is None:
            raise
        raise ScenarioError(f"{path} (--set {origin})", exc.key, exc.problem, exc.expected, exc.suggestion) from None
    scenario.swapped = swapped
    scenario.original_fmus = {name: originals.get(name) for name in swapped}
    return scenario


def _original_fmus(data: dict[str, Value], swaps: list[str], base: Path) -> dict[str, Path]:
    """The scenario file's own FMU of each controller named by a --controller swap, before the swap replaces it."""
    out: dict[str, Path] = {}
    controllers = data.get("controllers")
    if not isinstance(controllers, dict):
        return out
    for text in swaps:
        name = text.partition("=")[0]
        entry = controllers.get(name)
        if name not in out and isinstance(entry, dict) and isinstance(entry.get("fmu"), str) and entry["fmu"]:
            out[name] = _resolve_path(base, entry["fmu"])
    return out


def resolved_yaml(scenario: Scenario) -> str:
    header = f"# resolved scenario (from {scenario.file}); paths absolute, defaults filled in\n"
    return header + yaml.safe_dump(scenario.data, sort_keys=False)
