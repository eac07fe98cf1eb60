"""ROS 2 message definitions without rclpy: ros2msg schema texts, type hashes and CDR encoders.

The ``.msg`` texts are read from the installed interface packages
(``<prefix>/share/<pkg>/msg/<Type>.msg``: the ``ros-jazzy-*-msgs`` wheels of
the venv, a sourced workspace, ``/opt/ros/jazzy``), then from the
definitions this package carries for interfaces that have no wheel
(``interfaces/share/tf2_msgs``). The recorder writes these schemas into the
MCAP, the live view advertises them, and ``ros/conversions.py`` turns a
message dict into an rclpy message through the same CDR bytes.
"""
from __future__ import annotations

import functools
import json
import os
import re
import sys
from typing import Any, Callable, List, Optional, Tuple

ROS_DISTRO = "jazzy"

#: Interface definitions carried by this package (types not on the package index).
BUNDLED_PREFIX = os.path.join(os.path.dirname(os.path.abspath(__file__)), "interfaces")

PRIMITIVE_TYPES = frozenset([
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16",
    "int32", "uint32", "int64", "uint64", "string", "wstring"])


class InterfaceError(RuntimeError):
    """A message type whose definition cannot be found or encoded; the message says which and where."""


def interface_prefixes() -> List[str]:
    """Install prefixes searched for ``share/<pkg>/msg/<Type>.msg``, in order.

    ``AMENT_PREFIX_PATH`` entries first, then this Python's prefix (the venv,
    where the ``ros-jazzy-*-msgs`` wheels put their share/ directories), then
    ``/opt/ros/jazzy``, then this package's own definitions.
    """
    prefixes: List[str] = []
    for entry in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        if entry:
            prefixes.append(entry)
    prefixes += [sys.prefix, sys.base_prefix, "/opt/ros/" + ROS_DISTRO, BUNDLED_PREFIX]
    seen, out = set(), []
    for p in prefixes:
        if p not in seen:
            seen.add(p)
            out.append(p)
    return out


def split_type(type_name: str) -> Tuple[str, str]:
    """'pkg/msg/Type' or 'pkg/Type' -> ('pkg', 'Type')."""
    parts = type_name.split("/")
    if len(parts) == 3 and parts[1] == "msg":
        return parts[0], parts[2]
    if len(parts) == 2:
        return parts[0], parts[1]
    raise InterfaceError(f"not a message type name: {type_name!r} (want pkg/msg/Type)")


def _interface_file(pkg: str, name: str, ext: str) -> Optional[str]:
    for prefix in interface_prefixes():
        path = os.path.join(prefix, "share", pkg, "msg", name + ext)
        if os.path.isfile(path):
            return path
    return None


@functools.lru_cache(maxsize=None)
def _msg_text(pkg: str, name: str) -> str:
    path = _interface_file(pkg, name, ".msg")
    if path is None:
        raise InterfaceError(
            f"message definition {pkg}/msg/{name}.msg not found under share/{pkg}/msg/ of "
            f"{os.pathsep.join(interface_prefixes())}: install the ROS 2 interface package "
            f"'{pkg}' (pip: ros-jazzy-common-interfaces) or set AMENT_PREFIX_PATH")
    with open(path, "r", encoding="utf-8") as f:
        return f.read()


def _msg_dependencies(pkg: str, text: str) -> List[str]:
    """Sorted 'pkg/Type' names of the non-primitive field types of a .msg text."""
    deps = set()
    for raw in text.splitlines():
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        tokens = line.split()
        if len(tokens) < 2:
            continue
        field_type, field_name = tokens[0], tokens[1]
        if "=" in field_name or (len(tokens) > 2 and tokens[2].startswith("=")):
            continue  # a constant
        base = re.sub(r"\[.*\]$", "", field_type)
        base = re.sub(r"<=\d+$", "", base)
        if base in PRIMITIVE_TYPES:
            continue
        if "/" in base:
            dpkg, dname = split_type(base)
        elif base == "Header":
            dpkg, dname = "std_msgs", "Header"
        else:
            dpkg, dname = pkg, base
        deps.add(f"{dpkg}/{dname}")
    return sorted(deps)


@functools.lru_cache(maxsize=None)
def schema_text(type_name: str) -> str:
    """Full ros2msg text of a message type, with its dependencies, as rosbag2 writes it.

    The root type's .msg text, then for each dependency not yet written
    (depth first, sorted per type) a separator of 80 '=' characters, a line
    ``MSG: pkg/Type`` and that type's .msg text. Raises InterfaceError naming
    the missing .msg file when a definition is not installed.
    """
    pkg, name = split_type(type_name)
    seen = set()

    def append(dpkg: str, dname: str) -> str:
        text = _msg_text(dpkg, dname)
        out = text
        for dep in _msg_dependencies(dpkg, text):
            if dep in seen:
                continue
            seen.add(dep)
            sub_pkg, sub_name = dep.split("/")
            if not out.endswith("\n"):
                out += "\n"
            out += "=" * 80 + "\n" + f"MSG: {dep}\n" + append(sub_pkg, sub_name)
        return out

    return append(pkg, name)


@functools.lru_cache(maxsize=None)
def type_hash(type_name: str) -> str:
    """The RIHS01 type description hash of a message type ('' if its .json is not installed)."""
    pkg, name = split_type(type_name)
    path = _interface_file(pkg, name, ".json")
    if path is None:
        return ""
    try:
        with open(path, "r", encoding="utf-8") as f:
            data = json.load(f)
        full = f"{pkg}/msg/{name}"
        for entry in data.get("type_hashes", []):
            if entry.get("type_name") == full:
                return str(entry.get("hash_string", ""))
    except (OSError, ValueError):
        return ""
    return ""


@functools.lru_cache(maxsize=None)
def cdr_encoder(type_name: str) -> Callable[[Any], bytes]:
    """A function encoding a message dict of ``type_name`` to CDR bytes (mcap_ros2, byte-stable)."""
    # serialize_dynamic is mcap_ros2's schema-driven CDR encoder (the one its Writer uses).
    from mcap_ros2._dynamic import serialize_dynamic

    encoders = serialize_dynamic(type_name, schema_text(type_name))
    if type_name not in encoders:
        raise InterfaceError(f"cannot build a CDR encoder for {type_name}")
    return encoders[type_name]


def clear_caches() -> None:
    """Forget every definition read so far (after the search path changed)."""
    for cache in (_msg_text, schema_text, type_hash, cdr_encoder):
        cache.cache_clear()
