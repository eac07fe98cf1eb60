"""The flight check's ``/sim/...`` topics for the run's MCAP (messages.OutMessage), beside the plan's.

At the flight's sampled times (at most ``MESSAGE_HZ``), logged at
``start_ns + t`` like the plan's waypoints, so that Foxglove shows the plan
and the flown motion on one timeline:

- ``/sim/object_pose`` (geometry_msgs/PoseStamped): the simulated object;
- ``/sim/<drone>/pose`` (geometry_msgs/PoseStamped): each drone;
- ``/sim/<drone>/cable_tension`` (std_msgs/Float64): the rope's tension [N];
- ``/sim/state`` (visualization_msgs/MarkerArray): the object's outline, the
  cables (taut solid, slack thin), the drones and the object's contacts with
  the environment.
"""
from __future__ import annotations

from typing import List

import numpy as np

from . import messages as rec
from .flight import SLACK_TOL, FlightReport

MESSAGE_HZ = 20.0
TOPIC_OBJECT = "/sim/object_pose"
TOPIC_STATE = "/sim/state"


def drone_topic(name: str, leaf: str) -> str:
    """'/sim/<drone>/<leaf>' (the drone's name as a topic token, messages.name_token)."""
    return rec.drone_topic(rec.name_token(name), leaf, "/sim")


def flight_messages(doc: dict, report: FlightReport, frame_id: str = rec.DEFAULT_FRAME_ID,
                    start_ns: int = rec.DEFAULT_START_NS) -> List[rec.OutMessage]:
    """The /sim messages of a flight of the plan document ``doc``."""
    tr = report.trace
    t = tr["t"]
    if not len(t):
        return []
    step = max(1, int(round((len(t) / max(t[-1], 1e-9)) / MESSAGE_HZ)))
    drones = doc["drones"]
    polys = [np.asarray(p, float) for p in doc["object"]["polygons"]]
    out: List[rec.OutMessage] = []
    for i in range(0, len(t), step):
        ns = int(start_ns + round(float(t[i]) * 1e9))
        q = tr["object_pose"][i]
        out.append(rec.OutMessage(TOPIC_OBJECT, rec.POSE_STAMPED, ns,
                                  {"header": rec.header(frame_id, ns), "pose": rec.plane_pose(q)}))
        r = np.array([[np.cos(q[2]), -np.sin(q[2])], [np.sin(q[2]), np.cos(q[2])]])
        markers = [rec.delete_all(frame_id, ns)]
        for k, p in enumerate(polys):
            pts = p @ r.T + q[:2]
            markers.append(rec.marker(frame_id, ns, "sim/object", k, rec.LINE_STRIP,
                                      scale=(rec.LINE_WIDTH, 0.0, 0.0), color=rec.rgba(0.9, 0.4, 0.1),
                                      points=[rec.plane_point(x) for x in np.vstack([pts, pts[:1]])]))
        for j, d in enumerate(drones):
            p = tr["drone_positions"][i][j]
            a = q[:2] + r @ np.asarray(d["attachment"], float)
            taut = np.linalg.norm(p - a) >= d["cable_length"] - SLACK_TOL
            out.append(rec.OutMessage(drone_topic(d["name"], "pose"), rec.POSE_STAMPED, ns,
                                      {"header": rec.header(frame_id, ns), "pose": rec.plane_pose((p[0], p[1], 0.0))}))
            out.append(rec.OutMessage(drone_topic(d["name"], "cable_tension"), rec.FLOAT64, ns,
                                      {"data": float(tr["tensions"][i][j])}))
            markers.append(rec.marker(frame_id, ns, "sim/cables", j, rec.LINE_LIST,
                                      scale=(rec.CABLE_WIDTH * (1.5 if taut else 0.5), 0.0, 0.0),
                                      color=rec.rgba(0.9, 0.4, 0.1), points=[rec.plane_point(a), rec.plane_point(p)]))
            markers.append(rec.marker(frame_id, ns, "sim/drones", j, rec.SPHERE,
                                      pose=rec.plane_pose((p[0], p[1], 0.0)),
                                      scale=(rec.DRONE_DIAMETER,) * 3, color=rec.rgba(0.9, 0.4, 0.1, 0.8)))
        contacts = tr["contacts"][i]
        if len(contacts):
            markers.append(rec.marker(frame_id, ns, "sim/contacts", 0, rec.POINTS, scale=(0.06, 0.06, 0.0),
                                      color=rec.rgba(0.9, 0.1, 0.1),
                                      points=[rec.plane_point(p) for _, p in contacts]))
        out.append(rec.OutMessage(TOPIC_STATE, rec.MARKER_ARRAY, ns, {"markers": markers}))
    return out
