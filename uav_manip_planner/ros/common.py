"""Pieces shared by the nodes: QoS, parameter descriptors, names, the spin/shutdown loop.

No planning here: scenarios are loaded and checked by the core
(:mod:`uav_manip_planner.api`).
"""
from __future__ import annotations

import math
import os
import re
import sys
import threading
from typing import Any, Callable, List, Optional

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, ParameterType
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy


def latched_qos(depth: int = 1) -> QoSProfile:
    """Reliable, transient-local QoS keeping the last ``depth`` messages for late subscribers."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)


#: Requests a plan service keeps queued before the middleware drops new ones (docs/reliability.md).
SERVICE_QUEUE_DEPTH = 1000
#: The longest frame id a request may carry.
MAX_FRAME_ID_CHARS = 256


def service_qos(depth: int = SERVICE_QUEUE_DEPTH) -> QoSProfile:
    """Reliable, volatile QoS of the plan services: a request queue of ``depth`` (the default 10 drops
    requests that arrive while the executor is busy)."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)


def clip(text: Any, limit: int = 120) -> str:
    """``text`` as a string of at most about ``limit`` characters (the middle left out, its length said)."""
    text = str(text)
    if len(text) <= limit:
        return text
    keep = max(8, limit // 2 - 12)
    return f"{text[:keep]}...({len(text)} characters)...{text[-keep:]}"


def check_request_frame(field: str, frame_id: str) -> None:
    """ValueError for a request frame id longer than MAX_FRAME_ID_CHARS (the frame itself is checked
    against the node's by the conversions)."""
    if len(frame_id) > MAX_FRAME_ID_CHARS:
        raise ValueError(f"{field} {clip(frame_id, 40)!r}: longer than {MAX_FRAME_ID_CHARS} characters")


_FRAME_RE = re.compile(r"^[A-Za-z_][A-Za-z0-9_/]*$")


def api():
    """The core API module (imported on first use so that this layer loads without it)."""
    from .. import api as core_api  # noqa: WPS433 (lazy by design)
    return core_api


def topic_token(name: str) -> str:
    """A scenario name (drone, shape) -> a valid ROS name token: other characters become '_'."""
    from ..messages import name_token
    return name_token(name)


def unique_tokens(names) -> List[str]:
    """Names -> distinct ROS name tokens (:func:`topic_token`; a repeated token gets '_' appended)."""
    from ..messages import drone_tokens
    return drone_tokens(list(names))


def variant_str(value: Any) -> str:
    """The ``variant`` parameter (integer or string) -> the variant name the core uses."""
    if isinstance(value, bool):
        raise ValueError(f"variant {value!r} is not a variant name")
    if isinstance(value, float):
        if not value.is_integer():
            raise ValueError(f"variant {value!r} is not a variant name")
        value = int(value)
    return str(value)


def check_frame_id(frame_id: str) -> None:
    """ValueError unless ``frame_id`` is a usable frame name (not empty, no spaces, no leading '/')."""
    if isinstance(frame_id, str) and len(frame_id) > MAX_FRAME_ID_CHARS:
        raise ValueError(f"frame_id {clip(frame_id, 40)!r}: longer than {MAX_FRAME_ID_CHARS} characters")
    if not isinstance(frame_id, str) or not _FRAME_RE.match(frame_id):
        raise ValueError(f"frame_id {frame_id!r} is not a valid frame name (letters, digits, '_', '/', "
                         f"not starting with '/' or a digit)")


def check_record_dir(path: str) -> None:
    """ValueError unless ``path`` is '' or a folder that exists or can be created and takes a file
    (it is created, and a probe file written and removed: ``os.access`` says yes for /proc as root)."""
    if path == "":
        return
    from .. import files  # noqa: WPS433 - the core's file helpers
    files.check_writable_dir(path, "record_dir")


def watch_duplicate_name(node, period_s: float = 1.0, on_duplicate: Optional[Callable[[str], None]] = None):
    """Warn (log an error, and call ``on_duplicate(message)``) when another node with this node's name
    and namespace appears on the domain: services and parameter sets would then reach either at random.
    Checks the graph every ``period_s``; warns again only after the duplicate has gone. Returns the timer."""
    name, namespace = node.get_name(), node.get_namespace()
    fqn = node.get_fully_qualified_name()
    state = {"warned": False}

    def check() -> None:
        try:
            count = sum(1 for n, ns in node.get_node_names_and_namespaces() if n == name and ns == namespace)
        except Exception:  # noqa: BLE001 - the context is shutting down
            return
        if count > 1 and not state["warned"]:
            state["warned"] = True
            message = (f"another node named {fqn} runs on this domain ({count} in all): service calls and "
                       f"parameter sets reach one of them at random; start this one with another name "
                       f"(--ros-args -r __node:=NAME) or on another ROS_DOMAIN_ID")
            node.get_logger().error(message)
            if on_duplicate is not None:
                on_duplicate(message)
        elif count <= 1:
            state["warned"] = False

    return node.create_timer(period_s, check)


def check_positive(name: str, value: float) -> None:
    """ValueError unless value is a finite number > 0."""
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")


def string_descriptor(description: str, constraints: str = "", read_only: bool = False) -> ParameterDescriptor:
    """A string parameter's descriptor."""
    return ParameterDescriptor(type=ParameterType.PARAMETER_STRING, description=description,
                               additional_constraints=constraints, read_only=read_only)


def double_descriptor(description: str, lo: float, hi: float, constraints: str = "") -> ParameterDescriptor:
    """A double parameter's descriptor with the range [lo, hi]."""
    return ParameterDescriptor(type=ParameterType.PARAMETER_DOUBLE, description=description,
                               additional_constraints=constraints,
                               floating_point_range=[FloatingPointRange(from_value=float(lo), to_value=float(hi),
                                                                        step=0.0)])


def integer_descriptor(description: str, lo: int, hi: int, constraints: str = "") -> ParameterDescriptor:
    """An integer parameter's descriptor with the range [lo, hi]."""
    return ParameterDescriptor(type=ParameterType.PARAMETER_INTEGER, description=description,
                               additional_constraints=constraints,
                               integer_range=[IntegerRange(from_value=int(lo), to_value=int(hi), step=1)])


def variant_descriptor() -> ParameterDescriptor:
    """The ``variant`` parameter: a string or an integer (YAML ``variant: 1`` is an integer)."""
    return ParameterDescriptor(description="variant of the scenario (its key under 'variants:' in the YAML)",
                               additional_constraints="a variant of the scenario; integer or string",
                               dynamic_typing=True)


def run(make_node: Callable[[], Any], args=None, exit_deadline: float = 1.5,
        num_threads: Optional[int] = None) -> int:
    """Init rclpy, spin ``make_node()`` until SIGINT/SIGTERM, then stop it within ``exit_deadline`` s
    of the signal.

    The executor spins in a thread; the main thread owns the signals (rclpy's
    own handlers are not installed), so a signal is seen at once whatever the
    executor threads do. The node's ``stop()`` (if any) is then called, the
    executor shut down and the context with it; a watchdog started at the
    signal makes the process exit with code 0 after ``exit_deadline`` seconds
    even if a thread hangs. Returns the exit code: 0 after a signal, 1 when
    the node could not be created or the executor stopped by itself (an
    exception in it, e.g. MemoryError).
    """
    import signal

    import rclpy
    from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor
    from rclpy.signals import SignalHandlerOptions

    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    try:
        node = make_node()
    except Exception as exc:  # noqa: BLE001 - a bad parameter or scenario: say why and exit 1
        sys.stderr.write(f"error: {type(exc).__name__}: {exc}\n")
        rclpy.try_shutdown()
        return 1
    executor = MultiThreadedExecutor(num_threads=num_threads or 4)
    executor.add_node(node)
    stop, signalled = threading.Event(), threading.Event()
    crashed: List[BaseException] = []

    def on_signal(signum, frame) -> None:
        signalled.set()
        stop.set()

    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, on_signal)

    def spin() -> None:
        try:
            executor.spin()
        except ExternalShutdownException:
            pass
        except BaseException as exc:  # noqa: BLE001 - reported below; exit code 1
            if not signalled.is_set():
                crashed.append(exc)
        finally:
            stop.set()

    spinner = threading.Thread(target=spin, name="executor", daemon=True)
    spinner.start()
    while not stop.wait(0.05):
        pass

    def _force_exit() -> None:  # pragma: no cover - only when a thread hangs
        sys.stderr.write("shutdown took too long: forced exit\n")
        sys.stderr.flush()
        os._exit(0)

    watchdog = threading.Timer(exit_deadline, _force_exit)
    watchdog.daemon = True
    watchdog.start()
    try:
        if hasattr(node, "stop"):
            node.stop()
        executor.shutdown(timeout_sec=0.5)
        node.destroy_node()
    finally:
        rclpy.try_shutdown()
        spinner.join(0.5)
        watchdog.cancel()
    if crashed:
        exc = crashed[0]
        sys.stderr.write(f"error: the executor stopped: {type(exc).__name__}: {clip(exc, 300)}\n")
        return 1
    return 0
