"""Scenario data: environment, manipulable object, drones, variants.

Scenarios are YAML data in ``scenarios/`` (DESIGN.md): ``library.yaml`` holds
the shared environments, objects and drone models (report section 4.1.2-4.1.4),
and each other file one scenario with its variants (section 4.1.7). A scenario
may name library entries or define them inline. Loading validates every field
and fails with one :class:`ScenarioError` naming the file, the field and the
value.
"""
from __future__ import annotations

import collections
import copy
import math
import os
import re
import threading
from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np
import yaml

from .errors import InputError
from .timing import DEFAULT_DRONE_MAX_ACCELERATION, DEFAULT_DRONE_MAX_SPEED

ENV_MODES = ("fixed", "separate", "right-slide", "left-slide")
ATT_MODES = ("strained", "loose")
DRONE_RADIUS = 0.1  # default radius of a drone's body [m]
EXPECT = ("plan", "refused")  # what a variant expects: a plan, or a request refused before any search


class ScenarioError(InputError):
    """A scenario file, or a scenario request, is malformed."""


@dataclass
class EnvironmentShape:
    """A static convex polygon of the environment (world frame) with its friction mu_env."""
    name: str
    friction: float
    vertices: np.ndarray  # (k, 2), counter-clockwise

    def __deepcopy__(self, memo) -> "EnvironmentShape":
        """A copy with its own vertices, built directly: handing out a built scenario of 256 shapes
        (load_scenario) took 1.5 ms by copy.deepcopy's generic way, 0.46 ms so."""
        out = memo[id(self)] = EnvironmentShape(self.name, self.friction, self.vertices.copy())
        return out


@dataclass
class Drone:
    """A point drone (section 3.2.3) hanging its cable from an attachment point of the object."""
    name: str
    mass: float
    max_thrust: float
    max_tilt: float
    cable_length: float
    attachment: np.ndarray  # body frame point
    normal: np.ndarray  # body frame unit normal into the object at the attachment
    radius: float = DRONE_RADIUS  # the drone's body: a disc that keeps clear of everything else
    max_speed: float = DEFAULT_DRONE_MAX_SPEED  # m/s, along the plan (timing.py)
    max_acceleration: float = DEFAULT_DRONE_MAX_ACCELERATION  # m/s^2
    #: "FILE: drone_models.NAME.FIELD" of each field the drone takes from its model (refusals name it)
    written: Dict[str, str] = field(default_factory=dict)


@dataclass
class ManipulableObject:
    """Rigid object of one or more convex polygons (body frame), homogeneous density."""
    name: str
    mass: float
    friction: float
    polygons: List[np.ndarray]
    com: np.ndarray
    inertia: float = 0.0  # moment of inertia about the centre of mass [kg m^2]


@dataclass
class Scenario:
    """One variant of a scenario: everything a planning problem needs."""
    name: str
    variant: str
    description: str
    environment_name: str
    environment: List[EnvironmentShape]
    obj: ManipulableObject
    drones: List[Drone]
    start: np.ndarray
    goal: np.ndarray
    bounds: Dict[str, Tuple[float, float]]
    goal_radius: float = 0.2
    gravity: float = 9.81
    max_penetration: float = 0.01
    env_modes: Tuple[str, ...] = ENV_MODES
    require_contact: bool = False
    expect: str = "plan"  # "refused": an impossible request, to be refused before any search
    source: str = ""
    options: Dict[str, Any] = field(default_factory=dict)


#: The scenario suites: the report's chapter 5 (files in a scenario folder itself) and the new worlds
#: beyond it (files in its ``worlds/`` subfolder). Names are unique across suites.
SUITES = {"report": "", "worlds": "worlds"}
LIBRARY = "library.yaml"
LIBRARY_SECTIONS = ("environments", "objects", "drone_models")


#: How far along an attachment's normal the object must go on (m): the normal points into it.
NORMAL_PROBE = 1e-4


def _points_into(attachment: np.ndarray, normal: np.ndarray, polygons: List[np.ndarray]) -> bool:
    """Whether a unit normal at an attachment on the object's boundary points into the object: a
    step of NORMAL_PROBE along it ends inside one of the polygons; at a corner, on its boundary
    will do (a hook on a corner may take either face's normal, which runs along the other face),
    on a face it will not (a normal along the face does not point into the object)."""
    corner = any(float(np.hypot(*(p - attachment).T).min()) < 1e-6 for p in polygons)
    return any(point_in_polygon(attachment + NORMAL_PROBE * normal, p, tol=1e-9 if corner else -1e-9)
               for p in polygons)


def _face_normal(attachment: np.ndarray, polygons: List[np.ndarray]) -> Optional[np.ndarray]:
    """The inward unit normal of the face an attachment lies on (within 1e-6), None off every face."""
    for p in polygons:
        e = following(p) - p
        r = attachment - p
        t = np.clip(np.einsum("ij,ij->i", r, e) / np.einsum("ij,ij->i", e, e), 0.0, 1.0)
        gap = np.hypot(*(r - t[:, None] * e).T)
        k = int(np.argmin(gap))
        if gap[k] < 1e-6:
            inward = np.array([-e[k, 1], e[k, 0]]) / float(np.hypot(*e[k]))  # left of a counter-clockwise edge
            return inward if point_in_polygon(attachment + NORMAL_PROBE * inward, p, tol=-1e-9) else -inward
    return None


def scenario_dirs() -> List[str]:
    """Folders searched for scenario names: $UAV_MANIP_SCENARIOS, the source tree, the installed share."""
    dirs = []
    env = os.environ.get("UAV_MANIP_SCENARIOS")
    if env:
        dirs.extend(env.split(os.pathsep))
    dirs.extend(_package_dirs())
    return [d for d in dirs if os.path.isdir(d)]


def _package_dirs() -> List[str]:
    """The package's own scenario folders: the source tree, the installed share, a sourced ROS workspace."""
    import sys
    here = os.path.dirname(os.path.abspath(__file__))
    dirs = [os.path.join(os.path.dirname(here), "scenarios"),
            os.path.join(sys.prefix, "share", "uav_manip_planner", "scenarios")]
    for prefix in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        if prefix:
            dirs.append(os.path.join(prefix, "share", "uav_manip_planner", "scenarios"))
    return [d for d in dirs if os.path.isdir(d)]


