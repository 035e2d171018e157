"""The stage format (``rhycap_live.formats.stage``): good stages, every kind of bad one."""

from __future__ import annotations

import math
import re
import tomllib
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rhycap_live.core.body import adult
from rhycap_live.core.script import ActionCode, ScriptAction
from rhycap_live.core.stage import Box, Circle, GoalKey, LionSpec, Polygon, Stage
from rhycap_live.formats.errors import StageError, UserInputError
from rhycap_live.formats.stage import load_stage, parse_stage, stage_from_table

STAGES_DIR = Path(__file__).resolve().parents[2] / "plays" / "stages"
SRC = "plays/stages/test_stage.toml"

EXAMPLE = """\
bounds = [-6.0, -6.0, 6.0, 6.0]     # xmin, zmin, xmax, zmax in metres
cell   = 0.05                       # planner grid resolution, metres
[[obstacle]]
circle = [1.5, 2.0, 0.6]            # x, z, radius
[[obstacle]]
box = [-3.0, 0.5, -1.0, 1.2]        # xmin, zmin, xmax, zmax
[[obstacle]]
polygon = [[0, -3], [2, -3], [1, -1.5]]
[[lion]]
start = [0.0, -4.0, 0.0]            # x, z, heading in degrees (0 = facing +z)
goal  = [0.0, 4.5]                  # the "Chin" / butterfly
[[lion.goal_keys]]                  # optional: the goal moves (a butterfly flying)
beat = 16                           # quarter notes from the start of the run
at   = [3.0, 3.0]
"""

# A minimal good stage; the bad-file tests break one thing in it at a time.
GOOD = """\
bounds = [-5, -5, 5, 5]
[[obstacle]]
circle = [2, 2, 0.5]
[[lion]]
start = [0, -3, 90]
goal  = [0, 3]
"""


def stage_error(text: str, source: str = SRC) -> StageError:
    with pytest.raises(StageError) as info:
        parse_stage(text, source)
    err = info.value
    assert err.file == source
    assert isinstance(err, UserInputError) and err.kind == "stage"
    return err


def gesture(column: int, text: str) -> ScriptAction:
    form, side, ex_digit, duration = (int(c) for c in text)
    return ScriptAction(column, ActionCode(form, side, ex_digit, duration))


# ------------------------------------------------------------------ good stages


def test_issue_example_parses_to_the_expected_stage() -> None:
    stage = parse_stage(EXAMPLE, SRC)
    assert stage == Stage(
        bounds=(-6.0, -6.0, 6.0, 6.0),
        cell=0.05,
        obstacles=(
            Circle(1.5, 2.0, 0.6),
            Box(-3.0, 0.5, -1.0, 1.2),
            Polygon(((0.0, -3.0), (2.0, -3.0), (1.0, -1.5))),
        ),
        lions=(LionSpec((0.0, -4.0, 0.0), (0.0, 4.5), (GoalKey(16.0, (3.0, 3.0)),), None),),
        source=SRC,
    )
    assert all(isinstance(v, float) for v in stage.obstacles[2].points[0])  # type: ignore[union-attr]


def test_headings_are_converted_to_radians() -> None:
    stage = parse_stage(GOOD.replace("[0, -3, 90]", "[0, -3, -135.5]"), SRC)
    x, z, heading = stage.lions[0].start
    assert (x, z) == (0.0, -3.0)
    assert heading == pytest.approx(math.radians(-135.5))
    assert parse_stage(GOOD, SRC).lions[0].start[2] == pytest.approx(math.pi / 2)


def test_defaults_one_lion_at_the_origin_and_a_5_cm_cell() -> None:
    stage = parse_stage("bounds = [-2, -2, 2, 2]\n", SRC)
    assert stage.cell == 0.05
    assert stage.obstacles == ()
    assert stage.lions == Stage((-2, -2, 2, 2), 0.05).lions == (LionSpec((0.0, 0.0, 0.0)),)
    assert stage.source == SRC


def test_a_troupe_with_goal_keys_and_a_finale() -> None:
    text = GOOD + (
        'finale = "5154 - - - | 3144 - - - . . 1211"\n'
        "[[lion.goal_keys]]\nbeat = 0\nat = [1, 1]\n"
        "[[lion.goal_keys]]\nbeat = 8.5\nat = [-4, 4]\n"
        "[[lion]]\nstart = [3, -3, 0]\n"
    )
    stage = parse_stage(text, SRC)
    first, second = stage.lions
    assert first.goal_keys == (GoalKey(0.0, (1.0, 1.0)), GoalKey(8.5, (-4.0, 4.0)))
    assert first.finale == (gesture(0, "5154"), gesture(4, "3144"), gesture(10, "1211"))
    assert second == LionSpec((3.0, -3.0, 0.0))


