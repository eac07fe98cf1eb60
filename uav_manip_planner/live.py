"""Live view of a planning run over the Foxglove WebSocket protocol (foxglove-sdk).

``LiveView`` starts a Foxglove SDK WebSocket server on 127.0.0.1 and
advertises the same topics, ROS 2 types, ros2msg schemas and CDR messages as
the MCAP log and the planner node (``messages.py`` builds every message;
this module only sends them). Open it in Foxglove with *Open connection -> Foxglove WebSocket ->
ws://127.0.0.1:PORT* (the SDK server speaks the ``foxglove.sdk.v1``
subprotocol of the current Foxglove app).

- ``publish_scenario(scenario)`` / ``publish_environment(...)``: the scene
  before any plan exists;
- ``publish_tree(tree)``: the search tree "as the plan is found", cheap enough
  to call from the planner's progress callback (the latest tree is sent by a
  background thread at most every ``min_interval_s``);
- ``publish_progress(nodes, sampled, min_goal_distance)``: a status line
  while planning;
- ``publish_plan(document, tree)``: the paths, status and tree, then the
  waypoints played back in real time, ``step_s`` per waypoint, looping.

Latched topics (environment, paths, tree, status) are sent again when a
client subscribes, so a client that connects late still sees them.
"""
from __future__ import annotations

import socket
import threading
import time
from typing import Any, Callable, Dict, List, Optional, Sequence

from . import interfaces, messages, recorder
from .messages import OutMessage, TopicInfo


def _now_ns() -> int:
    return time.time_ns()


class LivePortError(ValueError):
    """The live view cannot listen on the port asked for (out of range, or in use)."""


def check_port(port: Any, host: str = "127.0.0.1") -> int:
    """The TCP port as an int; LivePortError unless it is in 0..65535 (0: any free port) and free on host."""
    if isinstance(port, bool) or not isinstance(port, int) or not 0 <= port <= 65535:
        raise LivePortError(f"port {port!r}: must be an integer in 0..65535 (0: any free port)")
    if port == 0:
        return 0
    probe = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    try:
        probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)  # as the server binds
        probe.bind((host, port))
    except OSError as e:
        raise LivePortError(f"port {port}: cannot listen on {host}:{port}: {e.strerror}") from None
    finally:
        probe.close()
    return port