def package_library_path() -> Optional[str]:
    """The package's library.yaml (named environments, objects and drone models), or None."""
    return next((os.path.join(d, LIBRARY) for d in _package_dirs() if os.path.isfile(os.path.join(d, LIBRARY))),
                None)


def _scenario_files() -> Dict[str, Tuple[str, str]]:
    """Scenario name -> (file path, suite), the first folder that has the name winning."""
    found: Dict[str, Tuple[str, str]] = {}
    for d in scenario_dirs():
        for suite, sub in SUITES.items():
            folder = os.path.join(d, sub) if sub else d
            if not os.path.isdir(folder):
                continue
            for fn in sorted(os.listdir(folder)):
                if fn.endswith(".yaml") and fn != LIBRARY:
                    found.setdefault(fn[:-5], (os.path.join(folder, fn), suite))
    return found


def list_variants(suite: Optional[str] = None) -> List[Tuple[str, str]]:
    """Every (scenario, variant) pair of the scenario files found, in file order; only those of one suite
    (``report``, ``worlds``) when given."""
    if suite is not None and suite not in SUITES:
        raise ScenarioError(f"suite {suite!r}: unknown (known: {', '.join(SUITES)})")
    out = []
    for name, (path, s) in _scenario_files().items():
        if suite is not None and s != suite:
            continue
        data = _read_yaml(path)
        for variant in _get(data, "variants", dict, path):
            out.append((name, str(variant)))
    return out


def suite_of(name: str) -> Optional[str]:
    """The suite of a scenario name (None: not a packaged or $UAV_MANIP_SCENARIOS scenario)."""
    entry = _scenario_files().get(name)
    return entry[1] if entry else None


def resolve(name_or_path: str) -> str:
    """A scenario name (file in a scenario folder) or a path -> the file path."""
    if os.path.isfile(name_or_path):
        return os.path.abspath(name_or_path)
    files = _scenario_files()
    if name_or_path in files:
        return files[name_or_path][0]
    if os.path.exists(name_or_path):  # there, but no file to read: a folder, a pipe, a device
        kind = "a directory" if os.path.isdir(name_or_path) else "not a regular file"
        raise ScenarioError(f"scenario {name_or_path!r}: {kind} (a scenario is a YAML file, or the name of one "
                            f"in the package: --list)")
    raise ScenarioError(
        f"scenario {name_or_path!r}: no such file and no scenario of that name "
        f"(known: {', '.join(sorted(files)) or 'none'})")


def _library_files(scenario_path: str) -> List[str]:
    """The library files a scenario file reads, in order: the package's, then one beside the file."""
    paths: List[str] = []
    local = os.path.join(os.path.dirname(os.path.abspath(scenario_path)), LIBRARY)
    if os.path.exists(local) and not os.path.isfile(local):
        raise ScenarioError(f"{local}: not a regular file (a {LIBRARY} beside a scenario file is its library)")
    for lib_path in (package_library_path(), local):
        if lib_path and os.path.isfile(lib_path) and lib_path not in paths:
            paths.append(lib_path)
    return paths


def _library(paths: Sequence[str], texts: Sequence[str]) -> Tuple[dict, str]:
    lib: dict = {section: {} for section in LIBRARY_SECTIONS}
    lib["sources"] = {}  # (section, name) -> the file that defines the entry
    for lib_path, text in zip(paths, texts):
        data = _parsed(lib_path, text)
        for section in LIBRARY_SECTIONS:
            entries = _get(data, section, dict, lib_path, default={})
            lib[section].update(entries)
            lib["sources"].update({(section, name): lib_path for name in entries})
    return lib, " and ".join(paths) or "no library.yaml"


def load_library(scenario_path: str) -> Tuple[dict, str]:
    """The library a scenario file can name entries of: the package's library.yaml, then a library.yaml
    beside the file, whose entries add to and override the package's by name. Returns (library, the
    library files read, for messages)."""
    paths = _library_files(scenario_path)
    return _library(paths, [_read_text(p) for p in paths])


#: Scenarios built, by (real path, variant, the file's text, its library files' texts): a variant
#: loaded again from unchanged files (over seeds, by the node per request) is a copy of the one
#: built (validating hundreds of polygons takes tens of ms). Bounded, oldest out.
_BUILT: "collections.OrderedDict[tuple, Scenario]" = collections.OrderedDict()
_BUILT_MAX = 32


def load_scenario(name_or_path: str, variant: str = "1") -> Scenario:
    """Load and validate one variant of a scenario (a name or a YAML path). The scenario is the
    caller's own (a copy where the same files were built before)."""
    path = resolve(str(name_or_path))
    text = _read_text(path)
    lib_paths = _library_files(path)
    lib_texts = [_read_text(p) for p in lib_paths]
    key = (os.path.realpath(path), str(variant), text, tuple(lib_texts))
    built = _cached(_BUILT, key)
    if built is not None:
        return copy.deepcopy(built)
    lib, lib_names = _library(lib_paths, lib_texts)
    sc = _build(_parsed(path, text), lib, path, lib_names, str(variant))
    _keep(_BUILT, key, copy.deepcopy(sc), _BUILT_MAX)
    return sc


_CACHE_LOCK = threading.Lock()  # the caches are shared by the node's threads


def _cached(cache: "collections.OrderedDict", key):
    """The cache's entry for key (now the newest), or None."""
    with _CACHE_LOCK:
        value = cache.get(key)
        if value is not None:
            cache.move_to_end(key)
        return value


def _keep(cache: "collections.OrderedDict", key, value, limit: int) -> None:
    """Store value under key, dropping the oldest entries beyond limit."""
    with _CACHE_LOCK:
        cache[key] = value
        while len(cache) > limit:
            cache.popitem(last=False)


# --------------------------------------------------------------------------- parsing

