"""The planner's topics on the ROS graph, published from :mod:`uav_manip_planner.messages`.

Every message is built once as a dict by ``messages.plan_messages`` (the
same list the node's MCAP records), encoded to CDR by
:mod:`uav_manip_planner.interfaces` and published as those bytes
(``Publisher.publish(bytes)``): the live topics and the recording carry the
same names, types and content. ``to_ros`` turns one into an rclpy message
(for a service answer).

``PlanTopics`` owns a publisher per topic of ``messages.topics_of`` (latched
topics transient local, depth 1; the others volatile), and plays the
per-waypoint messages (object pose, state markers, thrusts, ``/tf``) at their
stamps: waypoint k at ``t0 + time_k``, so RViz and Foxglove follow the object
and the drones in real time once a plan is answered. A new plan stops the
playback of the previous one. Types whose Python package is missing (e.g.
``tf2_msgs`` with the PyPI wheels only) are skipped, and said so once in the
log; their messages are still in the MCAP.
"""
from __future__ import annotations

import importlib
import threading
import time
from typing import Any, Dict, Iterable, List, Optional, Sequence

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message

from .. import interfaces, messages
from ..messages import OutMessage, TopicInfo


def message_class(type_name: str):
    """The rclpy message class of 'pkg/msg/Type'; ImportError if its package is not installed."""
    pkg, name = interfaces.split_type(type_name)
    try:
        return getattr(importlib.import_module(f"{pkg}.msg"), name)
    except AttributeError:
        raise ImportError(f"{pkg}.msg has no message {name}") from None


def importable(type_name: str) -> bool:
    """Whether the message type's Python package is installed."""
    try:
        message_class(type_name)
        return True
    except ImportError:
        return False


def serialize(m: OutMessage) -> bytes:
    """The CDR bytes of a message (those the MCAP stores)."""
    return interfaces.cdr_encoder(m.schema)(m.message)


def from_dict(type_name: str, message: Dict[str, Any]):
    """The rclpy message of a message dict of ``type_name`` (decoded from its CDR bytes)."""
    return deserialize_message(interfaces.cdr_encoder(type_name)(message), message_class(type_name))


def to_ros(m: OutMessage):
    """The rclpy message of an OutMessage."""
    return from_dict(m.schema, m.message)


def qos(info: TopicInfo) -> QoSProfile:
    """Transient local, depth 1 for a latched topic; volatile, depth 10 otherwise (both reliable)."""
    if info.latched:
        return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.TRANSIENT_LOCAL)
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)


class PlanTopics:
    """Publishers of the planner's topics and the real-time playback of a plan's waypoints.

    ``prefix`` is the node's fully qualified name; ``exclude`` names topics
    another part of the node publishes itself (its status).
    """

    def __init__(self, node: Any, prefix: str, exclude: Iterable[str] = ()) -> None:
        self._node = node
        self.prefix = prefix
        self._exclude = set(exclude)
        self._pubs: Dict[str, Any] = {}
        self._infos: Dict[str, TopicInfo] = {}
        self._missing: set = set()
        self._lock = threading.Lock()
        self._generation = 0
        self._stop = threading.Event()
        self._player: Optional[threading.Thread] = None
        self.sync([])

    @property
    def topics(self) -> List[TopicInfo]:
        """The topics published (excluded and unavailable types left out)."""
        with self._lock:
            return list(self._infos.values())

    def sync(self, drone_names: Sequence[str]) -> None:
        """Publishers for every topic of a run with these drones (others' drone topics are removed)."""
        wanted = [t for t in messages.topics_of({"drones": [{"name": n} for n in drone_names]}, self.prefix)
                  if t.topic not in self._exclude]
        with self._lock:
            names = {t.topic for t in wanted}
            for topic in [t for t in self._pubs if t not in names]:
                self._node.destroy_publisher(self._pubs.pop(topic))
                self._infos.pop(topic, None)
            for t in wanted:
                if t.topic in self._pubs:
                    continue
                try:
                    cls = message_class(t.schema)
                except ImportError as exc:
                    if t.schema not in self._missing:
                        self._missing.add(t.schema)
                        self._node.get_logger().info(
                            f"{t.schema} not installed ({exc}): {t.topic} is only in the MCAP logs")
                    continue
                self._pubs[t.topic] = self._node.create_publisher(cls, t.topic, qos(t))
                self._infos[t.topic] = t

    def publish(self, msgs: Sequence[OutMessage]) -> None:
        """Publish the latched messages now; play the others at their stamps (node clock), replacing any playback."""
        with self._lock:
            self._generation += 1
            generation = self._generation
            latched = [m for m in msgs if m.topic in self._infos and self._infos[m.topic].latched]
            timed = [m for m in msgs if m.topic in self._infos and not self._infos[m.topic].latched]
        for m in latched:
            self._send(m)
        if timed:
            player = threading.Thread(target=self._play, args=(timed, generation), name="plan-playback",
                                      daemon=True)
            self._player = player
            player.start()

    def close(self, timeout: float = 0.5) -> None:
        """Stop the playback."""
        self._stop.set()
        player = self._player
        if player is not None:
            player.join(timeout)

    def _send(self, m: OutMessage) -> None:
        pub = self._pubs.get(m.topic)
        if pub is None or self._stop.is_set():
            return
        try:
            pub.publish(serialize(m))
        except Exception:  # noqa: BLE001 - the context may be shutting down
            pass

    def _play(self, timed: List[OutMessage], generation: int) -> None:
        for m in timed:
            while True:
                if self._stop.is_set() or generation != self._generation:
                    return
                wait = (m.time_ns - self._now_ns()) / 1e9
                if wait <= 0.0:
                    break
                self._stop.wait(min(wait, 0.1))
            self._send(m)

    def _now_ns(self) -> int:
        try:
            return self._node.get_clock().now().nanoseconds
        except Exception:  # noqa: BLE001 - destroyed at shutdown
            return time.time_ns()
