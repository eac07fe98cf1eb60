"""The flight check's picture: planned against flown paths, and the errors along the flight."""
from __future__ import annotations

import numpy as np

from .flight import FlightReport
from .plot import pyplot


def plot_flight(doc: dict, report: FlightReport, path: str) -> None:
    """PNG: the scene with the planned (dashed) and flown (solid) object and drone paths and the
    object at the end; below, the object's pose error (3.9) and the largest drone error over time."""
    from matplotlib.patches import Polygon
    plt = pyplot()
    tr = report.trace
    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(9, 8), gridspec_kw={"height_ratios": [3, 1]})
    for e in doc["environment"]:
        ax.add_patch(Polygon(np.asarray(e["vertices"]), closed=True, color="0.8"))
    ref, sim = tr["reference_pose"], tr["object_pose"]
    ax.plot(ref[:, 0], ref[:, 1], "--", color="tab:blue", lw=1, label="object, planned")
    ax.plot(sim[:, 0], sim[:, 1], "-", color="tab:orange", lw=1.5, label="object, flown")
    for j, d in enumerate(doc["drones"]):
        ax.plot(tr["reference_drones"][:, j, 0], tr["reference_drones"][:, j, 1], "--", color="tab:green", lw=0.8,
                label="drones, planned" if j == 0 else None)
        ax.plot(tr["drone_positions"][:, j, 0], tr["drone_positions"][:, j, 1], "-", color="tab:red", lw=1,
                label="drones, flown" if j == 0 else None)
    q = sim[-1]
    r = np.array([[np.cos(q[2]), -np.sin(q[2])], [np.sin(q[2]), np.cos(q[2])]])
    for p in doc["object"]["polygons"]:
        ax.add_patch(Polygon(np.asarray(p) @ r.T + q[:2], closed=True, fill=False, ec="tab:orange"))
    goal = doc["request"]["goal"]
    ax.plot([goal[0]], [goal[1]], "k*", ms=10, label="goal")
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.legend(loc="upper left", fontsize=7)
    ax.set_title(f"{doc.get('scenario', '')} {doc.get('variant', '')}: flight "
                 f"{'passed' if report.success else 'failed'}", fontsize=9)
    ax2.plot(tr["t"], tr["pose_error"], label="object pose error (3.9)")
    ax2.plot(tr["t"], tr["drone_error"], label="largest drone error [m]")
    for e in report.events:
        ax2.axvspan(e.time, e.time + e.duration, color="tab:red" if e.kind != "slack" else "tab:purple", alpha=0.15)
    ax2.set_xlabel("time [s]")
    ax2.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