#: Limits of a scenario file, checked before (file size, encoding) and while (nesting, aliases,
#: integers) it is parsed, so that no file takes long to refuse (docs/reliability.md).
MAX_FILE_BYTES = 64 * 1024  # PyYAML's pure-Python parser: about 0.5 s for 64 kB here
MAX_DEPTH = 40
MAX_ALIASES = 100
MAX_EXPANDED_NODES = 50_000
MAX_INT_MAGNITUDE = 2 ** 63


def _show(value: Any, limit: int = 80) -> str:
    """repr of a value for an error message, at most about ``limit`` characters."""
    text = repr(value)
    if len(text) <= limit:
        return text
    return f"{text[:limit - 20]}...({len(text)} characters)"


def _where(path: str, mark) -> str:
    return f"{path}: line {mark.line + 1}, column {mark.column + 1}" if mark is not None else path


class _LimitedLoader(yaml.SafeLoader):
    """PyYAML's safe loader with the limits above: nesting depth and alias count while composing,
    the size of the document with its aliases expanded, and the magnitude of integers."""

    def __init__(self, text: str, path: str):
        super().__init__(text)
        self._path = path
        self._depth = 0
        self._aliases = 0

    @property
    def aliases(self) -> int:
        return self._aliases

    def compose_node(self, parent, index):  # noqa: D102 - PyYAML's composer with limits
        if self.check_event(yaml.AliasEvent):
            self._aliases += 1
            if self._aliases > MAX_ALIASES:
                raise ScenarioError(f"{_where(self._path, self.peek_event().start_mark)}: more than "
                                    f"{MAX_ALIASES} aliases ('*name'); scenario files need few or none")
        self._depth += 1
        try:
            if self._depth > MAX_DEPTH:
                raise ScenarioError(f"{_where(self._path, self.peek_event().start_mark)}: nested deeper than "
                                    f"{MAX_DEPTH} levels")
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def construct_mapping(self, node, deep=False):  # noqa: D102 - a key given twice is an error
        if isinstance(node, yaml.MappingNode):
            seen = {}
            for key_node, _ in node.value:
                if isinstance(key_node, yaml.ScalarNode) and key_node.tag != "tag:yaml.org,2002:merge":
                    key = (key_node.tag, key_node.value)
                    if key in seen:
                        raise ScenarioError(
                            f"{_where(self._path, key_node.start_mark)}: {_show(key_node.value, 40)!s}: given "
                            f"twice in one mapping (first at line {seen[key].line + 1}); YAML would keep the "
                            f"last silently, so each field must appear once")
                    seen[key] = key_node.start_mark
        return super().construct_mapping(node, deep)

    def construct_yaml_int(self, node):  # noqa: D102
        digits = node.value.replace("_", "").lstrip("+-")
        if len(digits) > 40 or abs(super().construct_yaml_int(node)) >= MAX_INT_MAGNITUDE:
            raise ScenarioError(f"{_where(self._path, node.start_mark)}: integer {_show(node.value, 40)}: "
                                f"too large (at most 2^63 in magnitude)")
        return super().construct_yaml_int(node)


_LimitedLoader.add_constructor("tag:yaml.org,2002:int", _LimitedLoader.construct_yaml_int)
# Booleans as YAML 1.2 has them, true and false only: YAML 1.1's yes/no/on/off stay words (a variant
# named off was read as the boolean False and then asked for as "False").
_LimitedLoader.yaml_implicit_resolvers = {
    first: [(tag, regexp) for tag, regexp in resolvers if tag != "tag:yaml.org,2002:bool"]
    for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()}
_LimitedLoader.add_implicit_resolver("tag:yaml.org,2002:bool", re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$"),
                                     list("tTfF"))
# Floats as YAML 1.2 has them too: an exponent without a dot or without its sign (1e-3, 1E2, 1.0e0),
# which YAML 1.1 reads as strings (then refused as "must be a number").
_LimitedLoader.add_implicit_resolver("tag:yaml.org,2002:float",
                                     re.compile(r"^[-+]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)[eE][-+]?[0-9]+$"),
                                     list("-+.0123456789"))


def _expanded_size(root) -> int:
    """Nodes of a composed document with every alias expanded (shared nodes counted each time)."""
    memo: Dict[int, int] = {}

    def size(node) -> int:
        key = id(node)
        if key not in memo:
            memo[key] = 1  # a recursive alias counts once
            if isinstance(node, yaml.SequenceNode):
                memo[key] = 1 + sum(size(c) for c in node.value)
            elif isinstance(node, yaml.MappingNode):
                memo[key] = 1 + sum(size(k) + size(v) for k, v in node.value)
        return memo[key]

    return size(root)


def _read_text(path: str) -> str:
    """The file's text: at most MAX_FILE_BYTES, UTF-8 (a UTF-8 byte order mark is allowed)."""
    try:
        with open(path, "rb") as f:
            raw = f.read(MAX_FILE_BYTES + 1)
    except OSError as e:
        raise ScenarioError(f"{path}: cannot read: {e.strerror}") from None
    if len(raw) > MAX_FILE_BYTES:
        raise ScenarioError(f"{path}: larger than {MAX_FILE_BYTES} bytes (the scenario file limit); "
                            f"scenario files are a few kilobytes")
    if raw.startswith((b"\xff\xfe", b"\xfe\xff")) or (len(raw) > 1 and b"\x00" in raw[:4]):
        raise ScenarioError(f"{path}: UTF-16 or UTF-32 text; scenario files must be UTF-8")
    if raw.startswith(b"\xef\xbb\xbf"):
        raw = raw[3:]
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as e:
        line = raw[:e.start].count(b"\n") + 1
        column = e.start - (raw.rfind(b"\n", 0, e.start) + 1) + 1
        raise ScenarioError(f"{path}: line {line}, column {column}: byte 0x{raw[e.start]:02x} is not UTF-8; "
                            f"scenario files must be UTF-8 text") from None


#: Parsed files by (real path, text): a file read again unchanged (the library for every plan, a
#: scenario planned over seeds or served by the node) is not parsed again. Bounded, oldest out.
_PARSED: "collections.OrderedDict[Tuple[str, str], dict]" = collections.OrderedDict()
_PARSED_MAX = 64


def _read_yaml(path: str) -> dict:
    """Parse a scenario file within the limits above; ScenarioError (one line: file, place, why).
    The result is the caller's own (a copy of the parse kept for an unchanged text)."""
    return _parsed(path, _read_text(path))


