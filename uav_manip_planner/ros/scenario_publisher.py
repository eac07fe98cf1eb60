"""Node ``scenario_publisher``: the scenario as latched topics, for Foxglove/RViz and for clients.

Topics (all transient local, ``~`` = ``/scenario_publisher``):

- ``~/environment/<shape>`` (``geometry_msgs/PolygonStamped``): one per
  environment shape (name made a valid ROS name token);
- ``~/environment_markers`` (``visualization_msgs/MarkerArray``): every shape
  filled with a colour by its friction (light blue mu = 0 to brick red
  mu >= 1), its outline, and a text label "name mu=..." (the planner's
  environment markers, :mod:`uav_manip_planner.messages`);
- ``~/start``, ``~/goal`` (``geometry_msgs/PoseStamped``): the variant's
  object poses;
- ``~/object_markers``: the object's outline at start (blue) and goal (green);
- ``~/drone_markers``: each drone drawn schematically at the start pose, a
  cable length straight above its attachment point, with its name, max
  thrust and cable length. (The planned drone positions are the planner
  node's ``~/<drone>/path``.)

Parameters: ``scenario``, ``variant``, ``frame_id`` (as the planner node).
Changing them republishes everything.
"""
from __future__ import annotations

import sys
import threading
from typing import Any, Dict

from geometry_msgs.msg import PolygonStamped, PoseStamped
from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from visualization_msgs.msg import MarkerArray

from .. import messages
from . import common, conversions as cv
from .topics import from_dict

NODE_NAME = "scenario_publisher"


class ScenarioPublisher(Node):
    """Publishes one scenario variant; see the module docstring."""

    def __init__(self, **kwargs) -> None:
        super().__init__(NODE_NAME, **kwargs)
        self._lock = threading.Lock()
        self.declare_parameter("scenario", "square_on_surface", common.string_descriptor(
            "scenario: a name in the installed scenarios/ or a path to a YAML", "an existing scenario"))
        self.declare_parameter("variant", "1", common.variant_descriptor())
        self.declare_parameter("frame_id", "world", common.string_descriptor("frame of every published message",
                                                                            "a valid frame name"))
        self._values = {n: self.get_parameter(n).value for n in ("scenario", "variant", "frame_id")}
        self._scenario = self._load(self._values)
        self._pending = None
        latched = common.latched_qos()
        self._env_markers = self.create_publisher(MarkerArray, "~/environment_markers", latched)
        self._object_markers = self.create_publisher(MarkerArray, "~/object_markers", latched)
        self._drone_markers = self.create_publisher(MarkerArray, "~/drone_markers", latched)
        self._start = self.create_publisher(PoseStamped, "~/start", latched)
        self._goal = self.create_publisher(PoseStamped, "~/goal", latched)
        self._shapes: Dict[str, Any] = {}
        self.add_on_set_parameters_callback(self._on_set)
        self.add_post_set_parameters_callback(self._post_set)
        self._name_watch = common.watch_duplicate_name(self)
        self.publish_all()

    @staticmethod
    def _load(values: Dict[str, Any]):
        common.check_frame_id(values["frame_id"])
        variant = common.variant_str(values["variant"])
        try:
            return common.api().load_scenario(str(values["scenario"]), variant)
        except (ValueError, OSError) as exc:
            raise ValueError(f"scenario {values['scenario']!r} variant {variant!r}: {exc}") from None

    def _on_set(self, params) -> SetParametersResult:
        values = dict(self._values)
        changed = {p.name for p in params if p.name in values}
        for p in params:
            if p.name in values:
                values[p.name] = p.value
        try:
            scenario = self._load(values)
        except Exception as exc:  # noqa: BLE001 - a bad value; or a bug, which must not stop the executor
            reason = " ".join(str(exc).split()) if isinstance(exc, ValueError) else \
                f"internal error while checking the parameters: {type(exc).__name__}: {common.clip(exc, 200)}"
            if len(changed & {"scenario", "variant"}) == 1 and "no such variant" in reason:
                reason += " (to change both, set 'scenario' and 'variant' in one set_parameters_atomically call)"
            return SetParametersResult(successful=False, reason=reason)
        self._pending = (values, scenario)
        return SetParametersResult(successful=True)

    def _post_set(self, params) -> None:
        if self._pending is not None:
            (self._values, self._scenario), self._pending = self._pending, None
            self.publish_all()

    def publish_all(self) -> None:
        """Publish every topic for the current scenario, frame and a stamp of now."""
        with self._lock:
            sc, frame = self._scenario, self._values["frame_id"]
            stamp = self.get_clock().now().nanoseconds
            tokens = common.unique_tokens(shape.name for shape in sc.environment)
            for shape, tok in zip(sc.environment, tokens):
                if tok not in self._shapes:
                    self._shapes[tok] = self.create_publisher(PolygonStamped, f"~/environment/{tok}",
                                                              common.latched_qos())
                self._shapes[tok].publish(cv.polygon_stamped_to_msg(shape.vertices, frame, stamp))
            for tok in [t for t in self._shapes if t not in tokens]:
                self.destroy_publisher(self._shapes.pop(tok))
            markers = {self._env_markers: messages.environment_markers(sc.environment, frame, stamp),
                       self._object_markers: messages.start_goal_markers(sc, frame, stamp),
                       self._drone_markers: messages.scenario_drone_markers(sc, frame, stamp)}
            for pub, msg in markers.items():
                pub.publish(from_dict(messages.MARKER_ARRAY, msg))
            self._start.publish(cv.pose_stamped_to_msg(sc.start, frame, stamp))
            self._goal.publish(cv.pose_stamped_to_msg(sc.goal, frame, stamp))
        self.get_logger().info(f"published scenario {sc.name!r} variant {sc.variant!r}: "
                               f"{len(sc.environment)} shapes, {len(sc.drones)} drones, frame {frame!r}")


def main(args=None) -> int:
    """Entry point of ``scenario_publisher``."""
    sys.exit(common.run(ScenarioPublisher, args=args, num_threads=2))


if __name__ == "__main__":
    main()