def test_an_all_idle_finale_is_no_gestures() -> None:
    stage = parse_stage(GOOD + 'finale = ". . . ."\n', SRC)
    assert stage.lions[0].finale == ()


def test_a_start_with_just_enough_room() -> None:
    r = adult().radius
    # facing the edge, so that the tail dancer stands on the stage behind
    stage = parse_stage(GOOD.replace("[0, -3, 90]", f"[0, {-5 + r}, 180]"), SRC)
    assert stage.clearance(np.array([stage.lions[0].start[:2]]))[0] == pytest.approx(r)


def test_the_tail_dancer_must_fit_behind_the_start() -> None:
    r = adult().radius
    with pytest.raises(StageError) as err:
        parse_stage(GOOD.replace("[0, -3, 90]", f"[0, {-5 + r}, 0]"), SRC)
    assert err.value.where.endswith("1.start")
    assert "tail dancer 0.78 m behind" in err.value.reason


def test_load_stage_reads_a_file(tmp_path: Path) -> None:
    path = tmp_path / "hall.toml"
    path.write_text(EXAMPLE, encoding="utf-8")
    for arg in (path, str(path)):
        assert load_stage(arg) == parse_stage(EXAMPLE, str(path))
    assert load_stage(path).source == str(path)


def test_readme_example_parses() -> None:
    readme = (STAGES_DIR / "README.md").read_text(encoding="utf-8")
    match = re.search(r"```toml\n(.*?)```", readme, re.S)
    assert match
    assert match.group(1) == EXAMPLE
    assert parse_stage(match.group(1), "plays/stages/README.md").lions[0].goal == (0.0, 4.5)
    finale = re.search(r'^finale = ".*"$', readme, re.M)
    assert finale
    assert parse_stage(GOOD + finale.group(0) + "\n", SRC).lions[0].finale


# ------------------------------------------------------------------ bundled stages

BUNDLED = sorted(STAGES_DIR.glob("*.toml"))


def test_the_bundled_stages_are_there() -> None:
    names = {p.name for p in BUNDLED}
    assert {"courtyard.toml", "troupe.toml", "maze.toml", "temple.toml"} <= names


@pytest.mark.parametrize("path", BUNDLED, ids=[p.stem for p in BUNDLED])
def test_bundled_stage_loads(path: Path) -> None:
    stage = load_stage(path)
    assert stage.source == str(path)
    assert stage.lions and all(lion.goal is not None for lion in stage.lions)
    goals = np.array([lion.goal for lion in stage.lions], dtype=np.float64)
    assert np.all(stage.clearance(goals) > adult().radius)  # the goals are in the open


def test_courtyard_has_every_obstacle_kind_and_a_flying_butterfly() -> None:
    stage = load_stage(STAGES_DIR / "courtyard.toml")
    assert {type(o) for o in stage.obstacles} == {Circle, Box, Polygon}
    assert stage.bounds == (-6.0, -6.0, 6.0, 6.0)
    (lion,) = stage.lions
    assert len(lion.goal_keys) == 2
    assert lion.start[1] < -4 and lion.goal is not None and lion.goal[1] > 4


def test_troupe_lions_start_on_opposite_sides() -> None:
    stage = load_stage(STAGES_DIR / "troupe.toml")
    assert 2 <= len(stage.lions) <= 3 and stage.obstacles
    for lion in stage.lions:
        assert lion.goal is not None
        start, goal = np.array(lion.start[:2]), np.array(lion.goal)
        assert np.dot(start, goal) < 0  # the goal is across the middle


def test_temple_has_a_finale() -> None:
    (lion,) = load_stage(STAGES_DIR / "temple.toml").lions
    assert lion.finale and all(1 <= a.code.form <= 5 for a in lion.finale)


# ------------------------------------------------------------------ [stage] in a play


