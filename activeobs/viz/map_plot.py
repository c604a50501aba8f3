"""A top-down picture of a scenario's map: walls, places (coloured by type), marker slots, the
objects at their places, the start pose, access poses and optionally a driven trajectory.

Uses matplotlib's object API with the Agg canvas (no pyplot state, no display needed).
"""

from __future__ import annotations

import math
import os
import tempfile
from collections.abc import Mapping, Sequence
from pathlib import Path

from matplotlib import rc_context
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import FancyArrow, Patch
from matplotlib.patches import Polygon as PolygonPatch

from activeobs.domain.facts import Fact
from activeobs.scenario.schema import Scenario, Surface
from activeobs.world.floorplan import FloorPlan, Place, slot_fill_order

# Place types take these in the order they first appear in the scenario.
PLACE_COLOURS = ("#9c6b3c", "#7fb3d5", "#a3be8c", "#d08770", "#b48ead", "#ebcb8b", "#88c0d0")
WALL_COLOUR = "#3d3d3d"
SLOT_COLOUR = "#d9d9d9"
TRAJECTORY_COLOUR = "#c0392b"
START_COLOUR = "#27ae60"
ACCESS_COLOUR = "#555555"
OBJECT_COLOURS = ("#8e44ad", "#e67e22", "#16a085", "#2c3e50", "#d35400", "#c71585", "#1f77b4")

_LABEL_GAP_M = 0.3
_FORMATS = {".png": "png", ".svg": "svg"}

TrajectoryLike = Sequence[tuple[float, float]] | Sequence[tuple[float, float, float]]


def place_colours(scenario: Scenario) -> dict[str, str]:
    """Place type -> its colour on maps."""
    types = list(dict.fromkeys(p.type for p in scenario.world.places))
    return {t: PLACE_COLOURS[i % len(PLACE_COLOURS)] for i, t in enumerate(types)}


def _object_slots(
    floorplan: FloorPlan, object_places: Mapping[str, str | None]
) -> dict[str, tuple[str, tuple[float, float]]]:
    """Object -> (place, slot position), filling each place in the simulator's slot order."""
    used: dict[str, int] = {}
    out: dict[str, tuple[str, tuple[float, float]]] = {}
    for obj, place_name in object_places.items():
        if place_name is None:
            continue
        place = floorplan.place(place_name)
        order = slot_fill_order(len(place.marker_slots))
        index = used.get(place_name, 0)
        used[place_name] = index + 1
        out[obj] = (place_name, place.marker_slots[order[index % len(order)]])
    return out


def _label_anchor(place: Place) -> tuple[float, float, str, str, float]:
    """Where a place's name goes: behind it (away from its accessible side), so the front stays
    free for objects, access poses and trajectories. Returns x, y, ha, va and rotation."""
    minx, miny, maxx, maxy = place.polygon.bounds
    cx, cy = (minx + maxx) / 2.0, (miny + maxy) / 2.0
    back_x, back_y = -place.normal_xy[0], -place.normal_xy[1]
    half_depth_m = (maxx - minx) / 2.0 if back_x != 0.0 else (maxy - miny) / 2.0
    offset_m = half_depth_m + _LABEL_GAP_M
    x, y = cx + back_x * offset_m, cy + back_y * offset_m
    if back_x != 0.0:
        # Beside an east/west face: vertical text for places along a wall, else horizontal.
        if place.surface is Surface.FACE:
            return x, y, "center", "center", 90.0
        return x, y, ("left" if back_x > 0 else "right"), "center", 0.0
    return x, y, "center", ("bottom" if back_y > 0 else "top"), 0.0


def _object_label_anchor(place: Place, stack: int) -> tuple[float, float, str, str]:
    """Where the label of the `stack`-th object at a place goes: just past the far end of its
    face and a little in front, clear of the access pose; further ones stack outwards."""
    (_, _), (x2, y2) = place.face_segment
    nx_, ny_ = place.normal_xy
    step_m = 0.3 * stack
    if nx_ != 0.0:  # east/west face, running along +y: stack upwards
        return x2 + nx_ * 0.2, y2 + 0.15 + step_m, ("left" if nx_ > 0 else "right"), "bottom"
    return x2 + 0.15, y2 + ny_ * (0.2 + step_m), "left", "center"


