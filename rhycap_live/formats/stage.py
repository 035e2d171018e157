"""Stage files (``plays/stages/*.toml``) and a play's ``[stage]`` table -> :class:`Stage`.

A stage is a TOML file (the format is documented in ``plays/stages/README.md``)::

    bounds = [-6.0, -6.0, 6.0, 6.0]     # xmin, zmin, xmax, zmax, metres; required
    cell   = 0.05                       # planner grid resolution, metres; default 0.05
    [[obstacle]]                        # any number; exactly one of circle / box / polygon
    circle = [1.5, 2.0, 0.6]            # x, z, radius
    [[lion]]                            # any number (none: one lion at (0, 0) heading 0)
    start  = [0.0, -4.0, 0.0]           # x, z, heading in degrees (0 = facing +z)
    goal   = [0.0, 4.5]                 # optional: the "Chin" the lion makes for
    finale = "5154 - - - 3144 - - -"    # optional: gestures on arrival (play-format track)
    [[lion.goal_keys]]                  # optional, in beat order: the goal moves
    beat = 16                           # quarter notes from the start of the run
    at   = [3.0, 3.0]

Headings are degrees in the file and radians in :class:`LionSpec`. Anything wrong raises
:class:`StageError` naming the file, the place (``[[obstacle]] 2.circle``,
``[[lion]] 1.goal_keys 2.beat``, 1-based; in a play file ``[stage].bounds``,
``[[stage.lion]] 1.start``) and the reason.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from rhycap_live.core.body import adult
from rhycap_live.core.director import TAIL_DISTANCE
from rhycap_live.core.script import ScriptAction
from rhycap_live.core.stage import Box, Circle, GoalKey, LionSpec, Obstacle, Polygon, Stage

# A module import, used only at call time, so that ``formats.play`` may import this module.
from rhycap_live.formats import play
from rhycap_live.formats.errors import PlayError, StageError

__all__ = ["DEFAULT_CELL", "MAX_CELLS", "load_stage", "parse_stage", "stage_from_table"]

DEFAULT_CELL = 0.05
MAX_CELL = 1.0  # metres
MAX_CELLS = 2048  # planner grid cells on a side (memory: ~80 bytes a free cell)
MAX_ABS = 1e6  # the largest magnitude of any number (metres, degrees, beats)
MIN_EDGE = 1e-6  # metres: a shorter polygon edge joins two points that coincide
MIN_AREA = 1e-6  # square metres: a smaller polygon has no area
MAX_POLYGON_POINTS = 1000
DANCER_RADIUS = adult().radius  # the room a dancer needs from the stage edge, metres
LION_CLEARANCE = adult().clearance  # and from an obstacle (the costume), metres
MIN_SIDE = 2 * DANCER_RADIUS  # the narrowest stage one dancer fits on, metres

# Keys per table; those in ARRAYS are arrays of tables, shown as [[name]].
TOP_KEYS = ("bounds", "cell", "obstacle", "lion")
OBSTACLE_KEYS = ("circle", "box", "polygon")
LION_KEYS = ("start", "goal", "goal_keys", "finale")
GOAL_KEY_KEYS = ("beat", "at")
ARRAYS = ("obstacle", "lion", "goal_keys")
# What a required key looks like, for "missing" messages.
REQUIRED = {
    "bounds": "bounds = [xmin, zmin, xmax, zmax] (metres)",
    "start": "start = [x, z, heading] (metres, degrees)",
    "beat": "beat = quarter notes from the start of the run",
    "at": "at = [x, z] (metres)",
}
# The numbers of each fixed-length array, in order.
VECTORS: dict[str, tuple[str, ...]] = {
    "rectangle": ("xmin", "zmin", "xmax", "zmax"),
    "circle": ("x", "z", "radius"),
    "start": ("x", "z", "heading"),
    "point": ("x", "z"),
}


# ---------------------------------------------------------------- entry points


def load_stage(path: str | Path) -> Stage:
    """Read and parse the stage file at ``path``; raises :class:`StageError` if it is bad."""
    source = str(path)
    with _as_stage_error():
        text = play.read_text(Path(path), source, what="stage file")
    return parse_stage(text, source)


def parse_stage(text: str, source: str) -> Stage:
    """Parse stage TOML ``text``; ``source`` names the file in messages."""
    with _as_stage_error():
        data = play.parse_toml(text, source)
    return stage_from_table(data, source)


def stage_from_table(table: Mapping[str, Any], source: str, prefix: str = "") -> Stage:
    """A stage from a parsed TOML ``table``: a stage file's top level (``prefix=""``) or the
    ``[stage]`` table of a play (``prefix="stage"``, brackets optional), which makes the
    places in messages read ``[stage].bounds``, ``[[stage.obstacle]] 2.circle``."""
    at = _Places(source, prefix.strip("[]"))
    _check_keys(table, TOP_KEYS, at, at.top)
    if "bounds" not in table:
        raise at.error(at.key("bounds"), f"missing (required): {REQUIRED['bounds']}")
    bounds = _bounds(table["bounds"], at, at.key("bounds"))
    cell = _cell(table.get("cell", DEFAULT_CELL), bounds, at, at.key("cell"))
    obstacles = tuple(
        _obstacle(t, at, at.item("obstacle", i))
        for i, t in enumerate(_tables(table, "obstacle", at, at.key("obstacle")), 1)
    )
    stage = Stage(bounds, cell, obstacles, source=source)
    if "lion" not in table:
        for lion in stage.lions:
            x, z, _ = lion.start
            intro = f"no [[lion]] table, so one lion starts at ({x:g}, {z:g}): "
            _check_start(stage, (x, z), at, at.top, intro)
        return stage
    lion_tables = _tables(table, "lion", at, at.key("lion"))
    if not lion_tables:
        raise at.error(at.key("lion"), "no lions: give [[lion]] tables or leave the key out")
    lions = tuple(_lion(t, stage, at, at.item("lion", i)) for i, t in enumerate(lion_tables, 1))
    return dataclasses.replace(stage, lions=lions)


# ---------------------------------------------------------------- places, keys, tables


@dataclasses.dataclass(frozen=True)
class _Places:
    """The file and the table prefix ("" or "stage"), for the places in messages."""

    source: str
    prefix: str

    @property
    def top(self) -> str:
        return f"[{self.prefix}]" if self.prefix else "top level"

    def key(self, key: str) -> str:
        return f"[{self.prefix}].{key}" if self.prefix else key

    def item(self, array: str, index: int) -> str:
        name = f"{self.prefix}.{array}" if self.prefix else array
        return f"[[{name}]] {index}"

    def error(self, where: str, reason: str) -> StageError:
        return StageError(self.source, where, reason)


@contextmanager
def _as_stage_error() -> Iterator[None]:
    """Re-raise the play module's errors (reading, TOML, the finale track) as StageError."""
    try:
        yield
    except PlayError as err:
        raise StageError(err.file, err.where, err.reason) from None


