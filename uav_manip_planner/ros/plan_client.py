"""Executable ``plan_client``: ask a running planner node for a plan, print it or save it as JSON.

    plan_client                                  # the node's scenario variant's start and goal
    plan_client --scenario square_with_single_drone --variant 4
    plan_client --start 0.5 0.5 0 --goal 2.5 2.0 0 --tolerance 0.2 --out plan_paths.json

Without ``--start``/``--goal`` the poses are the scenario variant's: the one
given by ``--scenario``/``--variant``, or else the node's own ``scenario``
and ``variant`` parameters (read through its ``get_parameters`` service). The
node plans in its own world: a ``--scenario``/``--variant`` other than the
node's gets a warning on stderr. The
object path comes from ``<node>/plan``, each drone's from
``<node>/<drone>/plan`` with the same request (the node plans it once).

Exit code: 0 plan found, 2 no plan (the reason from ``<node>/status`` is
printed), 1 error (node not reachable, bad arguments).
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time
from typing import Dict, List, Optional, Sequence

import rclpy
from diagnostic_msgs.msg import DiagnosticStatus
from nav_msgs.srv import GetPlan
from rcl_interfaces.srv import GetParameters
from rclpy.node import Node

from . import common, conversions as cv


def parse_args(argv: Sequence[str]) -> argparse.Namespace:
    """Command-line arguments (ROS arguments already removed)."""
    p = argparse.ArgumentParser(prog="plan_client", description=__doc__.split("\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--node", default="/uav_manip_planner", help="planner node (default: %(default)s)")
    p.add_argument("--scenario", help="take start/goal from this scenario (name or YAML path)")
    p.add_argument("--variant", help="variant (default: 1 with --scenario, else the node's)")
    p.add_argument("--start", nargs=3, type=float, metavar=("X", "Y", "THETA"), help="object start pose")
    p.add_argument("--goal", nargs=3, type=float, metavar=("X", "Y", "THETA"), help="object goal pose")
    p.add_argument("--tolerance", type=float, default=0.0, help="goal radius (0: the node's; default 0)")
    p.add_argument("--frame-id", default="", help="frame of the request poses (default: empty = the node's)")
    p.add_argument("--drones", nargs="*", default=None,
                   help="drones whose paths to fetch (default: all of the scenario; none with no names)")
    p.add_argument("--out", help="write the paths as JSON to this file")
    p.add_argument("--json", action="store_true", help="print the JSON to stdout instead of a summary")
    p.add_argument("--timeout", type=float, default=120.0, help="seconds to wait for each answer")
    return p.parse_args(list(argv))


class PlanClient(Node):
    """A small rclpy client of the planner node's services."""

    def __init__(self, node: str) -> None:
        super().__init__("plan_client")
        self.target = "/" + node.strip("/")
        self.statuses: List[DiagnosticStatus] = []
        self.create_subscription(DiagnosticStatus, self.target + "/status", self.statuses.append,
                                 common.latched_qos(10))

    def _call(self, client, request, timeout: float):
        if not client.wait_for_service(timeout_sec=min(timeout, 10.0)):
            raise RuntimeError(f"service {client.srv_name} is not available")
        future = client.call_async(request)
        rclpy.spin_until_future_complete(self, future, timeout_sec=timeout)
        if not future.done():
            raise RuntimeError(f"service {client.srv_name} did not answer within {timeout} s")
        return future.result()

    def node_parameters(self, names: List[str], timeout: float = 10.0) -> Dict[str, object]:
        """The planner node's parameters ``names`` (GetParameters service)."""
        client = self.create_client(GetParameters, self.target + "/get_parameters")
        res = self._call(client, GetParameters.Request(names=names), timeout)
        out = {}
        for name, value in zip(names, res.values):
            out[name] = {1: value.bool_value, 2: value.integer_value, 3: value.double_value,
                         4: value.string_value}.get(value.type)
        return out

    def plan(self, service: str, request: GetPlan.Request, timeout: float):
        """Call ``<node>/<service>`` and return the nav_msgs/Path."""
        client = self.create_client(GetPlan, f"{self.target}/{service}")
        return self._call(client, request, timeout).plan

    def drone_services(self) -> List[str]:
        """Drone names with a ``<node>/<drone>/plan`` service on the graph."""
        out = []
        for name, _types in self.get_service_names_and_types():
            if name.startswith(self.target + "/") and name.endswith("/plan") and name != self.target + "/plan":
                out.append(name[len(self.target) + 1:-len("/plan")])
        return sorted(out)

    def status_of(self, request: GetPlan.Request, wait: float = 2.0) -> Optional[DiagnosticStatus]:
        """The latest ``<node>/status`` about ``request`` (its ``request`` value), spinning up to ``wait`` s."""
        text = cv.describe_request(request)

        def mine():
            for st in reversed(self.statuses):
                if any(kv.key == "request" and kv.value == text for kv in st.values):
                    return st
            return None

        end = time.monotonic() + wait
        while mine() is None and time.monotonic() < end:
            rclpy.spin_once(self, timeout_sec=0.05)
        return mine()