def test_stage_table_in_a_play_has_prefixed_places() -> None:
    play = tomllib.loads("[stage]\n" + GOOD.replace("[[", "[[stage."))
    stage = stage_from_table(play["stage"], "plays/p.toml", "stage")
    assert stage == parse_stage(GOOD, "plays/p.toml")
    cases: list[tuple[dict[str, Any], str]] = [
        ({"bounds": [1, 0, 0, 1]}, "[stage].bounds"),
        ({"bounds": [-5, -5, 5, 5], "cell": 0}, "[stage].cell"),
        ({"bounds": [-5, -5, 5, 5], "speed": 1}, "[stage]"),
        (
            {"bounds": [-5, -5, 5, 5], "obstacle": [{"box": [1, 1, 1, 2]}]},
            "[[stage.obstacle]] 1.box",
        ),
        ({"bounds": [-5, -5, 5, 5], "lion": [{"start": [0, 9, 0]}]}, "[[stage.lion]] 1.start"),
        (
            {"bounds": [-5, -5, 5, 5], "lion": [{"start": [0, 0, 0], "finale": "5154 -"}]},
            "[[stage.lion]] 1.finale column 1",
        ),
    ]
    for table, where in cases:
        for prefix in ("stage", "[stage]"):
            with pytest.raises(StageError) as info:
                stage_from_table(table, "plays/p.toml", prefix)
            assert info.value.file == "plays/p.toml"
            assert info.value.where == where


# ------------------------------------------------------------------ unreadable files


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(StageError) as info:
        load_stage(tmp_path / "nope.toml")
    assert info.value.file == str(tmp_path / "nope.toml")
    assert info.value.where == ""
    assert "no such file" in info.value.reason


def test_a_directory_is_not_a_stage(tmp_path: Path) -> None:
    with pytest.raises(StageError) as info:
        load_stage(tmp_path)
    assert info.value.where == ""
    assert "is a directory, not a stage file" in info.value.reason


def test_unreadable_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    path = tmp_path / "locked.toml"
    path.write_text(GOOD, encoding="utf-8")

    def refuse(self: Path) -> bytes:
        raise PermissionError(13, "Permission denied", str(self))

    monkeypatch.setattr(Path, "read_bytes", refuse)
    with pytest.raises(StageError) as info:
        load_stage(path)
    assert info.value.where == "" and "permission denied" in info.value.reason


def test_not_utf8(tmp_path: Path) -> None:
    path = tmp_path / "latin1.toml"
    path.write_bytes(GOOD.encode() + "# Löwe\n".encode("latin-1"))
    with pytest.raises(StageError) as info:
        load_stage(path)
    assert info.value.where == ""
    assert "not UTF-8" in info.value.reason and "line 7" in info.value.reason


@pytest.mark.parametrize(
    ("text", "where", "phrase"),
    [
        ("bounds = \n", "line 1 column 10", "invalid value"),
        ("cell = 0.1\ncell = 0.2\n" + GOOD, "line 2 column 11", "cannot overwrite"),
        ("[[lion]\n", "line 1 column 7", "expected ']]'"),
    ],
)
def test_toml_syntax_error_reports_line_and_column(text: str, where: str, phrase: str) -> None:
    err = stage_error(text)
    assert err.where == where
    assert err.reason.startswith("TOML syntax error: ")
    assert phrase in err.reason.lower()


# ------------------------------------------------------------------ keys and tables


@pytest.mark.parametrize(
    ("text", "where", "phrases"),
    [
        ("size = 3\n" + GOOD, "top level", ["unknown key 'size'", "bounds, cell, [[obstacle]]"]),
        (GOOD + "[[prop]]\nx = 1\n", "top level", ["unknown table 'prop'", "[[lion]]"]),
        (
            GOOD.replace("circle", "radius = 1\ncircle"),
            "[[obstacle]] 1",
            ["unknown key 'radius'", "circle, box, polygon"],
        ),
        (GOOD + "heading = 3\n", "[[lion]] 1", ["unknown key 'heading'", "start, goal"]),
        (
            GOOD + "[[lion.goal_keys]]\nbeat = 1\nat = [0, 0]\nwhen = 2\n",
            "[[lion]] 1.goal_keys 1",
            ["unknown key 'when'", "beat, at"],
        ),
    ],
)
def test_unknown_key(text: str, where: str, phrases: list[str]) -> None:
    err = stage_error(text)
    assert err.where == where
    for phrase in phrases:
        assert phrase in err.reason