# A text's alignment -> the point of its box at its anchor, as a fraction of the box.
_ANCHOR_RELPOS = {
    (ha, va): (x, y)
    for ha, x in (("left", 0.0), ("center", 0.5), ("right", 1.0))
    for va, y in (("bottom", 0.0), ("center", 0.5), ("top", 1.0))
}

LABEL_ALL_UP_TO = 12  # objects; past that, only those the tasks name get a label


def _labelled_objects(scenario: Scenario) -> set[str]:
    names = {o.name for o in scenario.objects}
    if len(names) <= LABEL_ALL_UP_TO:
        return names
    return {a for task in scenario.tasks for a in Fact.parse(task).args if a in names}


def draw_map(
    ax: Axes,
    scenario: Scenario,
    *,
    floorplan: FloorPlan | None = None,
    trajectory: TrajectoryLike | None = None,
    object_places: Mapping[str, str | None] | None = None,
    show_access_poses: bool = True,
    legend: bool = True,
) -> None:
    """Draw the map on `ax`. Trajectory points are (x, y) or (t, x, y).

    `object_places` defaults to the scenario's true initial places.
    """
    plan = floorplan if floorplan is not None else FloorPlan.from_scenario(scenario)
    width_m, height_m = scenario.world.room.width_m, scenario.world.room.height_m

    ax.add_patch(
        PolygonPatch(list(plan.room.exterior.coords), closed=True, fill=False, lw=3, ec=WALL_COLOUR)
    )
    if plan.door_segment is not None:
        (x1, y1), (x2, y2) = plan.door_segment
        ax.plot([x1, x2], [y1, y2], color="white", lw=5, solid_capstyle="butt", zorder=3)
        ax.text((x1 + x2) / 2.0, y1 - 0.15, "door", ha="center", va="top", fontsize=8)
    for wall in plan.walls:
        ax.add_patch(PolygonPatch(list(wall.exterior.coords), closed=True, fc=WALL_COLOUR))

    colours = place_colours(scenario)
    # One collection for every slot and one for every object: a scatter call per place costs
    # more than drawing its points.
    slot_xy = [xy for place in plan.places.values() for xy in place.marker_slots]
    if slot_xy:
        xs, ys = zip(*slot_xy, strict=True)
        ax.scatter(xs, ys, s=14, c=SLOT_COLOUR, edgecolors="black", linewidths=0.4, zorder=4)
    for place in plan.places.values():
        colour = colours[place.type]
        ax.add_patch(
            PolygonPatch(
                list(place.polygon.exterior.coords), closed=True, fc=colour, ec="black", lw=0.8
            )
        )
        x, y, ha, va, rotation = _label_anchor(place)
        ax.text(x, y, place.name.replace("_", " "), ha=ha, va=va, rotation=rotation, fontsize=8.5)
        if show_access_poses:
            pose = place.access_pose
            ax.plot(pose.x_m, pose.y_m, marker="+", ms=7, color=ACCESS_COLOUR, zorder=4)

    places_of_objects = (
        object_places if object_places is not None else {o.name: o.at for o in scenario.objects}
    )
    per_place_count: dict[str, int] = {}
    object_handles: list[Line2D] = []
    slots = _object_slots(plan, places_of_objects)
    labelled = _labelled_objects(scenario)
    object_colours = [OBJECT_COLOURS[i % len(OBJECT_COLOURS)] for i in range(len(slots))]
    if slots:
        bxs, bys = zip(*(xy for _, xy in slots.values()), strict=True)
        ax.scatter(bxs, bys, s=60, c=object_colours, marker="s", edgecolors="white", zorder=5)
    for colour, (obj, (place_name, (bx, by))) in zip(object_colours, slots.items(), strict=True):
        object_handles.append(
            Line2D(
                [], [], marker="s", ls="", mfc=colour, mec="white", label=f"{obj} at {place_name}"
            )
        )
        if obj not in labelled:
            continue
        place = plan.place(place_name)
        stack = per_place_count.get(place_name, 0)
        per_place_count[place_name] = stack + 1
        lx, ly, ha, va = _object_label_anchor(place, stack)
        ax.annotate(
            obj.replace("_", " "),
            xy=(bx, by),
            xytext=(lx, ly),
            fontsize=7.5,
            color=colour,
            ha=ha,
            va=va,
            # The line starts at the text's anchor, the side its alignment turns to the object,
            # rather than being clipped against the text's box (a Bezier search per label).
            arrowprops={
                "arrowstyle": "-",
                "color": colour,
                "lw": 0.6,
                "patchA": None,
                "relpos": _ANCHOR_RELPOS[ha, va],
                "shrinkA": 2,
            },
            zorder=6,
        )

    if trajectory is not None and len(trajectory) > 0:
        points = [(p[-2], p[-1]) for p in trajectory]
        tx, ty = zip(*points, strict=True)
        ax.plot(tx, ty, color=TRAJECTORY_COLOUR, lw=1.6, zorder=5, alpha=0.9)

    start = plan.start_pose
    arrow_m = 0.6
    ax.add_patch(
        FancyArrow(
            start.x_m,
            start.y_m,
            arrow_m * math.cos(start.yaw_rad),
            arrow_m * math.sin(start.yaw_rad),
            width=0.08,
            head_width=0.3,
            head_length=0.25,
            color=START_COLOUR,
            zorder=7,
        )
    )
    ax.text(start.x_m + 0.25, start.y_m - 0.1, "start", fontsize=8, color=START_COLOUR)

    margin_m = 0.7  # room for the labels of places against the walls
    ax.set_xlim(-margin_m, width_m + margin_m)
    ax.set_ylim(-margin_m - 0.2, height_m + margin_m)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.grid(True, lw=0.3, alpha=0.5)
    ax.set_axisbelow(True)
    if legend:
        handles: list[Patch | Line2D] = [
            Patch(fc=colour, ec="black", label=type_name) for type_name, colour in colours.items()
        ]
        handles += [
            Line2D([], [], marker="o", ls="", mfc=SLOT_COLOUR, mec="black", label="marker slot"),
            Line2D([], [], marker=">", ls="", color=START_COLOUR, label="start pose"),
        ]
        if show_access_poses:
            handles.append(
                Line2D([], [], marker="+", ls="", color=ACCESS_COLOUR, label="access pose")
            )
        if trajectory is not None:
            handles.append(Line2D([], [], color=TRAJECTORY_COLOUR, label="trajectory"))
        if len(object_handles) <= 24:  # a legend of hundreds of objects says nothing
            handles.extend(object_handles)
        ax.legend(
            handles=handles,
            loc="upper left",
            bbox_to_anchor=(1.01, 1.0),
            fontsize=8,
            frameon=False,
        )