class LiveView:
    """A Foxglove WebSocket server showing one planning session.

    ``port`` 0 picks a free port (see ``self.port``); a port out of range
    or in use raises :class:`LivePortError`. Use as a context manager or
    call ``close()``; the server then stops and frees the port.
    """

    def __init__(self, port: int = 8765, host: str = "127.0.0.1", *, frame_id: str = messages.DEFAULT_FRAME_ID,
                 step_s: float = 0.5, loop: bool = True, min_interval_s: float = 0.25,
                 name: str = "uav_manip_planner", prefix: str = messages.DEFAULT_PREFIX) -> None:
        import foxglove

        if not step_s > 0.0:
            raise ValueError(f"step_s must be positive, got {step_s}")
        self.frame_id = frame_id
        self.step_s = float(step_s)
        self.loop = bool(loop)
        self.min_interval_s = float(min_interval_s)
        self.prefix = prefix
        self._tree_topic = messages.topic(messages.TREE_MARKERS, prefix)
        self._status_topic = messages.topic(messages.STATUS, prefix)
        self._foxglove = foxglove
        self._host = host
        self._lock = threading.Lock()
        self._wake = threading.Event()
        self._stop = threading.Event()
        self._channels: Dict[str, Any] = {}
        self._topics: Dict[str, TopicInfo] = {}
        self._latched: Dict[str, OutMessage] = {}
        self._resend_latched = False
        self._pending: Dict[str, OutMessage] = {}
        self._last_sent: Dict[str, float] = {}
        self._plan: Optional[Dict[str, Any]] = None
        self._plan_tree: Optional[Dict[str, Any]] = None
        self._plan_version = 0
        self._closed = False
        self._context = foxglove.Context()
        for t in messages.topics_of(None, prefix):
            self._ensure_channel(t)
        check_port(port, host)
        try:
            self._server = foxglove.start_server(name=name, host=host, port=int(port), context=self._context,
                                                 server_listener=_Listener(self))
        except (RuntimeError, OverflowError) as e:  # taken between the check and the bind
            raise LivePortError(f"port {port}: cannot listen on {host}:{port}: {e}") from None
        self._thread = threading.Thread(target=self._run, name="uav_manip_planner-live", daemon=True)
        self._thread.start()

    # ---------------------------------------------------------------- public API

    @property
    def port(self) -> int:
        """The TCP port the server listens on."""
        return int(self._server.port)

    @property
    def url(self) -> str:
        """ws:// URL to open in Foxglove."""
        return f"ws://127.0.0.1:{self.port}"

    def publish_environment(self, environment: Sequence[Any], object_polygons: Optional[Sequence[Any]] = None,
                            start: Optional[Sequence[float]] = None, goal: Optional[Sequence[float]] = None,
                            goal_radius: Optional[float] = None) -> None:
        """Send the environment markers (document dicts or scenario.EnvironmentShape objects)."""
        t = _now_ns()
        msg = messages.environment_markers(environment, self.frame_id, t, object_polygons=object_polygons,
                                           start=_tolist(start), goal=_tolist(goal), goal_radius=goal_radius)
        self._send(OutMessage(messages.topic(messages.ENVIRONMENT, self.prefix), messages.MARKER_ARRAY, t, msg))

    def publish_scenario(self, scenario: Any) -> None:
        """Send the environment, start and goal of a ``scenario.Scenario``."""
        self.publish_environment(scenario.environment, object_polygons=list(scenario.obj.polygons),
                                 start=scenario.start, goal=scenario.goal,
                                 goal_radius=getattr(scenario, "goal_radius", None))

    def publish_tree(self, tree: Optional[Dict[str, Any]], force: bool = False) -> None:
        """Queue the tree markers of a tree JSON (docs/api.md); sent at most every ``min_interval_s``.

        Non-blocking: the message is built and sent by the view's thread, so
        the tree's node list is copied here. ``force`` sends it now.
        """
        snapshot = None if tree is None else dict(tree, nodes=list(tree.get("nodes", [])),
                                                  path=list(tree.get("path", [])))
        if force:
            self._send_tree(snapshot)
            return
        with self._lock:
            self._pending_tree = snapshot
            self._has_pending_tree = True
        self._wake.set()

    def publish_progress(self, nodes: int, sampled: int, min_goal_distance: float) -> None:
        """Queue a status "planning" line (level OK) with the planner's progress numbers."""
        t = _now_ns()
        status = {"level": messages.DIAG_OK, "name": "uav_manip_planner: plan",
                  "message": f"planning: {int(nodes)} nodes, {int(sampled)} sampled, "
                             f"min goal distance {float(min_goal_distance):.3f}",
                  "hardware_id": "", "values": [
                      {"key": "tree_nodes", "value": str(int(nodes))},
                      {"key": "sampled_nodes", "value": str(int(sampled))},
                      {"key": "min_goal_distance", "value": repr(float(min_goal_distance))}]}
        with self._lock:
            self._pending[self._status_topic] = OutMessage(self._status_topic, messages.DIAGNOSTIC_STATUS, t, status)
        self._wake.set()

    def publish_plan(self, document: Dict[str, Any], tree: Optional[Dict[str, Any]] = None) -> None:
        """Show a finished plan: latched topics now, then the waypoints played back (looping).

        Raises messages.MessageError on a malformed document (nothing is sent then).
        """
        messages.plan_messages(document, tree, step_s=self.step_s, frame_id=self.frame_id,
                               start_ns=_now_ns(), prefix=self.prefix)  # validates before anything changes
        for t in messages.topics_of(document, self.prefix):
            self._ensure_channel(t)
        with self._lock:
            self._plan = document
            self._plan_tree = tree
            self._plan_version += 1
            self._has_pending_tree = False
            self._pending.pop(self._status_topic, None)
        self._wake.set()

    def progress_hook(self, tree_fn: Optional[Callable[[], Optional[Dict[str, Any]]]] = None
                      ) -> Callable[[int, int, float], None]:
        """A planner ``progress(nodes, sampled, min_goal_distance)`` callback feeding this view.

        Each call queues a progress status; with ``tree_fn`` (returning the
        current tree JSON) it also queues the tree, so the tree grows live.
        ``tree_fn`` is called at most every ``min_interval_s``.
        """
        last = [-1e9]

        def hook(nodes: int, sampled: int, min_goal_distance: float) -> None:
            self.publish_progress(nodes, sampled, min_goal_distance)
            if tree_fn is not None:
                now = time.monotonic()
                if now - last[0] >= self.min_interval_s:
                    last[0] = now
                    self.publish_tree(tree_fn())

        return hook

    def wait_and_close(self, timeout_s: Optional[float] = None) -> None:
        """Keep serving (the plan loops) until Ctrl-C or ``timeout_s``, then close."""
        try:
            # short waits: a SIGINT delivered to one of the server's threads is only acted on
            # when the main thread runs Python code again
            deadline = None if timeout_s is None else time.monotonic() + float(timeout_s)
            while not self._stop.wait(0.2):
                if deadline is not None and time.monotonic() >= deadline:
                    break
        except KeyboardInterrupt:
            pass
        finally:
            self.close()

    def close(self) -> None:
        """Stop the playback thread and the server (idempotent)."""
        if self._closed:
            return
        self._closed = True
        self._stop.set()
        self._wake.set()
        self._thread.join(timeout=5.0)
        port = self.port
        try:
            self._server.stop()
            _wait_port_released(self._host, port)
        finally:
            for ch in self._channels.values():
                try:
                    ch.close()
                except Exception:  # noqa: BLE001 - closing is best effort
                    pass

    def __enter__(self) -> "LiveView":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    # ---------------------------------------------------------------- internals

    _pending_tree: Optional[Dict[str, Any]] = None
    _has_pending_tree = False

    def _ensure_channel(self, t: TopicInfo) -> None:
        with self._lock:
            if t.topic in self._channels:
                return
            foxglove = self._foxglove
            schema = foxglove.Schema(name=t.schema, encoding="ros2msg",
                                     data=interfaces.schema_text(t.schema).encode("utf-8"))
            self._channels[t.topic] = foxglove.Channel(
                t.topic, schema=schema, message_encoding="cdr", context=self._context,
                metadata={"offered_qos_profiles": recorder.offered_qos_yaml(t.latched)})
            self._topics[t.topic] = t

    def _send(self, m: OutMessage) -> None:
        data = interfaces.cdr_encoder(m.schema)(m.message)
        with self._lock:
            channel = self._channels.get(m.topic)
            info = self._topics.get(m.topic)
            if info is not None and info.latched:
                self._latched[m.topic] = m
        if channel is None:
            raise messages.MessageError(f"live view: no channel for {m.topic}")
        channel.log(data, log_time=m.time_ns)

    def _send_tree(self, tree: Optional[Dict[str, Any]]) -> None:
        t = _now_ns()
        for m in messages.tree_messages(tree, self.frame_id, t, self.prefix):
            self._send(m)
        self._last_sent[self._tree_topic] = time.monotonic()

    def _request_latched(self) -> None:
        with self._lock:
            self._resend_latched = True
        self._wake.set()

    def _flush_pending(self) -> None:
        """Send the queued tree and status if their interval has passed."""
        now = time.monotonic()
        with self._lock:
            since_tree = now - self._last_sent.get(self._tree_topic, -1e9)
            tree_due = self._has_pending_tree and since_tree >= self.min_interval_s
            tree = self._pending_tree if tree_due else None
            if tree_due:
                self._has_pending_tree = False
            status = self._pending.get(self._status_topic)
            since_status = now - self._last_sent.get(self._status_topic, -1e9)
            status_due = status is not None and since_status >= self.min_interval_s
            if status_due:
                self._pending.pop(self._status_topic, None)
            resend = self._resend_latched
            self._resend_latched = False
            latched = list(self._latched.values()) if resend else []
        if tree_due:
            self._send_tree(tree)
        if status_due:
            self._send(status)
            self._last_sent[self._status_topic] = now
        t = _now_ns()
        for m in latched:
            self._send(_restamped(m, t, self.frame_id))

    def _run(self) -> None:
        """Background loop: queued tree/status, latched re-sends, plan playback (looping)."""
        queue: List[OutMessage] = []
        version = 0
        while not self._stop.is_set():
            try:
                with self._lock:
                    document, tree, current = self._plan, self._plan_tree, self._plan_version
                if document is not None and (current != version or (not queue and self.loop)):
                    version = current
                    queue = messages.plan_messages(document, tree, step_s=self.step_s, frame_id=self.frame_id,
                                                   start_ns=_now_ns(), prefix=self.prefix)
                self._flush_pending()
                while queue and queue[0].time_ns <= _now_ns():
                    self._send(queue.pop(0))
                if queue:
                    timeout = max(0.0, (queue[0].time_ns - _now_ns()) / 1e9)
                elif document is not None and self.loop:
                    timeout = self.step_s  # hold the last waypoint one step, then start again
                else:
                    timeout = 1.0
                if self._has_pending_tree or self._pending:
                    timeout = min(timeout, self.min_interval_s)
                self._wake.wait(timeout)
                self._wake.clear()
            except Exception as e:  # noqa: BLE001 - keep the view alive, drop the failing plan
                print(f"uav_manip_planner live view: {type(e).__name__}: {e}")
                queue = []
                with self._lock:
                    self._plan = None
                self._stop.wait(self.min_interval_s)