def _check_keys(
    table: Mapping[str, Any], allowed: tuple[str, ...], at: _Places, where: str
) -> None:
    for key, value in table.items():
        if key not in allowed:
            shown = ", ".join(f"[[{k}]]" if k in ARRAYS else k for k in allowed)
            tables = (
                isinstance(value, list) and bool(value) and all(isinstance(v, dict) for v in value)
            )
            what = "table" if isinstance(value, dict) or tables else "key"
            raise at.error(where, f"unknown {what} {key!r} (allowed: {shown})")


def _tables(table: Mapping[str, Any], key: str, at: _Places, where: str) -> list[dict[str, Any]]:
    """``table[key]`` as an array of tables (``[[key]]``); [] when it is absent."""
    value = table.get(key, [])
    if isinstance(value, list) and all(isinstance(item, dict) for item in value):
        return value
    header = f"[[{key}]]"
    if isinstance(value, dict):
        reason = f"must be an array of tables: write {header} (not [{key}]) before each one"
    elif isinstance(value, list):
        bad = next(item for item in value if not isinstance(item, dict))
        reason = f"must be an array of tables {header}, found {play.type_name(bad)} in it"
    else:
        reason = f"must be an array of tables {header}, found {play.type_name(value)}"
    raise at.error(where, reason)