def _parsed(path: str, text: str) -> dict:
    """_read_yaml of a text already read."""
    key = (os.path.realpath(path), text)
    parsed = _cached(_PARSED, key)
    if parsed is not None:
        return copy.deepcopy(parsed)
    data = _parse_yaml(text, path)
    _keep(_PARSED, key, copy.deepcopy(data), _PARSED_MAX)
    return data


def _parse_yaml(text: str, path: str) -> dict:
    loader = _LimitedLoader(text, path)
    try:
        root = loader.get_single_node()
        if root is not None and _expanded_size(root) > MAX_EXPANDED_NODES:
            raise ScenarioError(f"{path}: more than {MAX_EXPANDED_NODES} values with its aliases expanded "
                                f"({loader.aliases} aliases); scenario files hold a few hundred")
        data = loader.construct_document(root) if root is not None else None
    except yaml.MarkedYAMLError as e:
        what = " ".join(x for x in (e.problem, e.context and f"({e.context})") if x)
        raise ScenarioError(f"{_where(path, e.problem_mark)}: not valid YAML: {what}") from None
    except yaml.YAMLError as e:
        raise ScenarioError(f"{path}: not valid YAML: {' '.join(str(e).split())}") from None
    finally:
        loader.dispose()
    if data is None:
        raise ScenarioError(f"{path}: empty: a scenario file is a mapping (name, environment, object, ...)")
    if not isinstance(data, dict):
        raise ScenarioError(f"{path}: top level: {type(data).__name__}: must be a mapping")
    return data


#: How a field's expected kind reads in a message (YAML's words, not Python's).
_KIND_NAMES = {float: "a number", int: "a whole number", bool: "true or false", str: "a string", list: "a list",
               dict: "a mapping"}


def _get(d: dict, key: str, kind, path: str, where: str = "", default: Any = ...):
    fieldname = f"{where}{key}"
    if key not in d:
        if default is not ...:
            return default
        raise ScenarioError(f"{path}: {fieldname}: missing")
    value = d[key]
    kinds = kind if isinstance(kind, tuple) else (kind,)
    if float in kinds and isinstance(value, int) and not isinstance(value, bool):
        value = float(value)
    if not isinstance(value, kinds) or (isinstance(value, bool) and bool not in kinds):
        names = " or ".join(_KIND_NAMES.get(k, k.__name__) for k in kinds)
        raise ScenarioError(f"{path}: {fieldname}: {_show(value)}: must be {names}")
    return value


#: The largest values a world may have (docs/reliability.md, "Limits"): beyond them the planner's fixed
#: tolerances (1 mN of force, 1e-9 m of round-off) and float arithmetic stop meaning anything, so a
#: file that asks for more is refused, not planned with overflows.
MAX_LENGTH = 1e4  # m: a coordinate, a cable length, a radius, a goal radius
MAX_MASS = 1e5  # kg: the object, a drone
MIN_OBJECT_MASS = 1e-2  # kg: its weight 100 times the least force a contact or cable carries (1 mN)
MAX_FRICTION = 100.0
MAX_GRAVITY = 100.0  # m/s^2: about ten times the Earth's
MAX_FORCE = 1e7  # N: a drone's thrust
MAX_RATE = 1e3  # m/s, m/s^2: a drone's speed and acceleration
MAX_GOAL_RADIUS = 1000.0  # m: also a request's (the command line's --goal-radius, the planner node's)
MAX_ANGLE = 2.0 * math.pi  # rad: a pose's theta, either way (a larger one is degrees written as radians)


def angle_problem(theta: float) -> Optional[str]:
    """Why a pose's theta cannot be meant as written, or None: more than a full turn either way is an
    angle in degrees (90 for a quarter turn, which is 1.5708 rad), not a turn the planner should wrap."""
    if abs(theta) > MAX_ANGLE + 1e-9:
        return (f"theta {theta:g} is more than a full turn (2 pi = 6.2832 rad) either way: angles are in "
                f"radians ({theta:g} degrees would be {math.radians(theta):.4f})")
    return None


def _number(d, key, path, where, lo=None, lo_open=False, default: Any = ..., hi=None) -> float:
    """The number at d[key], finite, at least lo (above it with lo_open) and at most hi."""
    v = _get(d, key, float, path, where, default)
    if not math.isfinite(v):
        raise ScenarioError(f"{path}: {where}{key}: {v!r}: must be finite")
    if lo is not None and (v < lo or (lo_open and v <= lo)):
        rel = ">" if lo_open else ">="
        raise ScenarioError(f"{path}: {where}{key}: {v!r}: must be {rel} {lo}")
    if hi is not None and v > hi:
        raise ScenarioError(f"{path}: {where}{key}: {v:g}: must be at most {hi:g}")
    return v


def _name(d, path: str, where: str, taken: Sequence[str], what: str) -> str:
    """d's name: not empty, and not one of ``taken`` (the names before it): messages, pictures and the
    ROS topics and frames name shapes and drones by it."""
    name = _get(d, "name", str, path, where)
    if not name.strip():
        raise ScenarioError(f"{path}: {where}name: {name!r}: must not be empty ({what} is named by it)")
    if name in taken:
        raise ScenarioError(f"{path}: {where}name: {name!r}: given to {what} before it too (names must be "
                            f"unique: messages, pictures and the ROS topics tell them apart by it)")
    return name


def _vector(value, n: int, path: str, fieldname: str) -> np.ndarray:
    ok = isinstance(value, (list, tuple)) and len(value) == n and all(
        isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) for x in value)
    if not ok:
        raise ScenarioError(f"{path}: {fieldname}: {_show(value)}: must be a list of {n} finite numbers")
    return np.array(value, dtype=float)


def following(a: np.ndarray) -> np.ndarray:
    """Each row's successor, the last row followed by the first (np.roll(a, -1, axis=0), cheaper): the
    far end of every edge of a polygon."""
    return np.concatenate((a[1:], a[:1]))