def _paths_json(path, frame: str, poses: bool) -> List[dict]:
    arr = cv.path_from_msg(path)
    stamps = cv.path_stamps_from_msg(path)
    if poses:
        return [{"stamp_ns": s, "pose": [float(v) for v in q]} for s, q in zip(stamps, arr)]
    return [{"stamp_ns": s, "position": [float(q[0]), float(q[1])]} for s, q in zip(stamps, arr)]


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Entry point of ``plan_client``."""
    argv = list(sys.argv if argv is None else argv)
    rclpy.init(args=argv)
    code = 1
    try:
        args = parse_args(rclpy.utilities.remove_ros_args(argv)[1:])
        node = PlanClient(args.node)
        try:
            code = _run(node, args)
        finally:
            node.destroy_node()
    except (RuntimeError, ValueError) as exc:
        sys.stderr.write(f"plan_client: error: {exc}\n")
        code = 1
    except KeyboardInterrupt:
        code = 130
    finally:
        rclpy.try_shutdown()
    sys.exit(code)


def _run(node: PlanClient, args: argparse.Namespace) -> int:
    if args.out:  # an unusable place is an error before any call, not after the plan
        from .. import files  # noqa: WPS433
        folder = os.path.dirname(os.path.abspath(args.out))
        if os.path.isdir(args.out):
            raise ValueError(f"--out {args.out!r}: is a directory; give a file name")
        files.check_writable_dir(folder, "--out folder")
    scenario = None
    if args.start is None or args.goal is None or args.drones is None:
        name, variant = args.scenario, args.variant
        if name is None:
            params = node.node_parameters(["scenario", "variant"], timeout=args.timeout)
            name = params["scenario"]
            variant = variant or (str(params["variant"]) if params["variant"] is not None else None)
        scenario = common.api().load_scenario(name, variant or "1")
        if args.scenario is not None:
            _warn_other_world(node, scenario, args.timeout)
    start = args.start if args.start is not None else [float(v) for v in scenario.start]
    goal = args.goal if args.goal is not None else [float(v) for v in scenario.goal]
    req = GetPlan.Request(start=cv.pose_stamped_to_msg(start, args.frame_id),
                          goal=cv.pose_stamped_to_msg(goal, args.frame_id), tolerance=float(args.tolerance))
    object_path = node.plan("plan", req, args.timeout)
    if args.drones is None:
        drones = common.unique_tokens(d.name for d in scenario.drones)
    else:
        drones = [common.topic_token(d) for d in args.drones]
    drone_paths = {d: node.plan(f"{d}/plan", req, args.timeout) for d in drones} if object_path.poses else {}
    status = node.status_of(req)
    doc = {
        "format": "uav_manip_planner/ros_paths", "version": 1,
        "node": node.target, "frame_id": object_path.header.frame_id,
        "request": {"start": list(start), "goal": list(goal), "tolerance": args.tolerance},
        "success": bool(object_path.poses),
        "status": {"level": int.from_bytes(status.level, "little") if isinstance(status.level, bytes)
                   else int(status.level), "message": status.message,
                   "values": {kv.key: kv.value for kv in status.values}} if status else None,
        "object_path": _paths_json(object_path, args.frame_id, True),
        "drone_paths": {d: _paths_json(p, args.frame_id, False) for d, p in drone_paths.items()},
    }
    if args.out:
        from .. import files  # noqa: WPS433
        files.atomic_write(args.out, (json.dumps(doc, indent=1) + "\n").encode())
    if args.json:
        print(json.dumps(doc, indent=1))
    else:
        if object_path.poses:
            print(f"plan: {len(object_path.poses)} waypoints in frame {object_path.header.frame_id!r}")
            first, last = doc["object_path"][0]["pose"], doc["object_path"][-1]["pose"]
            print(f"  object from {first} to {last}")
            for d, p in doc["drone_paths"].items():
                print(f"  {d}: {len(p)} positions, from {p[0]['position'] if p else None}")
        else:
            print("no plan" + (f": {status.message}" if status else ""))
        if args.out:
            print(f"written {args.out}")
    return 0 if object_path.poses else 2


def _warn_other_world(node: "PlanClient", scenario, timeout: float) -> None:
    """A warning on stderr when ``--scenario``/``--variant`` is not what the node plans in: the poses
    are taken from that file, the plan is made in the node's own world."""
    params = node.node_parameters(["scenario", "variant"], timeout=timeout)
    theirs = (params.get("scenario"), str(params.get("variant")))
    try:
        same = common.api().load_scenario(*theirs).source == scenario.source and theirs[1] == scenario.variant
    except Exception:  # noqa: BLE001 - a node's scenario file this machine cannot read: by its name
        same = theirs[0] in (scenario.name, scenario.source) and theirs[1] == scenario.variant
    if not same:
        print(f"plan_client: warning: the start and goal are {scenario.name} variant {scenario.variant}'s, "
              f"but {node.target} plans in its own scenario {theirs[0]} variant {theirs[1]} (set its "
              "'scenario' and 'variant' parameters to plan in that world)", file=sys.stderr)


if __name__ == "__main__":
    main()