def _wait_port_released(host: str, port: int, timeout_s: float = 3.0) -> bool:
    """Wait until nothing listens on host:port any more (the SDK's stop() returns before that)."""
    deadline = time.monotonic() + timeout_s
    while True:
        probe = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            probe.bind((host, port))
            return True
        except OSError:
            if time.monotonic() > deadline:
                return False
            time.sleep(0.02)
        finally:
            probe.close()


def _tolist(x: Any) -> Optional[List[float]]:
    if x is None:
        return None
    return [float(v) for v in x]


def _restamped(m: OutMessage, time_ns: int, frame_id: str) -> OutMessage:
    """A latched message with its header (and marker header) stamps moved to ``time_ns``."""
    msg = _restamp(m.message, messages.stamp(time_ns))
    return OutMessage(m.topic, m.schema, time_ns, msg)


def _restamp(value: Any, new_stamp: Dict[str, int]) -> Any:
    if isinstance(value, dict):
        out = {}
        for k, v in value.items():
            if k == "header" and isinstance(v, dict) and "stamp" in v:
                out[k] = dict(v, stamp=dict(new_stamp))
            elif k == "poses":
                out[k] = v  # path poses keep their own times
            else:
                out[k] = _restamp(v, new_stamp)
        return out
    if isinstance(value, list):
        return [_restamp(v, new_stamp) for v in value]
    return value


class _Listener:
    """foxglove ServerListener: a new subscription to a latched topic re-sends the latched messages."""

    def __init__(self, view: LiveView) -> None:
        self._view = view

    def on_subscribe(self, client: Any, channel: Any) -> None:
        info = self._view._topics.get(channel.topic)
        if info is not None and info.latched:
            self._view._request_latched()

    def on_unsubscribe(self, client: Any, channel: Any) -> None:
        return None


def serve_live(port: int = 8765, host: str = "127.0.0.1", **options: Any) -> LiveView:
    """Start a ``LiveView`` on ``host:port`` (0: a free port) and return it; ``options`` go to LiveView."""
    return LiveView(port=port, host=host, **options)