# ---------------------------------------------------------------- numbers


def _is_number(value: object) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _number(value: object, at: _Places, where: str, what: str = "") -> float:
    """A finite number of reasonable size; ``what`` starts the reason (e.g. "radius")."""
    lead = f"{what} " if what else ""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise at.error(where, f"{lead}must be a number, found {play.type_name(value)}")
    number = float(value)
    if not math.isfinite(number):
        raise at.error(where, f"{lead}must be a finite number, found {number!r}")
    if abs(number) > MAX_ABS:
        raise at.error(where, f"{lead}must be within ±{MAX_ABS:g}, found {value!r}")
    return number


def _count(items: list[Any]) -> str:
    if not items:
        return "an empty array"
    noun = "number" if all(_is_number(v) for v in items) else "item"
    return f"{len(items)} {noun}{'' if len(items) == 1 else 's'}"


def _vector(value: object, shape: str, at: _Places, where: str) -> tuple[float, ...]:
    """A fixed-length array of numbers, ``VECTORS[shape]`` naming them."""
    names = VECTORS[shape]
    wanted = f"[{', '.join(names)}]"
    if not isinstance(value, list):
        raise at.error(where, f"expected {wanted}, got {play.type_name(value)}")
    if len(value) != len(names):
        raise at.error(where, f"expected {wanted}, got {_count(value)}")
    return tuple(_number(v, at, where, f"{wanted}: {n}") for v, n in zip(value, names, strict=True))


def _point(value: object, at: _Places, where: str) -> tuple[float, float]:
    x, z = _vector(value, "point", at, where)
    return x, z


def _rectangle(value: object, at: _Places, where: str) -> tuple[float, float, float, float]:
    xmin, zmin, xmax, zmax = _vector(value, "rectangle", at, where)
    for axis, low, high in (("x", xmin, xmax), ("z", zmin, zmax)):
        if low >= high:
            reason = f"{axis}min ({low:g}) must be less than {axis}max ({high:g})"
            raise at.error(where, reason)
    return xmin, zmin, xmax, zmax


# ---------------------------------------------------------------- bounds and cell


def _bounds(value: object, at: _Places, where: str) -> tuple[float, float, float, float]:
    bounds = _rectangle(value, at, where)
    width, depth = bounds[2] - bounds[0], bounds[3] - bounds[1]
    if min(width, depth) < MIN_SIDE:
        reason = (
            f"the stage is too small: {width:g} m x {depth:g} m"
            f" (each side needs at least {MIN_SIDE:g} m, room for one dancer)"
        )
        raise at.error(where, reason)
    return bounds


def _cell(value: object, bounds: tuple[float, ...], at: _Places, where: str) -> float:
    cell = _number(value, at, where)
    if not 0.0 < cell <= MAX_CELL:
        raise at.error(where, f"must be > 0 and <= {MAX_CELL:g} m, found {value!r}")
    side = max(bounds[2] - bounds[0], bounds[3] - bounds[1])
    cells = side / cell
    if cells - 1e-9 > MAX_CELLS:
        reason = (
            f"a {cell:g} m cell makes {cells:.6g} cells on a side of the {side:g} m stage"
            f" (at most {MAX_CELLS}): use a larger cell"
        )
        raise at.error(where, reason)
    return cell


# ---------------------------------------------------------------- obstacles


def _circle(value: object, at: _Places, where: str) -> Circle:
    x, z, r = _vector(value, "circle", at, where)
    if r <= 0.0:
        raise at.error(where, f"radius must be > 0, found {r:g}")
    return Circle(x, z, r)


def _box(value: object, at: _Places, where: str) -> Box:
    return Box(*_rectangle(value, at, where))