def _polygon(value, path: str, fieldname: str) -> np.ndarray:
    """A convex polygon's vertices (either orientation) -> (k, 2) counter-clockwise.

    Refused: fewer than 3 vertices, a vertex repeated (a zero-length edge has
    no normal), zero area, a reflex corner, and a polygon that winds more than
    once (a pentagram: every corner turns the same way, the turns add up to
    4 pi instead of the 2 pi of a simple convex polygon).
    """
    if not isinstance(value, list) or len(value) < 3:
        raise ScenarioError(f"{path}: {fieldname}: {_show(value)}: must be a list of at least 3 [x, y] vertices")
    pts = np.array([_vector(v, 2, path, f"{fieldname}[{i}]") for i, v in enumerate(value)])
    far = int(np.abs(pts).max(axis=1).argmax())
    if abs(pts[far]).max() > MAX_LENGTH:
        raise ScenarioError(f"{path}: {fieldname}[{far}]: {pts[far].tolist()}: a coordinate beyond "
                            f"{MAX_LENGTH:g} m (the largest world the planner takes)")
    scale = max(1.0, float(np.abs(pts).max()))
    e = following(pts) - pts
    lengths = np.hypot(e[:, 0], e[:, 1])
    for i in np.flatnonzero(lengths <= 1e-9 * scale):
        j = (i + 1) % len(pts)
        raise ScenarioError(f"{path}: {fieldname}[{j}]: {pts[j].tolist()}: repeats vertex {i} "
                            f"(every vertex must be distinct)")
    area2 = float(np.sum(pts[:, 0] * following(pts[:, 1]) - following(pts[:, 0]) * pts[:, 1]))
    if abs(area2) < 1e-12:
        raise ScenarioError(f"{path}: {fieldname}: {_show(value)}: polygon has zero area")
    index = np.arange(len(pts))  # the vertices' places in the file
    if area2 < 0:
        pts, index = pts[::-1].copy(), index[::-1]
        e = following(pts) - pts
    nxt = following(e)
    cross = e[:, 0] * nxt[:, 1] - e[:, 1] * nxt[:, 0]
    reflex = np.flatnonzero(cross < -1e-12 * scale * scale)
    if len(reflex):
        i = int(index[(reflex[0] + 1) % len(pts)])
        raise ScenarioError(f"{path}: {fieldname}: {_show(value)}: polygon is not convex (it turns back at "
                            f"vertex {i}, {pts[(reflex[0] + 1) % len(pts)].tolist()}; {_NON_CONVEX_HINT[_is_shape(fieldname)]})")
    turning = float(np.sum(np.arctan2(cross, np.sum(e * nxt, axis=1))))
    if turning > 2 * math.pi + 1e-6:
        raise ScenarioError(f"{path}: {fieldname}: {_show(value)}: polygon crosses itself (its edges wind "
                            f"{turning / (2 * math.pi):.0f} times around; a convex polygon winds once)")
    return pts


_NON_CONVEX_HINT = {False: "a non-convex object is several convex polygons",
                    True: "a non-convex environment shape is several convex shapes"}


def _is_shape(fieldname: str) -> bool:
    """Whether a polygon's field is an environment shape's (not one of the object's polygons)."""
    return "polygons" not in fieldname


def polygon_centroid_area(poly: np.ndarray) -> Tuple[np.ndarray, float]:
    """Area centroid and area of a counter-clockwise polygon."""
    x, y = poly[:, 0], poly[:, 1]
    xn, yn = following(x), following(y)
    cross = x * yn - xn * y
    area = 0.5 * float(cross.sum())
    c = np.array([((x + xn) * cross).sum(), ((y + yn) * cross).sum()]) / (6.0 * area)
    return c, area


def polygon_second_moment(poly: np.ndarray) -> float:
    """Polar second moment of area of a counter-clockwise polygon about the origin (int r^2 dA)."""
    x, y = poly[:, 0], poly[:, 1]
    xn, yn = following(x), following(y)
    cross = x * yn - xn * y
    return float((cross * (x * x + x * xn + xn * xn + y * y + y * yn + yn * yn)).sum()) / 12.0


def _closest_on_boundary(p, poly: np.ndarray) -> np.ndarray:
    """The point of the polygon's boundary closest to p."""
    p = np.asarray(p, float)
    best, best_d = poly[0], math.inf
    for a, b in zip(poly, following(poly)):
        ab = b - a
        c = a + min(1.0, max(0.0, float(np.dot(p - a, ab) / max(float(np.dot(ab, ab)), 1e-300)))) * ab
        d = float(np.linalg.norm(c - p))
        if d < best_d:
            best, best_d = c, d
    return best


def point_in_polygon(p, poly: np.ndarray, tol: float = 0.0) -> bool:
    """True when p lies inside the convex counter-clockwise polygon, or within tol of it."""
    e = following(poly) - poly
    r = np.asarray(p, float) - poly
    cross = e[:, 0] * r[:, 1] - e[:, 1] * r[:, 0]
    return bool(np.all(cross / np.hypot(e[:, 0], e[:, 1]) >= -tol))


class HalfPlanes:
    """A convex counter-clockwise polygon as inward unit half-planes a x + b y >= c, for fast
    point tests in plain Python (the hot path tests single points against small polygons)."""

    def __init__(self, poly: np.ndarray):
        self.planes = []
        for (x0, y0), (x1, y1) in zip(poly, following(poly)):
            n = math.hypot(x1 - x0, y1 - y0)
            a, b = -(y1 - y0) / n, (x1 - x0) / n
            self.planes.append((float(a), float(b), float(a * x0 + b * y0)))
        self.lo = (float(poly[:, 0].min()), float(poly[:, 1].min()))
        self.hi = (float(poly[:, 0].max()), float(poly[:, 1].max()))
        self.vertices = [(float(x), float(y)) for x, y in poly]

    def contains(self, x: float, y: float, tol: float = 0.0) -> bool:
        """Inside, or within tol of the polygon (the same test as point_in_polygon)."""
        if not (self.lo[0] - tol <= x <= self.hi[0] + tol and self.lo[1] - tol <= y <= self.hi[1] + tol):
            return False
        return all(a * x + b * y >= c - tol for a, b, c in self.planes)

    def depth(self, x: float, y: float) -> float:
        """How deep the point is inside the polygon (to its nearest face), 0 outside."""
        return max(0.0, min(a * x + b * y - c for a, b, c in self.planes))

    def distance(self, x: float, y: float) -> float:
        """The distance from the point to the polygon (its nearest edge; 0 inside): Euclidean, also past
        a corner, where :meth:`contains`'s tolerance reaches further."""
        if self.contains(x, y):
            return 0.0
        best = math.inf
        vs = self.vertices
        for (x0, y0), (x1, y1) in zip(vs, vs[1:] + vs[:1]):
            ex, ey = x1 - x0, y1 - y0
            t = min(1.0, max(0.0, ((x - x0) * ex + (y - y0) * ey) / (ex * ex + ey * ey)))
            dx, dy = x0 + t * ex - x, y0 + t * ey - y
            best = min(best, dx * dx + dy * dy)
        return math.sqrt(best)


