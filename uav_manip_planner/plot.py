"""PNG pictures of a run: environment, tree, object, drones and cables, start and goal."""
from __future__ import annotations

import warnings
from typing import Optional

import numpy as np

from .se2 import rotation


def _object_outline(doc: dict, pose):
    r = rotation(pose[2])
    return [np.asarray(p) @ r.T + np.asarray(pose[:2]) for p in doc["object"]["polygons"]]


def view(doc: dict, tree: Optional[dict] = None, margin: float = 0.3):
    """The picture's ((x0, x1), (y0, y1)): the environment's width and everything that moves (the object
    at the start, the goal and every waypoint, the drones, the tree's poses) with a margin around it.
    A world without shapes is the motion's."""
    moving = [p for pose in [doc["request"]["start"], doc["request"]["goal"]] +
              [w["object_pose"] for w in doc["waypoints"]] for p in _object_outline(doc, pose)]
    moving += [np.asarray(w["drone_positions"], float).reshape(-1, 2) for w in doc["waypoints"]]
    moving += [np.array([n["pose"][:2] for n in tree["nodes"]], float).reshape(-1, 2)] if tree else []
    pts = np.vstack(moving)
    lo, hi = pts.min(axis=0) - margin, pts.max(axis=0) + margin
    shapes = [np.asarray(e["vertices"], float) for e in doc["environment"]]
    if shapes:
        env = np.vstack(shapes)
        lo[0], hi[0] = min(lo[0], env[:, 0].min()), max(hi[0], env[:, 0].max())
    return (float(lo[0]), float(hi[0])), (float(lo[1]), float(hi[1]))


def friction_color(mu: float, mu_max: float = 1.0):
    """Blue (slippery) to red (rough), as the report's rugged surface zones."""
    import matplotlib
    return matplotlib.colormaps["coolwarm"](min(1.0, max(0.0, mu / mu_max)))


def pyplot():
    """matplotlib's pyplot drawing to files (Agg), without a warning per glyph its font lacks (a shape
    or drone named in another script: the label shows boxes, plan.json has the name)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    warnings.filterwarnings("ignore", message=r"Glyph \d+ .*missing from font", category=UserWarning)
    return plt


def plot_plan(doc: dict, tree: Optional[dict], path: str, max_states: int = 8) -> None:
    """Write a PNG of the plan document (and tree) to path."""
    plt = pyplot()
    from matplotlib.patches import Polygon

    fig, ax = plt.subplots(figsize=(10, 5.5), dpi=110)
    shapes = [np.asarray(shape["vertices"]) for shape in doc["environment"]]
    span = max((v[:, 0].max() for v in shapes), default=1.0) - min((v[:, 0].min() for v in shapes), default=0.0)
    for shape, v in zip(doc["environment"], shapes):
        ax.add_patch(Polygon(v, closed=True, fc=friction_color(shape["friction"]), ec="k", lw=0.8, alpha=0.55))
        if v[:, 0].max() - v[:, 0].min() < span / 12:
            continue  # too narrow for its label (a world of many small shapes): its colour tells its friction
        c = v.mean(axis=0)
        ax.text(c[0], min(v[:, 1].max() - 0.12, c[1] + 0.3), f"{shape['name']}\nmu={shape['friction']:g}",
                ha="center", va="top", fontsize=7)
    if tree:
        from matplotlib.collections import LineCollection
        poses = {n["id"]: n["pose"] for n in tree["nodes"]}
        edges = [(poses[n["parent"]][:2], n["pose"][:2]) for n in tree["nodes"] if n["parent"] is not None]
        ax.add_collection(LineCollection(edges, colors="0.6", linewidths=0.5, zorder=1))  # one artist, any size
        pts = np.array([n["pose"][:2] for n in tree["nodes"]])
        ax.scatter(pts[:, 0], pts[:, 1], s=2, color="0.45", zorder=2)
    req = doc["request"]
    for pose, color, label in ((req["start"], "tab:blue", "start"), (req["goal"], "tab:green", "goal")):
        for poly in _object_outline(doc, pose):
            ax.add_patch(Polygon(poly, closed=True, fc="none", ec=color, lw=2.0, ls="--", zorder=3, label=label))
    wps = doc["waypoints"]
    if wps:
        obj_path = np.array([w["object_pose"] for w in wps])
        ax.plot(obj_path[:, 0], obj_path[:, 1], color="tab:orange", lw=1.8, zorder=4, label="object path")
        picks = np.unique(np.linspace(0, len(wps) - 1, min(max_states, len(wps))).round().astype(int))
        cmap = plt.colormaps["viridis"]
        for j, k in enumerate(picks):
            w = wps[k]
            col = cmap(j / max(1, len(picks) - 1))
            for poly in _object_outline(doc, w["object_pose"]):
                ax.add_patch(Polygon(poly, closed=True, fc=col, ec="k", lw=0.6, alpha=0.35, zorder=5))
            for c in w["contacts"]:
                if c["type"] == "attachment":
                    d = w["drone_positions"][c["drone"]]
                    ls = "-" if c["mode"] == "strained" else ":"
                    ax.plot([c["point"][0], d[0]], [c["point"][1], d[1]], color="k", lw=0.9, ls=ls, zorder=6)
                    ax.plot(d[0], d[1], marker="^", color=col, mec="k", ms=7, zorder=7)
                else:
                    f = np.asarray(c["force"]) * 0.03
                    if np.linalg.norm(f) > 1e-6:
                        ax.arrow(c["point"][0], c["point"][1], f[0], f[1], width=0.008, color="crimson", zorder=7)
        for j in range(len(doc["drones"])):
            dp = np.array([w["drone_positions"][j] for w in wps])
            ax.plot(dp[:, 0], dp[:, 1], lw=0.8, ls="-.", zorder=4, label=f"{doc['drones'][j]['name']} path")
    s = doc["stats"]
    ax.set_title(f"{doc['scenario']} variant {doc['variant']} ({doc.get('planner', '')}): "
                 f"{'solved' if doc['success'] else 'not solved'} in {s['planning_time_s']:.2f} s, "
                 f"{s['tree_nodes']} nodes, {s['path_nodes']} in path", fontsize=10)
    ax.set_aspect("equal")
    (x0, x1), (y0, y1) = view(doc, tree)
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    handles, labels = ax.get_legend_handles_labels()
    uniq = dict(zip(labels, handles))
    ax.legend(uniq.values(), uniq.keys(), loc="upper right", fontsize=7)
    fig.tight_layout()
    import io
    from .plan_io import atomic_write
    buf = io.BytesIO()
    try:
        fig.savefig(buf, format="png")
    finally:
        plt.close(fig)
    atomic_write(path, buf.getvalue())