def _polygon(value: object, at: _Places, where: str) -> Polygon:
    if not isinstance(value, list):
        raise at.error(where, f"expected [[x, z], ...], got {play.type_name(value)}")
    if not 3 <= len(value) <= MAX_POLYGON_POINTS:
        n = len(value)
        reason = f"a polygon needs 3 to {MAX_POLYGON_POINTS} points [x, z], found {n}"
        raise at.error(where, reason)
    points = tuple(_point(p, at, f"{where} point {i}") for i, p in enumerate(value, 1))
    n = len(points)
    edges = [(points[i], points[(i + 1) % n]) for i in range(n)]
    for i, (a, b) in enumerate(edges):
        if math.hypot(b[0] - a[0], b[1] - a[1]) < MIN_EDGE:
            reason = f"points {i + 1} and {(i + 1) % n + 1} are the same point"
            raise at.error(where, reason)
    for i in range(n):
        for j in range(i + 2, n - (i == 0)):  # the pairs of edges that share no point
            if _segments_meet(*edges[i], *edges[j]):
                reason = (
                    f"the polygon intersects itself: edge {_edge(i, n)} meets edge {_edge(j, n)}"
                )
                raise at.error(where, reason)
    area = 0.5 * abs(sum(a[0] * b[1] - b[0] * a[1] for a, b in edges))
    if area < MIN_AREA:
        raise at.error(where, f"the polygon has zero area ({area:.3g} m²; are its points in line?)")
    return Polygon(points)


def _edge(i: int, n: int) -> str:
    return f"{i + 1} (point {i + 1} to {(i + 1) % n + 1})"


def _orientation(a: tuple[float, float], b: tuple[float, float], c: tuple[float, float]) -> int:
    """The side of line a->b that c is on: 1 left, -1 right, 0 on it."""
    cross = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
    return (cross > 0) - (cross < 0)


def _segments_meet(
    p: tuple[float, float], q: tuple[float, float], r: tuple[float, float], s: tuple[float, float]
) -> bool:
    """Whether segments p-q and r-s cross or touch."""
    o1, o2 = _orientation(p, q, r), _orientation(p, q, s)
    o3, o4 = _orientation(r, s, p), _orientation(r, s, q)
    if o1 != o2 and o3 != o4:
        return True  # they cross, or an end of one lies on the other
    return (  # in line: do they overlap?
        (o1 == 0 and _within(p, q, r))
        or (o2 == 0 and _within(p, q, s))
        or (o3 == 0 and _within(r, s, p))
        or (o4 == 0 and _within(r, s, q))
    )


def _within(a: tuple[float, float], b: tuple[float, float], c: tuple[float, float]) -> bool:
    """Whether c, in line with a-b, lies within the segment's bounding box."""
    x_in = min(a[0], b[0]) <= c[0] <= max(a[0], b[0])
    return x_in and min(a[1], b[1]) <= c[1] <= max(a[1], b[1])


_SHAPES: dict[str, Callable[[object, _Places, str], Obstacle]] = {
    "circle": _circle,
    "box": _box,
    "polygon": _polygon,
}


def _obstacle(table: Mapping[str, Any], at: _Places, where: str) -> Obstacle:
    _check_keys(table, OBSTACLE_KEYS, at, where)
    given = [k for k in OBSTACLE_KEYS if k in table]
    if len(given) != 1:
        found = " and ".join(given) if given else "none"
        raise at.error(where, f"needs exactly one of circle, box, polygon; found {found}")
    kind = given[0]
    return _SHAPES[kind](table[kind], at, f"{where}.{kind}")


# ---------------------------------------------------------------- lions


def _lion(table: Mapping[str, Any], stage: Stage, at: _Places, where: str) -> LionSpec:
    _check_keys(table, LION_KEYS, at, where)
    if "start" not in table:
        raise at.error(where, f"missing (required): {REQUIRED['start']}")
    x, z, heading = _vector(table["start"], "start", at, f"{where}.start")
    _check_start(stage, (x, z), at, f"{where}.start")
    h = math.radians(heading)
    tail = (x - TAIL_DISTANCE * math.sin(h), z - TAIL_DISTANCE * math.cos(h))
    _check_start(stage, tail, at, f"{where}.start", f"the tail dancer {TAIL_DISTANCE:g} m behind: ")
    goal = _on_stage(table["goal"], stage, at, f"{where}.goal") if "goal" in table else None
    keys = _goal_keys(table, stage, at, where)
    if keys and goal is None:
        raise at.error(f"{where}.goal_keys", "goal keys move the goal: give a goal too")
    finale = _finale(table["finale"], at, f"{where}.finale") if "finale" in table else None
    return LionSpec((x, z, math.radians(heading)), goal, keys, finale)