@pytest.mark.parametrize(
    ("text", "where", "phrase"),
    [
        ("cell = 0.1\n", "bounds", "missing (required): bounds = [xmin, zmin, xmax, zmax]"),
        ("bounds = [-5, -5, 5, 5]\n[[lion]]\ngoal = [0, 1]\n", "[[lion]] 1", "missing"),
        (GOOD + "[[lion.goal_keys]]\nat = [0, 0]\n", "[[lion]] 1.goal_keys 1", "missing"),
        (GOOD + "[[lion.goal_keys]]\nbeat = 1\n", "[[lion]] 1.goal_keys 1", "at = [x, z]"),
    ],
)
def test_missing_required_key(text: str, where: str, phrase: str) -> None:
    err = stage_error(text)
    assert err.where == where
    assert phrase in err.reason


@pytest.mark.parametrize(
    ("text", "where", "phrase"),
    [
        (
            "bounds = [-5, -5, 5, 5]\n[obstacle]\ncircle = [0, 0, 1]\n",
            "obstacle",
            "write [[obstacle]]",
        ),
        ("bounds = [-5, -5, 5, 5]\nobstacle = 3\n", "obstacle", "found an integer"),
        ("bounds = [-5, -5, 5, 5]\nlion = [1, 2]\n", "lion", "found an integer in it"),
        ("bounds = [-5, -5, 5, 5]\nlion = []\n", "lion", "no lions"),
        (GOOD + "goal_keys = 1\n", "[[lion]] 1.goal_keys", "array of tables"),
    ],
)
def test_not_an_array_of_tables(text: str, where: str, phrase: str) -> None:
    err = stage_error(text)
    assert err.where == where
    assert phrase in err.reason


@pytest.mark.parametrize(
    ("obstacle", "found"),
    [("", "none"), ("circle = [0, 0, 1]\nbox = [0, 0, 1, 1]", "circle and box")],
)
def test_an_obstacle_has_exactly_one_shape(obstacle: str, found: str) -> None:
    err = stage_error(f"bounds = [-5, -5, 5, 5]\n[[obstacle]]\n{obstacle}\n")
    assert err.where == "[[obstacle]] 1"
    assert "exactly one of circle, box, polygon" in err.reason and found in err.reason


# ------------------------------------------------------------------ shapes and numbers


@pytest.mark.parametrize(
    ("old", "new", "where", "phrase"),
    [
        (
            "[2, 2, 0.5]",
            "[2, 2]",
            "[[obstacle]] 1.circle",
            "expected [x, z, radius], got 2 numbers",
        ),
        ("[2, 2, 0.5]", "[]", "[[obstacle]] 1.circle", "got an empty array"),
        ("[2, 2, 0.5]", '"2, 2, 0.5"', "[[obstacle]] 1.circle", "got a string"),
        (
            "[2, 2, 0.5]",
            '[2, "2", 1]',
            "[[obstacle]] 1.circle",
            "z must be a number, found a string",
        ),
        ("[2, 2, 0.5]", "[2, true, 1]", "[[obstacle]] 1.circle", "found a boolean"),
        ("[2, 2, 0.5]", "[2, 2, nan]", "[[obstacle]] 1.circle", "radius must be a finite number"),
        ("[2, 2, 0.5]", "[inf, 2, 1]", "[[obstacle]] 1.circle", "found inf"),
        ("[2, 2, 0.5]", "[2e7, 2, 1]", "[[obstacle]] 1.circle", "within ±1e+06"),
        ("[0, -3, 90]", "[0, -3]", "[[lion]] 1.start", "expected [x, z, heading], got 2 numbers"),
        ("[0, -3, 90]", "[0, -3, [90]]", "[[lion]] 1.start", "heading must be a number"),
        ("[0, 3]", "[0, 3, 0]", "[[lion]] 1.goal", "expected [x, z], got 3 numbers"),
        ("[-5, -5, 5, 5]", "[-5, -5, 5]", "bounds", "expected [xmin, zmin, xmax, zmax]"),
        ("[-5, -5, 5, 5]", "[-5, -5, 5, false]", "bounds", "found a boolean"),
    ],
)
def test_bad_shape_or_number(old: str, new: str, where: str, phrase: str) -> None:
    err = stage_error(GOOD.replace(old, new, 1))
    assert err.where == where
    assert phrase in err.reason


@pytest.mark.parametrize("radius", ["0", "-1", "0.0"])
def test_radius_must_be_positive(radius: str) -> None:
    err = stage_error(GOOD.replace("0.5]", f"{radius}]"))
    assert err.where == "[[obstacle]] 1.circle"
    assert "radius must be > 0" in err.reason