def render_map(
    scenario: Scenario,
    out_path: str | os.PathLike[str],
    *,
    trajectory: TrajectoryLike | None = None,
    object_places: Mapping[str, str | None] | None = None,
    title: str | None = None,
) -> Path:
    """Draw the map to a PNG (or an SVG if `out_path` ends with .svg), written atomically."""
    out = Path(out_path)
    fmt = _FORMATS.get(out.suffix.lower())
    if fmt is None:
        raise ValueError(f"{out}: unsupported image type (use one of {', '.join(_FORMATS)})")
    width_m, height_m = scenario.world.room.width_m, scenario.world.room.height_m
    fig_width_in = 10.0
    fig = Figure(figsize=(fig_width_in, fig_width_in * (height_m + 1.3) / (width_m + 3.5)))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    draw_map(ax, scenario, trajectory=trajectory, object_places=object_places)
    ax.set_title(title if title is not None else f"{scenario.name}: map")
    fig.tight_layout()

    out.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp_name = tempfile.mkstemp(prefix=f".{out.name}.", suffix=out.suffix, dir=out.parent)
    os.close(fd)
    try:
        # No date and fixed SVG ids, so the same map gives the same bytes.
        metadata = {"Date": None} if fmt == "svg" else None
        with rc_context({"svg.hashsalt": "activeobs"}):
            fig.savefig(tmp_name, format=fmt, dpi=150, metadata=metadata)
        os.replace(tmp_name, out)
    except BaseException:
        Path(tmp_name).unlink(missing_ok=True)
        raise
    return out