def _metres(value: float) -> str:
    """``value`` rounded down to centimetres (so a shortfall never reads as enough)."""
    return f"{math.floor(value * 100.0) / 100.0:.2f}"


def _check_start(
    stage: Stage, start: tuple[float, float], at: _Places, where: str, intro: str = ""
) -> None:
    """The dancer at ``start`` must be on the stage, ``DANCER_RADIUS`` from its edge and
    ``LION_CLEARANCE`` from every obstacle (the planner's room: ``core.planner``)."""
    point = np.array([start], dtype=np.float64)
    edge = float(stage.edge_distance(point)[0])
    if edge < 0.0:
        raise at.error(where, f"{intro}start is off the stage ({_extent(stage)})")
    gaps = [float(o.distance(point)[0]) for o in stage.obstacles]
    nearest = int(np.argmin(gaps)) if gaps else -1
    if gaps and gaps[nearest] < LION_CLEARANCE:
        gap, name = gaps[nearest], at.item("obstacle", nearest + 1)
        has = f"has {_metres(gap)} m to {name}" if gap >= 0.0 else f"the point is inside {name}"
        need = f"needs {LION_CLEARANCE:g} m of clearance"
        raise at.error(where, f"{intro}start is inside an obstacle ({need}, {has})")
    if edge < DANCER_RADIUS:
        need = f"needs {DANCER_RADIUS:g} m of clearance"
        reason = f"{intro}start is too close to the stage edge ({need}, has {_metres(edge)} m)"
        raise at.error(where, reason)


def _extent(stage: Stage) -> str:
    xmin, zmin, xmax, zmax = stage.bounds
    return f"x {xmin:g}..{xmax:g}, z {zmin:g}..{zmax:g}"


def _on_stage(value: object, stage: Stage, at: _Places, where: str) -> tuple[float, float]:
    x, z = _point(value, at, where)
    if float(stage.edge_distance(np.array([[x, z]]))[0]) < 0.0:
        raise at.error(where, f"({x:g}, {z:g}) is off the stage ({_extent(stage)})")
    return x, z


def _goal_keys(
    table: Mapping[str, Any], stage: Stage, at: _Places, where: str
) -> tuple[GoalKey, ...]:
    keys: list[GoalKey] = []
    for i, key_table in enumerate(_tables(table, "goal_keys", at, f"{where}.goal_keys"), 1):
        here = f"{where}.goal_keys {i}"
        _check_keys(key_table, GOAL_KEY_KEYS, at, here)
        for key in GOAL_KEY_KEYS:
            if key not in key_table:
                raise at.error(here, f"missing (required): {REQUIRED[key]}")
        beat = _number(key_table["beat"], at, f"{here}.beat")
        if beat < 0.0:
            raise at.error(f"{here}.beat", f"must be >= 0, found {beat:g}")
        if keys and beat <= keys[-1].beat:
            reason = (
                f"goal keys must be in beat order: beat {beat:g} is not after"
                f" beat {keys[-1].beat:g} of goal key {i - 1}"
            )
            raise at.error(f"{here}.beat", reason)
        keys.append(GoalKey(beat, _on_stage(key_table["at"], stage, at, f"{here}.at")))
    return tuple(keys)


def _finale(value: object, at: _Places, where: str) -> tuple[ScriptAction, ...]:
    """A gesture track in the play format; its columns count from the finale's start."""
    if not isinstance(value, str):
        reason = f"must be a string of gesture tokens, found {play.type_name(value)}"
        raise at.error(where, reason)
    columns = tuple(token for token in value.split() if token != play.BAR_LINE)
    if not columns:
        raise at.error(where, "empty track (no columns)")
    with _as_stage_error():
        return play.parse_actions(play.Track(where, columns), "gesture", at.source)