@pytest.mark.parametrize(
    ("box", "phrase"),
    [("[1, 1, 1, 2]", "xmin (1) must be less than xmax (1)"), ("[1, 3, 2, 2]", "zmin (3)")],
)
def test_empty_box(box: str, phrase: str) -> None:
    err = stage_error(GOOD.replace("circle = [2, 2, 0.5]", f"box = {box}"))
    assert err.where == "[[obstacle]] 1.box"
    assert phrase in err.reason


@pytest.mark.parametrize(
    ("points", "where", "phrase"),
    [
        ("[[0, 0], [1, 0]]", "[[obstacle]] 1.polygon", "needs 3 to 1000 points"),
        ("[]", "[[obstacle]] 1.polygon", "found 0"),
        ("[0, 1, 2]", "[[obstacle]] 1.polygon point 1", "expected [x, z], got a"),
        ("[[0, 0], [1, 0], [1]]", "[[obstacle]] 1.polygon point 3", "got 1 number"),
        (
            "[[0, 0], [1, 0], [1, 0], [0, 1]]",
            "[[obstacle]] 1.polygon",
            "points 2 and 3 are the same",
        ),
        ("[[0, 0], [1, 0], [2, 0]]", "[[obstacle]] 1.polygon", "zero area"),
        ("[[0, 0], [1e-4, 0], [0, 1e-4]]", "[[obstacle]] 1.polygon", "zero area"),
        (
            "[[0, 0], [2, 2], [2, 0], [0, 2]]",  # a bow tie
            "[[obstacle]] 1.polygon",
            "intersects itself: edge 1 (point 1 to 2) meets edge 3 (point 3 to 4)",
        ),
        ("[[0, 0], [4, 0], [2, 0], [2, 2]]", "[[obstacle]] 1.polygon", "intersects itself"),
        ("[[0, 0], [2, 0], [2, 2], [0, 0], [-2, 1]]", "[[obstacle]] 1.polygon", "intersects"),
    ],
)
def test_bad_polygon(points: str, where: str, phrase: str) -> None:
    err = stage_error(GOOD.replace("circle = [2, 2, 0.5]", f"polygon = {points}"))
    assert err.where == where
    assert phrase in err.reason


def test_a_concave_polygon_is_fine() -> None:
    text = GOOD.replace(
        "circle = [2, 2, 0.5]", "polygon = [[1, 1], [4, 1], [4, 4], [3, 2], [1, 4]]"
    )
    (polygon,) = parse_stage(text, SRC).obstacles
    assert isinstance(polygon, Polygon) and len(polygon.points) == 5


@pytest.mark.parametrize(
    ("bounds", "phrase"),
    [
        ("[5, -5, -5, 5]", "xmin (5) must be less than xmax (-5)"),
        ("[-5, 5, 5, 5]", "zmin (5) must be less than zmax (5)"),
        ("[0, 0, 0.5, 3]", "the stage is too small: 0.5 m x 3 m"),
    ],
)
def test_bad_bounds(bounds: str, phrase: str) -> None:
    err = stage_error(GOOD.replace("[-5, -5, 5, 5]", bounds))
    assert err.where == "bounds"
    assert phrase in err.reason


@pytest.mark.parametrize(
    ("cell", "phrase"),
    [
        ("0", "must be > 0 and <= 1 m, found 0"),
        ("-0.1", "found -0.1"),
        ("1.5", "found 1.5"),
        ('"fine"', "must be a number, found a string"),
        ("0.002", "5000 cells on a side"),
    ],
)
def test_bad_cell(cell: str, phrase: str) -> None:
    err = stage_error(f"cell = {cell}\n" + GOOD)
    assert err.where == "cell"
    assert phrase in err.reason


def test_largest_grid_is_accepted() -> None:
    assert parse_stage("cell = 0.005\n" + GOOD, SRC).cell == 0.005  # 10 m / 2048 cells


# ------------------------------------------------------------------ lions on the stage


def test_start_inside_an_obstacle() -> None:
    err = stage_error(GOOD.replace("[0, -3, 90]", "[2, 2.1, 0]"))
    assert err.where == "[[lion]] 1.start"
    assert "start is inside an obstacle (needs 0.75 m of clearance" in err.reason
    assert "[[obstacle]] 1" in err.reason