def _entry(data: dict, lib: dict, key: str, section: str, path: str, lib_path: str):
    value = data.get(key, ...)
    if value is ...:
        raise ScenarioError(f"{path}: {key}: missing")
    if isinstance(value, str):
        table = lib.get(section, {}) if isinstance(lib, dict) else {}
        if value not in table:
            raise ScenarioError(f"{path}: {key}: {value!r}: not defined in {lib_path} ({section}; known: "
                                f"{', '.join(sorted(table)) or 'none'})")
        return value, table[value], lib["sources"].get((section, value), lib_path), f"{section}.{value}."
    if isinstance(value, dict):
        return value.get("name", key), value, path, f"{key}."
    raise ScenarioError(f"{path}: {key}: {value!r}: must be a name or a mapping")


#: The fields each part of a scenario file may have: any other is refused (a misspelt field would
#: otherwise be silently left out).
FIELDS = {
    "": ("name", "description", "environment", "object", "drones", "bounds", "variants", "goal_radius", "gravity",
         "max_penetration"),
    "environment": ("name", "description", "shapes"),
    "shape": ("name", "friction", "vertices"),
    "object": ("name", "description", "mass", "friction", "polygons"),
    "drone": ("name", "model", "attachment", "normal", "mass", "max_thrust", "max_tilt", "cable_length", "radius",
              "max_speed", "max_acceleration"),
    "bounds": ("x", "y"),
    "variant": ("description", "start", "goal", "goal_radius", "env_modes", "require_contact", "options", "expect"),
}


def _known_fields(d: dict, part: str, path: str, where: str) -> None:
    """ScenarioError for a field that the part does not have (FIELDS)."""
    for key in d:
        if key not in FIELDS[part]:
            raise ScenarioError(f"{path}: {where}{key}: unknown field (known: {', '.join(FIELDS[part])})")


def edge_normals(poly: np.ndarray) -> np.ndarray:
    """Unit normals of a polygon's edges, (k, 2) (their sign follows the vertex order)."""
    edges = following(poly) - poly
    normals = np.stack([edges[:, 1], -edges[:, 0]], axis=1)
    return normals / np.linalg.norm(normals, axis=1)[:, None]


def sat_depth(a: np.ndarray, b: np.ndarray, axes: Optional[np.ndarray] = None) -> float:
    """Penetration depth of two convex polygons (vertices (k, 2), either orientation): the least
    overlap of their projections over the edge normals of both (separating axis theorem); negative
    when an axis separates them. ``axes``: those normals, when the caller has them."""
    if axes is None:
        axes = np.vstack([edge_normals(a), edge_normals(b)])
    pa, pb = a @ axes.T, b @ axes.T
    return float(np.minimum(pa.max(axis=0) - pb.min(axis=0), pb.max(axis=0) - pa.min(axis=0)).min())


def _one_piece(polygons: List[np.ndarray], path: str, where: str) -> None:
    """An object's polygons are one rigid piece: none overlaps another (its area, so its mass and its
    inertia, would count twice), and each touches the rest (a vertex of one on another's boundary:
    they share an edge or a part of one)."""
    for i in range(len(polygons)):
        for j in range(i):
            depth = sat_depth(polygons[i], polygons[j])
            if depth > 1e-9:
                raise ScenarioError(
                    f"{path}: {where}polygons[{i}]: overlaps polygons[{j}] by {depth:.4g} m: the overlap would "
                    f"count twice in the object's mass and inertia (cut the object into convex polygons that "
                    f"only share edges)")
    joined, todo = {0}, [0]
    while todo:
        i = todo.pop()
        for j in range(len(polygons)):
            if j not in joined and min(
                    min(float(np.linalg.norm(_closest_on_boundary(v, polygons[k]) - v)) for v in polygons[m])
                    for m, k in ((i, j), (j, i))) < 1e-6:
                joined.add(j)
                todo.append(j)
    apart = [k for k in range(len(polygons)) if k not in joined]
    if apart:
        raise ScenarioError(
            f"{path}: {where}polygons[{apart[0]}]: touches none of polygons[0] and those joined to it: an object "
            f"is one rigid piece (its polygons share edges or parts of them)")


def width(poly: np.ndarray) -> float:
    """A convex polygon's width: its least extent across, the least over its edges of its farthest
    vertex from the edge's line."""
    n = edge_normals(poly)
    gaps = poly @ n.T - np.einsum("kj,kj->k", n, poly)[None, :]  # vertex i from edge k's line
    return float(np.abs(gaps).max(axis=0).min())


def _penetration(data: dict, path: str, environment: list, obj: "ManipulableObject") -> float:
    """The file's max_penetration (default 0.01 m), below half the width of every environment shape and
    object polygon: deeper than that, a corner is nearer the far side of a shape than the side it
    went in by, and the overlap depth (separating axes) would count it from there: a thin wall could
    be passed through."""
    depth = _number(data, "max_penetration", path, "", lo=0.0, default=0.01)
    parts = [(f"environment shape {s.name!r}", s.vertices) for s in environment] + \
        [(f"object.polygons[{k}]", p) for k, p in enumerate(obj.polygons)]
    for label, poly in parts:
        wide = width(poly)
        if depth >= 0.5 * wide:
            given = "" if "max_penetration" in data else " (the default: none is given)"
            raise ScenarioError(
                f"{path}: max_penetration: {depth:g}{given}: not below half the width of {label} ({wide:.4g} m "
                f"wide): an overlap that deep is nearer its far side and would be measured from there, letting "
                f"the object pass through it (set max_penetration below {0.5 * wide:.4g} m)")
    return depth


