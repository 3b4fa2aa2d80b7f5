"""A floor plan drawn over its cloud seen from above (PNG, matplotlib Agg).

Grey dots: the points (a random subset of at most ``max_points``); blue lines: the walls;
filled polygons labelled with their names: rooms (green) and corridors (orange); red bars: the
openings, with a dashed line joining the centres of the two structures they connect (the
topological map).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from perception.floorplan.model import FloorPlan

__all__ = ["plot_floor_plan"]

_KIND_COLOUR = {"room": "#4caf50", "corridor": "#ff9800"}


def plot_floor_plan(
    plan: FloorPlan,
    points: np.ndarray | None,
    path: str | Path,
    *,
    title: str = "",
    max_points: int = 200_000,
    seed: int = 0,
    dpi: int = 130,
) -> Path:
    """Write the picture of ``plan`` (over ``points`` if given) to ``path``; return the path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Polygon as PolygonPatch

    path = Path(path)
    fig, ax = plt.subplots(figsize=(10, 7))
    if points is not None and len(points):
        pts = np.asarray(points)
        if len(pts) > max_points:
            pts = pts[np.random.default_rng(seed).choice(len(pts), max_points, replace=False)]
        ax.scatter(pts[:, 0], pts[:, 1], s=0.2, c="0.55", alpha=0.35, linewidths=0, zorder=1)
    for s in plan.structures:
        colour = _KIND_COLOUR.get(s.kind, "0.5")
        polys = getattr(s.polygon, "geoms", [s.polygon])
        for poly in polys:
            ax.add_patch(
                PolygonPatch(
                    np.asarray(poly.exterior.coords),
                    closed=True,
                    facecolor=colour,
                    edgecolor=colour,
                    alpha=0.35,
                    zorder=2,
                )
            )
        p = s.polygon.representative_point()
        ax.annotate(s.name, (p.x, p.y), ha="center", va="center", fontsize=7, zorder=6)
    for w in plan.walls:
        ax.plot([w.start[0], w.end[0]], [w.start[1], w.end[1]], c="#1565c0", lw=1.6, zorder=3)
    centres = {s.name: s.polygon.representative_point() for s in plan.structures}
    for o in plan.openings:
        ax.plot([o.start[0], o.end[0]], [o.start[1], o.end[1]], c="#d32f2f", lw=3.5, zorder=4)
        mx, my = (o.start[0] + o.end[0]) / 2, (o.start[1] + o.end[1]) / 2
        for name in o.between:
            c = centres.get(name)
            if c is not None:
                ax.plot([mx, c.x], [my, c.y], c="#d32f2f", lw=0.7, ls="--", zorder=4)
        ax.annotate(o.name, (mx, my), fontsize=5, color="#b71c1c", zorder=6)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    n_rooms = sum(s.kind == "room" for s in plan.structures)
    n_corr = len(plan.structures) - n_rooms
    summary = (
        f"{len(plan.walls)} walls, {n_rooms} rooms, {n_corr} corridors, "
        f"{len(plan.openings)} openings"
    )
    if plan.reason:
        summary += f" -- {plan.reason}"
    ax.set_title(f"{title}\n{summary}" if title else summary, fontsize=9)
    ax.autoscale_view()
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path