def test_start_too_close_to_an_obstacle() -> None:
    err = stage_error(GOOD.replace("[0, -3, 90]", "[2, 1.38, 0]"))  # 0.12 m from the circle
    assert err.where == "[[lion]] 1.start"
    assert "start is inside an obstacle (needs 0.75 m of clearance, has 0.12 m" in err.reason


def test_start_too_close_to_the_edge() -> None:
    err = stage_error(GOOD.replace("[0, -3, 90]", "[0, -4.8, 0]"))
    assert err.where == "[[lion]] 1.start"
    assert "too close to the stage edge (needs 0.45 m of clearance, has 0.20 m)" in err.reason


def test_start_off_the_stage() -> None:
    err = stage_error(GOOD.replace("[0, -3, 90]", "[0, -7, 0]"))
    assert err.where == "[[lion]] 1.start"
    assert "start is off the stage (x -5..5, z -5..5)" in err.reason


def test_the_default_lion_must_fit_too() -> None:
    err = stage_error("bounds = [1, 1, 5, 5]\n")
    assert err.where == "top level"
    assert "no [[lion]] table, so one lion starts at (0, 0): start is off the stage" in err.reason
    err = stage_error("bounds = [-5, -5, 5, 5]\n[[obstacle]]\ncircle = [0, 0.3, 0.1]\n")
    assert "start is inside an obstacle" in err.reason


def test_goal_off_the_stage() -> None:
    err = stage_error(GOOD.replace("goal  = [0, 3]", "goal  = [0, 5.5]"))
    assert err.where == "[[lion]] 1.goal"
    assert "(0, 5.5) is off the stage" in err.reason


def test_a_goal_inside_an_obstacle_is_not_a_file_error() -> None:
    stage = parse_stage(GOOD.replace("goal  = [0, 3]", "goal  = [2, 2]"), SRC)
    assert stage.lions[0].goal == (2.0, 2.0)


@pytest.mark.parametrize(
    ("keys", "where", "phrase"),
    [
        ("beat = -1\nat = [0, 0]", "[[lion]] 1.goal_keys 1.beat", "must be >= 0, found -1"),
        ("beat = true\nat = [0, 0]", "[[lion]] 1.goal_keys 1.beat", "found a boolean"),
        ("beat = 4\nat = [0, 9]", "[[lion]] 1.goal_keys 1.at", "is off the stage"),
        (
            "beat = 16\nat = [0, 0]\n[[lion.goal_keys]]\nbeat = 8\nat = [1, 1]",
            "[[lion]] 1.goal_keys 2.beat",
            "beat order: beat 8 is not after beat 16 of goal key 1",
        ),
        (
            "beat = 4\nat = [0, 0]\n[[lion.goal_keys]]\nbeat = 4\nat = [1, 1]",
            "[[lion]] 1.goal_keys 2.beat",
            "beat order",
        ),
    ],
)
def test_bad_goal_keys(keys: str, where: str, phrase: str) -> None:
    err = stage_error(GOOD + "[[lion.goal_keys]]\n" + keys + "\n")
    assert err.where == where
    assert phrase in err.reason


def test_goal_keys_need_a_goal() -> None:
    text = GOOD.replace("goal  = [0, 3]\n", "") + "[[lion.goal_keys]]\nbeat = 1\nat = [0, 0]\n"
    err = stage_error(text)
    assert err.where == "[[lion]] 1.goal_keys"
    assert "give a goal too" in err.reason


@pytest.mark.parametrize(
    ("finale", "where", "phrase"),
    [
        ("5154", "[[lion]] 1.finale", "must be a string of gesture tokens, found an integer"),
        ('" | "', "[[lion]] 1.finale", "empty track"),
        ('"5154 - - - 6144 - - -"', "[[lion]] 1.finale column 5", "digit 1 (form"),
        ('"5164 - - - 5614 - - -"', "[[lion]] 1.finale column 5", "digit 2 (facing"),
        ('"5154 - - . "', "[[lion]] 1.finale column 4", "expected '-'"),
        ('"- 5154"', "[[lion]] 1.finale column 1", "'-' without a preceding action"),
        ('"B - - -"', "[[lion]] 1.finale column 1", "bad token 'B'"),
    ],
)
def test_bad_finale(finale: str, where: str, phrase: str) -> None:
    err = stage_error(GOOD + f"finale = {finale}\n")
    assert err.where == where
    assert phrase in err.reason