def _build(data: dict, lib: dict, path: str, lib_path: str, variant: str) -> Scenario:
    _known_fields(data, "", path, "")
    name = _get(data, "name", str, path)
    env_name, env_data, env_path, env_where = _entry(data, lib, "environment", "environments", path, lib_path)
    _known_fields(env_data, "environment", env_path, env_where)
    shapes_data = _get(env_data, "shapes", list, env_path, env_where)
    environment = []
    for i, s in enumerate(shapes_data):
        w = f"{env_where}shapes[{i}]."
        if not isinstance(s, dict):
            raise ScenarioError(f"{env_path}: {w[:-1]}: {s!r}: must be a mapping")
        _known_fields(s, "shape", env_path, w)
        environment.append(EnvironmentShape(
            name=_name(s, env_path, w, [e.name for e in environment], "an environment shape"),
            friction=_number(s, "friction", env_path, w, lo=0.0, hi=MAX_FRICTION),
            vertices=_polygon(_get(s, "vertices", list, env_path, w), env_path, w + "vertices")))

    obj_name, obj_data, obj_path, obj_where = _entry(data, lib, "object", "objects", path, lib_path)
    _known_fields(obj_data, "object", obj_path, obj_where)
    polys = _get(obj_data, "polygons", list, obj_path, obj_where)
    if not polys:
        raise ScenarioError(f"{obj_path}: {obj_where}polygons: []: needs at least one polygon")
    polygons = [_polygon(p, obj_path, f"{obj_where}polygons[{i}]") for i, p in enumerate(polys)]
    _one_piece(polygons, obj_path, obj_where)
    cas = [polygon_centroid_area(p) for p in polygons]
    total = sum(a for _, a in cas)
    com = sum(c * a for c, a in cas) / total
    mass = _number(obj_data, "mass", obj_path, obj_where, lo=0.0, lo_open=True, hi=MAX_MASS)
    if mass < MIN_OBJECT_MASS:
        raise ScenarioError(f"{obj_path}: {obj_where}mass: {mass:g}: must be at least {MIN_OBJECT_MASS:g} kg "
                            f"(its weight at least 100 times the least force a contact or a cable carries, 1 mN)")
    second = sum(polygon_second_moment(p) for p in polygons)  # about the body origin, per unit density
    inertia = mass * (second / total - float(com @ com))
    obj = ManipulableObject(name=str(obj_name), mass=mass, polygons=polygons, com=com, inertia=inertia,
                            friction=_number(obj_data, "friction", obj_path, obj_where, lo=0.0, hi=MAX_FRICTION))

    models = lib.get("drone_models", {}) if isinstance(lib, dict) else {}
    drones_data = _get(data, "drones", list, path)
    if not drones_data:
        raise ScenarioError(f"{path}: drones: []: needs at least one drone")
    drones = []
    for i, dd in enumerate(drones_data):
        w = f"drones[{i}]."
        if not isinstance(dd, dict):
            raise ScenarioError(f"{path}: drones[{i}]: {dd!r}: must be a mapping")
        merged = dict(dd)
        dpath, dwhere = path, w
        from_model: Dict[str, Tuple[str, str]] = {}  # field -> (file, prefix) of the model that gives it
        if "model" in dd:
            model = _get(dd, "model", str, path, w)
            if model not in models:
                raise ScenarioError(f"{path}: {w}model: {model!r}: not defined in {lib_path} (drone_models; "
                                    f"known: {', '.join(sorted(models)) or 'none'})")
            model_src = (lib["sources"].get(("drone_models", model), lib_path), f"drone_models.{model}.")
            _known_fields(models[model], "drone", *model_src)
            merged = {**models[model], **dd}
            from_model = {k: model_src for k in models[model] if k not in dd}
        _known_fields(dd, "drone", path, w)

        def number(key, **limits):  # a drone's number, named where it is written: the entry or its model
            return _number(merged, key, *from_model.get(key, (path, w)), **limits)
        att = _vector(_get(merged, "attachment", list, dpath, dwhere), 2, dpath, dwhere + "attachment")
        if not any(point_in_polygon(att, p, tol=1e-6) for p in polygons):
            near = min((_closest_on_boundary(att, p) for p in polygons), key=lambda c: float(np.linalg.norm(c - att)))
            raise ScenarioError(f"{path}: {w}attachment: {att.tolist()!r}: outside the object, "
                                f"{float(np.linalg.norm(near - att)):.4g} m from its nearest point "
                                f"{np.round(near, 4).tolist()} (an attachment is on the object's boundary)")
        if any(point_in_polygon(att, p, tol=-1e-6) for p in polygons):
            raise ScenarioError(f"{path}: {w}attachment: {att.tolist()!r}: inside the object, not on its "
                                f"boundary (its cable would pass through the object)")
        normal = _vector(merged.get("normal", [0.0, -1.0]), 2, dpath, dwhere + "normal")
        if np.linalg.norm(normal) < 1e-9:
            raise ScenarioError(f"{path}: {w}normal: {normal.tolist()!r}: must be non-zero")
        unit = normal / np.linalg.norm(normal)
        if not _points_into(att, unit, polygons):
            face = _face_normal(att, polygons)
            hint = f"; did you mean {(0.0 - normal).tolist()!r}?" if _points_into(att, -unit, polygons) else \
                (f"; the face it is on points in along {(np.round(face, 6) + 0.0).tolist()!r}" if face is not None else "")
            given = "" if "normal" in merged else " (the default: none is given)"
            raise ScenarioError(
                f"{path}: {w}normal: {normal.tolist()!r}{given}: does not point into the object at its attachment "
                f"{att.tolist()!r} (it must: the cable pulls away from it){hint}")
        behind = [k for k, p in enumerate(polygons) if point_in_polygon(att - NORMAL_PROBE * unit, p, tol=-1e-9)]
        if behind:  # on a seam between the object's polygons, not on its outside
            raise ScenarioError(
                f"{path}: {w}attachment: {att.tolist()!r}: its cable, pulling along {(0.0 - unit).tolist()!r} "
                f"(away from the normal), runs into the object's polygons[{behind[0]}] (an attachment is on "
                f"the object's outside, not on a seam between its polygons)")
        drones.append(Drone(
            name=_name(merged, dpath, dwhere, [e.name for e in drones], "a drone"),
            mass=number("mass", lo=0.0, hi=MAX_MASS),
            max_thrust=number("max_thrust", lo=0.0, lo_open=True, hi=MAX_FORCE),
            max_tilt=number("max_tilt", lo=0.0, lo_open=True),
            cable_length=number("cable_length", lo=0.0, lo_open=True, hi=MAX_LENGTH),
            attachment=att, normal=normal / np.linalg.norm(normal),
            radius=number("radius", lo=0.0, lo_open=True, default=DRONE_RADIUS, hi=MAX_LENGTH),
            max_speed=number("max_speed", lo=0.0, lo_open=True, default=DEFAULT_DRONE_MAX_SPEED, hi=MAX_RATE),
            max_acceleration=number("max_acceleration", lo=0.0, lo_open=True, default=DEFAULT_DRONE_MAX_ACCELERATION,
                                    hi=MAX_RATE),
            written={k: f"{f}: {prefix}{k}" for k, (f, prefix) in from_model.items()}))
        d = drones[-1]
        if d.max_tilt > 0.5 * math.pi:
            raise ScenarioError(
                f"{d.written.get('max_tilt', path + ': ' + w + 'max_tilt')}: {d.max_tilt:g}: more than pi/2 "
                f"(1.5708) rad: the tilt is the thrust's angle from vertical, and one past horizontal pulls "
                f"the drone down")
        if d.cable_length <= d.radius:
            def given(key):  # where a value the refusal names comes from, when not from the entry itself
                return f" ({d.written[key]})" if key in d.written else ""
            raise ScenarioError(
                f"{path}: {w[:-1]}: cable_length {d.cable_length:g} m{given('cable_length')} not longer than the "
                f"radius {d.radius:g} m{given('radius')}: the drone's body would overlap the object at the hook "
                f"wherever it flies (a cable must be longer than the radius; set cable_length or radius)")

    bounds_data = _get(data, "bounds", dict, path)
    _known_fields(bounds_data, "bounds", path, "bounds.")
    bounds = {}
    for axis in ("x", "y"):
        lo_hi = _vector(_get(bounds_data, axis, list, path, "bounds."), 2, path, f"bounds.{axis}")
        if abs(lo_hi).max() > MAX_LENGTH:
            raise ScenarioError(f"{path}: bounds.{axis}: {lo_hi.tolist()!r}: a bound beyond {MAX_LENGTH:g} m "
                                f"(the largest world the planner takes)")
        if lo_hi[0] >= lo_hi[1]:
            raise ScenarioError(f"{path}: bounds.{axis}: {lo_hi.tolist()!r}: lower bound must be below upper")
        bounds[axis] = (float(lo_hi[0]), float(lo_hi[1]))

    variants = _get(data, "variants", dict, path)
    if not variants:
        raise ScenarioError(f"{path}: variants: {{}}: the file has no variants (each is a start and a goal: "
                            f"docs/scenarios.md)")
    key = next((k for k in variants if str(k) == variant), None)
    if key is None:
        raise ScenarioError(
            f"{path}: variants: {variant!r}: no such variant (known: {', '.join(str(k) for k in variants)})")
    v = variants[key]
    w = f"variants.{variant}."
    if not isinstance(v, dict):
        raise ScenarioError(f"{path}: variants.{variant}: {v!r}: must be a mapping")
    _known_fields(v, "variant", path, w)
    env_modes = tuple(_get(v, "env_modes", list, path, w, default=list(ENV_MODES)))
    if not env_modes:
        raise ScenarioError(f"{path}: {w}env_modes: []: names no mode, so no contact could do anything (never "
                            f"touching is [separate]; known: {', '.join(ENV_MODES)})")
    for m in env_modes:
        if m not in ENV_MODES:
            raise ScenarioError(f"{path}: {w}env_modes: {m!r}: unknown mode (known: {', '.join(ENV_MODES)})")
    start = _vector(_get(v, "start", list, path, w), 3, path, w + "start")
    goal = _vector(_get(v, "goal", list, path, w), 3, path, w + "goal")
    for label, q in (("start", start), ("goal", goal)):
        problem = angle_problem(q[2])
        if problem:
            raise ScenarioError(f"{path}: {w}{label}: {q.tolist()!r}: {problem}")
        if not (bounds["x"][0] <= q[0] <= bounds["x"][1] and bounds["y"][0] <= q[1] <= bounds["y"][1]):
            raise ScenarioError(f"{path}: {w}{label}: {q.tolist()!r}: outside the bounds "
                                  f"(x in {list(bounds['x'])}, y in {list(bounds['y'])})")
    options = _get(v, "options", dict, path, w, default={})
    expect = _get(v, "expect", str, path, w, default="plan")
    if expect not in EXPECT:
        raise ScenarioError(f"{path}: {w}expect: {expect!r}: unknown (known: {', '.join(EXPECT)})")
    return Scenario(
        name=name, variant=variant, description=str(v.get("description", "")).strip(),
        environment_name=str(env_name), environment=environment, obj=obj, drones=drones,
        start=start, goal=goal, bounds=bounds,
        goal_radius=_number(v, "goal_radius", path, w, lo=0.0, lo_open=True, hi=MAX_GOAL_RADIUS,
                            default=_number(data, "goal_radius", path, "", lo=0.0, lo_open=True, default=0.2,
                                            hi=MAX_GOAL_RADIUS)),
        gravity=_number(data, "gravity", path, "", lo=0.0, lo_open=True, default=9.81, hi=MAX_GRAVITY),
        max_penetration=_penetration(data, path, environment, obj),
        env_modes=env_modes, require_contact=_get(v, "require_contact", bool, path, w, default=False),
        expect=expect, source=path, options=dict(options))