def test_places_count_from_one() -> None:
    text = GOOD + "[[lion]]\nstart = [0, 0, 0]\n[[lion]]\nstart = [0, 0, 0]\ngoal = [7, 0]\n"
    err = stage_error(text)
    assert err.where == "[[lion]] 3.goal"
    text = GOOD.replace(
        "[[lion]]", "[[obstacle]]\nbox = [0, 0, 1, 1]\n[[obstacle]]\nbox = [0]\n[[lion]]"
    )
    assert stage_error(text).where == "[[obstacle]] 3.box"


# ------------------------------------------------------------------ junk never crashes

_NUMBERS = st.one_of(
    st.integers(-(2**63), 2**63 - 1),
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(-8, 8),
    st.integers(-8, 8),
)
_SCALARS = st.one_of(_NUMBERS, st.booleans(), st.text(max_size=8), st.sampled_from(["5154 - - -"]))
_VALUES = st.recursive(
    _SCALARS,
    lambda inner: st.one_of(
        st.lists(inner, max_size=6),
        st.dictionaries(st.sampled_from(["x", "circle", "start", "beat", "at"]), inner, max_size=3),
    ),
    max_leaves=20,
)
_KEYS = ["bounds", "cell", "obstacle", "lion", "circle", "box", "polygon", "start", "goal"]
_KEYS += ["goal_keys", "finale", "beat", "at", "junk"]


def _tables(depth: int) -> st.SearchStrategy[dict[str, Any]]:
    value: st.SearchStrategy[Any] = _VALUES
    if depth:
        value = st.one_of(_VALUES, st.lists(_tables(depth - 1), max_size=3))
    return st.dictionaries(st.sampled_from(_KEYS), value, max_size=5)


def _good_ish() -> st.SearchStrategy[dict[str, Any]]:
    """Tables near a good stage, so that the deep checks run on junk too."""
    point = st.lists(_NUMBERS, min_size=2, max_size=2)
    obstacle = st.one_of(
        st.fixed_dictionaries({"circle": st.lists(_NUMBERS, min_size=3, max_size=3)}),
        st.fixed_dictionaries({"box": st.lists(_NUMBERS, min_size=4, max_size=4)}),
        st.fixed_dictionaries({"polygon": st.lists(point, min_size=0, max_size=7)}),
    )
    key = st.fixed_dictionaries({"beat": _NUMBERS, "at": point})
    lion = st.fixed_dictionaries(
        {"start": st.lists(_NUMBERS, min_size=3, max_size=3)},
        optional={"goal": point, "goal_keys": st.lists(key, max_size=3), "finale": _SCALARS},
    )
    return st.fixed_dictionaries(
        {"bounds": st.lists(_NUMBERS, min_size=4, max_size=4)},
        optional={
            "cell": _NUMBERS,
            "obstacle": st.lists(obstacle, max_size=4),
            "lion": st.lists(lion, max_size=3),
        },
    )


def _check(call: Any, *args: Any) -> None:
    try:
        stage = call(*args)
    except StageError as err:
        assert err.file and err.reason
    else:
        assert isinstance(stage, Stage)


@settings(max_examples=300, deadline=None)
@given(st.text(max_size=200))
def test_junk_text_raises_only_stage_errors(text: str) -> None:
    _check(parse_stage, text, SRC)


@settings(max_examples=300, deadline=None)
@given(st.one_of(_tables(2), _good_ish()))
def test_junk_tables_raise_only_stage_errors(table: dict[str, Any]) -> None:
    _check(stage_from_table, table, SRC, "stage")


@settings(max_examples=200, deadline=None)
@given(st.integers(0, len(EXAMPLE) - 1), st.integers(0, 20), st.text(max_size=6))
def test_edited_example_raises_only_stage_errors(at: int, cut: int, insert: str) -> None:
    _check(parse_stage, EXAMPLE[:at] + insert + EXAMPLE[at + cut :], SRC)


def test_start_with_room_for_a_dancer_but_not_for_the_costume() -> None:
    """0.6 m from an obstacle a dancer fits (0.45 m) but the costume's skirt would be in the
    prop: the lion needs 0.75 m there (``Body.clearance``), and only 0.45 m from the edge."""
    err = stage_error(GOOD.replace("[0, -3, 90]", "[2, 0.9, 0]"))  # 0.6 m from the circle
    assert err.where == "[[lion]] 1.start"
    assert "start is inside an obstacle (needs 0.75 m of clearance, has 0.60 m" in err.reason
