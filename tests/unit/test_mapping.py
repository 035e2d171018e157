"""MIDI mappings: the command grammar and routing (``core.mapping``), the file format
(``formats.mapping``), the shipped kit mappings, and every kind of bad mapping."""

from __future__ import annotations

import itertools
import re
from pathlib import Path
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rhycap_live.core.events import MidiEvent
from rhycap_live.core.mapping import (
    BUILTIN_CURVES,
    COMMANDS,
    DEFAULT_DRUMS_OUT,
    DEFAULT_FACING,
    ArgSpec,
    Binding,
    CommandError,
    CommandSpec,
    Curve,
    Mapping,
    Route,
    command_names,
    parse_command,
    velocity_exaggeration,
)
from rhycap_live.core.script import BEAT_TRACKS
from rhycap_live.formats import bundled
from rhycap_live.formats.errors import MappingError, UserInputError
from rhycap_live.formats.mapping import (
    default_mapping,
    load_mapping,
    mapping_from_table,
    parse_mapping,
    shipped_mapping,
    shipped_mappings,
)

MAPPINGS_DIR = Path(__file__).resolve().parents[2] / "mappings"
SRC = "mappings/test_mapping.toml"
SHIPPED = ("alesis_nitro", "general_midi", "roland_td17", "roland_td27", "yamaha_dtx")

# A minimal good mapping; the bad-mapping tests break one thing in it at a time.
GOOD = """\
[notes]
36 = "step"
[controls]
4 = "timing"
"""


def note_on(note: int, velocity: int = 100, channel: int = 10, port: str = "kit") -> MidiEvent:
    return MidiEvent(0.0, port, "note_on", channel=channel, note=note, velocity=velocity)


def cc(control: int, value: int = 64, channel: int = 10, port: str = "kit") -> MidiEvent:
    return MidiEvent(0.0, port, "control_change", channel=channel, control=control, value=value)


def mapping_error(text: str, source: str = SRC) -> MappingError:
    with pytest.raises(MappingError) as info:
        parse_mapping(text, source)
    err = info.value
    assert err.file == source
    assert isinstance(err, UserInputError) and err.kind == "mapping"
    assert str(err) == ": ".join(p for p in (source, err.where, err.reason) if p)
    return err


# ------------------------------------------------------------------ the shipped mappings


def test_the_shipped_mappings_are_the_five_kits() -> None:
    assert shipped_mappings() == SHIPPED
    assert bundled.folder(bundled.MAPPING) == MAPPINGS_DIR


@pytest.mark.parametrize("name", SHIPPED)
def test_every_shipped_mapping_loads_and_names_its_source(name: str) -> None:
    path = MAPPINGS_DIR / f"{name}.toml"
    assert shipped_mapping(name) == path
    mapping = load_mapping(path)
    assert mapping.source == str(path)
    assert mapping.name and mapping.reference
    text = path.read_text(encoding="utf-8")
    assert text.startswith("# ") and "Source of the note numbers" in text
    assert mapping.routes == ()  # one drummer, everything to lion 0
    assert set(mapping.drums_out) == set(BEAT_TRACKS)
    assert mapping.drums_out_channel == 10


@pytest.mark.parametrize("name", SHIPPED)
def test_every_shipped_mapping_has_the_common_layout(name: str) -> None:
    """Every kit steps on the kick, reaches all five stances and all five gestures, has an
    accent and a tap, and times on the hi-hat pedal."""
    mapping = load_mapping(shipped_mapping(name))
    bound = list(mapping.notes.values())
    assert mapping.notes[36].command == "step"
    assert {b.form for b in bound if b.command == "stance"} == {1, 2, 3, 4, 5}
    assert {b.form for b in bound if b.command == "gesture"} == {1, 2, 3, 4, 5}
    commands = {b.command for b in bound}
    assert {"accent", "tap", "phrase", "goal"} <= commands
    assert mapping.controls[4].command == "timing"
    assert mapping.notes[38] == parse_command("gesture 1", "note")
    assert mapping.notes[46].facing == 2  # the open hi-hat looks left ...
    assert 42 not in mapping.notes and 44 not in mapping.notes  # ... the closed one keeps time


@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_phrases_name_bundled_plays(name: str) -> None:
    root = MAPPINGS_DIR.parent
    for binding in load_mapping(shipped_mapping(name)).notes.values():
        if binding.command == "phrase":
            assert binding.file is not None and (root / binding.file).is_file()


def test_general_midi_is_the_default_kick_steps_snare_gestures_pedal_times() -> None:
    mapping = default_mapping()
    assert mapping == load_mapping(MAPPINGS_DIR / "general_midi.toml")
    assert mapping.name == "General MIDI drums"
    step = mapping.note(note_on(36))
    assert step is not None and step.command == "step" and step.duration == 4
    snare = mapping.note(note_on(38))
    assert snare is not None and snare.command == "gesture"
    timing = mapping.control(cc(4))
    assert timing is not None and timing.command == "timing"
    assert mapping.drums_out == DEFAULT_DRUMS_OUT
    assert mapping.note(note_on(42)) is None  # closed hi-hat: unbound


def test_roland_zones_differ_head_rim_open_closed() -> None:
    for name in ("roland_td17", "roland_td27"):
        notes = load_mapping(shipped_mapping(name)).notes
        assert [notes[n].form for n in (38, 40, 37)] == [1, 2, 3]  # head, rim, x-stick
        assert [notes[n].form for n in (48, 45, 43, 50, 47)] == [1, 2, 3, 4, 5]
        assert notes[46].command == notes[26].command == "gesture"  # hi-hat open bow, edge
        assert 42 not in notes and 22 not in notes  # closed bow, edge
        assert notes[53] == parse_command("gesture 5 8", "note")  # ride bell
    td27 = load_mapping(shipped_mapping("roland_td27")).notes
    assert td27[41].form == 4 and td27[39].form == 5  # tom 4


def test_yamaha_binds_old_and_new_kick_and_snare_notes() -> None:
    notes = load_mapping(shipped_mapping("yamaha_dtx")).notes
    assert notes[33].command == notes[35].command == notes[36].command == "step"
    assert notes[31] == notes[38]


def test_missing_default_mapping_is_a_clear_mapping_error(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(bundled, "root", lambda: None)
    with pytest.raises(MappingError) as info:
        default_mapping()
    assert info.value.file == "general_midi"
    assert "the bundled mappings are missing" in info.value.reason
    assert shipped_mappings() == ()


def test_unknown_shipped_mapping_lists_the_shipped_ones() -> None:
    with pytest.raises(MappingError, match="roland_td17"):
        shipped_mapping("roland_td99")


# ------------------------------------------------------------------ the README example


def _readme_example() -> str:
    readme = (MAPPINGS_DIR / "README.md").read_text(encoding="utf-8")
    match = re.search(r"```toml\n(.*?)```", readme, re.S)
    assert match
    return match.group(1)


def test_readme_example_parses_two_drummers_two_lions() -> None:
    mapping = parse_mapping(_readme_example(), "mappings/README.md")
    assert mapping.name == "Two drummers"
    assert mapping.curve == "soft" and set(mapping.curves) == {"gentle"}
    first = note_on(38, port="TD-17:TD-17 MIDI 1 20:0", channel=10)
    second = note_on(38, port="USB MIDI Interface", channel=11)
    assert mapping.lion(first) == 0 and mapping.lion(second) == 1
    assert mapping.note(first) == parse_command("gesture 1 4", "note", curve="soft")
    shake = mapping.note(second)
    assert shake is not None and shake.form == 4 and shake.curve == "soft"
    rim = mapping.note(note_on(40, velocity=100))
    assert rim is not None and rim.curve == "gentle" and rim.facing == 4
    assert mapping.exaggeration(rim, 100) == pytest.approx(0.4)
    phrase = mapping.note(note_on(52))
    assert phrase is not None and phrase.file == "plays/lion_awakes.toml"
    assert mapping.drums_out == {"drum": 41, "strike": 37, "gong": 52, "cymbal": 49}


# ------------------------------------------------------------------ commands


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("step", Binding("step", "step", duration=4)),
        ("step 8", Binding("step", "step 8", duration=8)),
        ("Step 2 curve=hard", Binding("step", "Step 2 curve=hard", duration=2, curve="hard")),
        ("stance 3", Binding("stance", "stance 3", form=3)),
        ("gesture 2", Binding("gesture", "gesture 2", form=2, facing=4, duration=4)),
        ("gesture 2 4", Binding("gesture", "gesture 2 4", form=2, facing=4, duration=4)),
        ("gesture 1 left", Binding("gesture", "gesture 1 left", form=1, facing=2, duration=4)),
        (
            "gesture 4 RIGHT 9",
            Binding("gesture", "gesture 4 RIGHT 9", form=4, facing=3, duration=9),
        ),
        ("  accent  ", Binding("accent", "accent")),
        ("tap", Binding("tap", "tap")),
        (
            "phrase plays/my play.toml",
            Binding("phrase", "phrase plays/my play.toml", file="plays/my play.toml"),
        ),
        ("goal Home", Binding("goal", "goal Home", direction="home")),
    ],
)
def test_note_commands_parse(text: str, expected: Binding) -> None:
    assert parse_command(text, "note") == expected


@pytest.mark.parametrize(
    ("text", "low", "high"),
    [("timing", 0.0, 1.0), ("timing 1..0", 1.0, 0.0), ("exaggeration 0.2..0.8", 0.2, 0.8)],
)
def test_control_commands_parse_with_a_range(text: str, low: float, high: float) -> None:
    binding = parse_command(text, "control")
    assert (binding.command, binding.low, binding.high) == (text.split()[0], low, high)
    assert binding.level(0) == pytest.approx(low) and binding.level(127) == pytest.approx(high)
    assert binding.level(-5) == binding.level(0) and binding.level(500) == binding.level(127)


def test_gestures_take_their_forms_default_facing() -> None:
    for form, facing in DEFAULT_FACING.items():
        assert parse_command(f"gesture {form}", "note").facing == facing
    assert DEFAULT_FACING == {1: 1, 2: 4, 3: 1, 4: 1, 5: 5}


def test_the_mapping_curve_is_the_default_of_every_binding() -> None:
    assert parse_command("step", "note", curve="soft").curve == "soft"
    custom = parse_command("step curve=mine", "note", curves=(*BUILTIN_CURVES, "mine"))
    assert custom.curve == "mine"


def test_commands_are_a_table_so_a_new_one_is_a_data_edit(monkeypatch: pytest.MonkeyPatch) -> None:
    assert command_names() == tuple(COMMANDS)
    assert command_names("control") == ("timing", "exaggeration")
    assert COMMANDS["gesture"].usage == "gesture FORM [FACING] [DURATION] [curve=CURVE]"
    roar = CommandSpec("roar", "note", "the lion roars", (ArgSpec("D", "duration", False),), 2)
    monkeypatch.setitem(COMMANDS, "roar", roar)
    assert parse_command("roar", "note") == Binding("roar", "roar", duration=2)
    assert parse_command("roar 6", "note").duration == 6


@pytest.mark.parametrize(
    ("text", "on", "phrase"),
    [
        ("", "note", "empty command (known note commands: step, stance, gesture, accent, tap"),
        ("jump 3", "note", "unknown command 'jump' (known note commands: step,"),
        ("timing", "note", "'timing' needs a controller's value: bind it under controls"),
        ("step", "control", "'step' is played on a note: bind it under notes"),
        ("step 0", "note", "DURATION must be 1-9 sixteenths, found '0'"),
        ("step 10", "note", "DURATION must be 1-9 sixteenths, found '10'"),
        ("step x", "note", "unexpected argument 'x' (usage: step [DURATION] [curve=CURVE]"),
        ("stance", "note", "FORM: missing (usage: stance FORM; FORM 1-5)"),
        ("stance 6", "note", "FORM must be 1-5, found '6'"),
        ("stance left", "note", "FORM: found 'left'"),
        ("stance 2 4", "note", "unexpected argument '4' (usage: stance FORM"),
        ("gesture 0", "note", "FORM must be 1-5, found '0'"),
        ("gesture 1 sideways", "note", "FACING must be front|left|right|up|down, found 'sideways'"),
        ("gesture 4 1 4", "note", "unexpected argument '4' (usage: gesture FORM [FACING]"),
        ("gesture 1 left 4 4", "note", "unexpected argument '4'"),
        ("tap 4", "note", "'tap' takes no arguments, found '4'"),
        ("accent now", "note", "'accent' takes no arguments, found 'now'"),
        ("phrase", "note", "FILE: missing (usage: phrase FILE"),
        ("goal", "note", "WHERE: missing"),
        ("goal up", "note", "WHERE must be left|right|ahead|home, found 'up'"),
        ("step curve=wobbly", "note", "unknown curve 'wobbly' (known: linear, soft, hard, fixed)"),
        ("step speed=2", "note", "unknown option 'speed=2' (the only option is curve=CURVE)"),
        ("stance 1 curve=soft", "note", "'stance' takes no velocity, so no curve="),
        ("timing 2..0", "control", "LOW..HIGH must be two numbers in 0..1"),
        ("timing a..b", "control", "LOW..HIGH must be two numbers in 0..1"),
        ("timing 1", "control", "unexpected argument '1' (usage: timing [LOW..HIGH]"),
    ],
)
def test_bad_commands_say_what_is_wrong(text: str, on: Any, phrase: str) -> None:
    with pytest.raises(CommandError) as info:
        parse_command(text, on)
    assert phrase in str(info.value)


# ------------------------------------------------------------------ velocity curves


@pytest.mark.parametrize("curve", BUILTIN_CURVES)
def test_builtin_curves_are_monotone_and_in_range(curve: str) -> None:
    values = [velocity_exaggeration(curve, v) for v in range(128)]
    assert all(0.0 <= x <= 1.0 for x in values)
    assert all(a <= b for a, b in itertools.pairwise(values))
    assert velocity_exaggeration(curve, -3) == values[0]
    assert velocity_exaggeration(curve, 300) == values[127]


def test_builtin_curves_shapes() -> None:
    for curve in ("linear", "soft", "hard"):
        assert velocity_exaggeration(curve, 0) == 0.0
        assert velocity_exaggeration(curve, 127) == 1.0
    assert velocity_exaggeration("linear", 64) == pytest.approx(64 / 127)
    assert velocity_exaggeration("soft", 64) == pytest.approx((64 / 127) ** 0.5)
    assert velocity_exaggeration("hard", 64) == pytest.approx((64 / 127) ** 2)
    for v in range(1, 127):  # soft above linear above hard
        assert (
            velocity_exaggeration("soft", v)
            > velocity_exaggeration("linear", v)
            > velocity_exaggeration("hard", v)
        )
    assert {velocity_exaggeration("fixed", v) for v in range(128)} == {0.5}
    with pytest.raises(ValueError, match="unknown velocity curve 'loud'"):
        velocity_exaggeration("loud", 64)


def test_custom_curves_interpolate_between_points_and_hold_beyond() -> None:
    curve = Curve("mine", ((20, 0.2), (100, 0.6), (120, 1.0)))
    assert velocity_exaggeration(curve, 0) == 0.2
    assert velocity_exaggeration(curve, 60) == pytest.approx(0.4)
    assert velocity_exaggeration(curve, 110) == pytest.approx(0.8)
    assert velocity_exaggeration(curve, 127) == 1.0
    text = '[curves]\nmine = [[20, 0.2], [100, 0.6], [120, 1]]\n[notes]\n36 = "step curve=mine"\n'
    mapping = parse_mapping(text, SRC)
    step = mapping.note(note_on(36))
    assert step is not None and mapping.exaggeration(step, 60) == pytest.approx(0.4)


# ------------------------------------------------------------------ notes and routing


def test_a_note_off_never_triggers_a_binding() -> None:
    mapping = default_mapping()
    off = MidiEvent(0.0, "kit", "note_off", channel=10, note=36, velocity=64)
    assert mapping.note(off) is None
    # a note-on of velocity 0 is a note-off; the events module already says so, and even a
    # hand-made one does not trigger
    assert mapping.note(note_on(36, velocity=0)) is None
    assert mapping.note(cc(36)) is None and mapping.control(note_on(4)) is None
    clock = MidiEvent(0.0, "kit", "clock")
    assert mapping.note(clock) is None and mapping.control(clock) is None
    assert mapping.lion(clock) == 0


TWO_DRUMMERS = """\
[notes]
36 = "step"
38 = "gesture 1"
[[route]]
channel = 10
lion = 0
[[route]]
channel = 11
lion = 1
[route.notes]
38 = "gesture 4"
[[route]]
port = "td-27"
lion = 2
[[route]]
port = "TD-27"
channel = 11
lion = 3
[route.controls]
4 = "exaggeration"
"""


def test_routes_send_two_drummers_to_two_lions_by_channel() -> None:
    mapping = parse_mapping(TWO_DRUMMERS, SRC)
    one, two = note_on(38, channel=10), note_on(38, channel=11)
    assert mapping.lion(one) == 0 and mapping.lion(two) == 1
    first, second = mapping.note(one), mapping.note(two)
    assert first is not None and first.form == 1
    assert second is not None and second.form == 4  # the route's own binding beats the general
    kick = mapping.note(note_on(36, channel=11))
    assert kick is not None and kick.command == "step"  # the general one otherwise
    assert mapping.lion(note_on(38, channel=5)) == 0  # no route: lion 0


def test_routes_by_port_match_a_substring_in_any_case_and_specific_beats_general() -> None:
    mapping = parse_mapping(TWO_DRUMMERS, SRC)
    port = "TD-27:TD-27 MIDI 1 24:0"
    assert mapping.lion(note_on(38, channel=10, port=port)) == 2  # port beats channel
    assert mapping.lion(note_on(38, channel=11, port=port.lower())) == 3  # port + channel
    assert mapping.lion(note_on(38, channel=11, port="TD-17")) == 1
    both = mapping.note(note_on(38, channel=11, port=port))
    assert both is not None and both.form == 4  # lion 3's route has no notes: next route's
    pedal = cc(4, channel=11, port=port)
    control = mapping.control(pedal)
    assert control is not None and control.command == "exaggeration"
    assert mapping.control(cc(4, channel=11, port="TD-17")) is None


def test_route_order_breaks_ties_and_a_route_without_port_or_channel_takes_all() -> None:
    mapping = Mapping(
        "m",
        routes=(Route(channel=10, lion=4), Route(lion=5), Route(port="b", lion=6)),
        notes={36: parse_command("step", "note")},
    )
    assert mapping.lion(note_on(36, channel=10, port="a")) == 4
    assert mapping.lion(note_on(36, channel=3, port="a")) == 5
    assert mapping.lion(note_on(36, channel=10, port="b")) == 6
    tied = Mapping("m", routes=(Route(channel=10, lion=1), Route(channel=10, lion=2)))
    assert tied.lion(note_on(36)) == 1


# ------------------------------------------------------------------ files


def test_load_mapping_reads_a_file_and_names_it_by_its_stem(tmp_path: Path) -> None:
    path = tmp_path / "my_kit.toml"
    path.write_text(GOOD, encoding="utf-8")
    mapping = load_mapping(path)
    assert mapping.name == "my_kit" and mapping.source == str(path)
    assert mapping == load_mapping(str(path))
    assert mapping.curve == "linear" and mapping.drums_out == DEFAULT_DRUMS_OUT


def test_a_missing_phrase_file_is_not_a_parse_error() -> None:
    mapping = parse_mapping('[notes]\n52 = "phrase no/such/play.toml"\n', SRC)
    assert mapping.notes[52].file == "no/such/play.toml"


@pytest.mark.parametrize(
    ("make", "phrase"),
    [
        (lambda p: p / "nope.toml", "no such file"),
        (lambda p: p, "is a directory, not a mapping file"),
    ],
)
def test_unreadable_files_are_mapping_errors(tmp_path: Path, make: Any, phrase: str) -> None:
    path = make(tmp_path)
    with pytest.raises(MappingError) as info:
        load_mapping(path)
    assert info.value.file == str(path) and phrase in info.value.reason


def test_a_file_that_is_not_utf8_is_a_mapping_error(tmp_path: Path) -> None:
    path = tmp_path / "latin1.toml"
    path.write_bytes(b'name = "Caf\xe9"\n')
    with pytest.raises(MappingError, match="not UTF-8 text"):
        load_mapping(path)


# ------------------------------------------------------------------ bad mappings


@pytest.mark.parametrize(
    ("text", "where", "phrase"),
    [
        # TOML and the top level
        ('[notes]\n36 = "step', "line 2 column 11", "TOML syntax error"),
        (
            "tempo = 3\n" + GOOD,
            "top level",
            "unknown key 'tempo' (allowed: name, reference, curve, [curves], [notes], [controls],"
            " [[route]], [drums_out])",
        ),
        ("[note]\n36 = 'step'\n", "top level", "unknown table 'note'"),
        ("name = 3\n" + GOOD, "name", "must be a string, found an integer"),
        ("name = ' '\n" + GOOD, "name", "must not be empty"),
        ("reference = []\n" + GOOD, "reference", "must be a string, found an array"),
        ("", "top level", "binds nothing"),
        ("[notes]\n[controls]\n", "top level", "binds nothing"),
        # curves
        (
            "curve = 'medium'\n" + GOOD,
            "curve",
            "unknown curve 'medium' (known: linear, soft, hard, fixed)",
        ),
        ("curve = 1\n" + GOOD, "curve", "must be a curve's name (a string), found an integer"),
        ("curves = 1\n" + GOOD, "[curves]", "must be a table, found an integer"),
        ("[curves]\nsoft = [[0, 0], [127, 1]]\n" + GOOD, "[curves].soft", "is a built-in curve"),
        (
            '[curves]\n"my curve" = [[0, 0], [127, 1]]\n' + GOOD,
            "[curves].my curve",
            "must be a word",
        ),
        (
            "[curves]\nc = 3\n" + GOOD,
            "[curves].c",
            "must be an array of [velocity, exaggeration] points",
        ),
        ("[curves]\nc = [[0, 0]]\n" + GOOD, "[curves].c", "must have 2-128 points, found 1"),
        (
            "[curves]\nc = [[0, 0], 5]\n" + GOOD,
            "[curves].c point 2",
            "must be [velocity, exaggeration], found an integer",
        ),
        ("[curves]\nc = [[0, 0], [1, 2, 3]]\n" + GOOD, "[curves].c point 2", "found 3 numbers"),
        (
            "[curves]\nc = [[0, 0], [128, 1]]\n" + GOOD,
            "[curves].c point 2",
            "the velocity must be 0-127, found 128",
        ),
        (
            "[curves]\nc = [[0, 0], [1.5, 1]]\n" + GOOD,
            "[curves].c point 2",
            "the velocity must be an integer 0-127, found a float",
        ),
        (
            "[curves]\nc = [[0, 0], [127, 1.5]]\n" + GOOD,
            "[curves].c point 2",
            "the exaggeration must be in 0..1, found 1.5",
        ),
        (
            "[curves]\nc = [[0, 0], [127, nan]]\n" + GOOD,
            "[curves].c point 2",
            "the exaggeration must be in 0..1",
        ),
        (
            "[curves]\nc = [[0, 0], [127, 'x']]\n" + GOOD,
            "[curves].c point 2",
            "must be a number in 0..1, found a string",
        ),
        (
            "[curves]\nc = [[64, 0], [64, 1]]\n" + GOOD,
            "[curves].c point 2",
            "velocities must increase: 64 after 64",
        ),
        # notes and controls
        ("notes = 3\n", "[notes]", "must be a table, found an integer"),
        (
            "[notes]\n128 = 'step'\n",
            "[notes].128",
            "a key must be a note number 0-127, found '128'",
        ),
        (
            "[notes]\nkick = 'step'\n",
            "[notes].kick",
            "a key must be a note number 0-127, found 'kick'",
        ),
        ("[notes]\n-1 = 'step'\n", "[notes].-1", "a key must be a note number 0-127"),
        (
            "[controls]\n200 = 'timing'\n",
            "[controls].200",
            "a key must be a controller (CC) number 0-127",
        ),
        (
            "[notes]\n36 = 'step'\n036 = 'tap'\n",
            "[notes].036",
            "note 36 is bound twice (also as [notes].36)",
        ),
        (
            "[notes]\n36 = 4\n",
            "[notes].36",
            'must be a command such as "step 4" (a string), found an integer',
        ),
        (
            "[notes]\n36.5 = 'step'\n",
            "[notes].36",
            'must be a command such as "step 4" (a string), found a table',
        ),
        (
            "[controls]\n4 = true\n",
            "[controls].4",
            'must be a command such as "timing" (a string), found a boolean',
        ),
        (
            "[notes]\n38 = 'gestur 1'\n",
            "[notes].38",
            "unknown command 'gestur'"
            " (known note commands: step, stance, gesture, accent, tap, phrase, goal)",
        ),
        ("[notes]\n38 = 'gesture 7'\n", "[notes].38", "FORM must be 1-5, found '7'"),
        (
            "[notes]\n38 = 'gesture 1 behind'\n",
            "[notes].38",
            "FACING must be front|left|right|up|down",
        ),
        ("[notes]\n36 = 'step 32'\n", "[notes].36", "DURATION must be 1-9 sixteenths, found '32'"),
        ("[notes]\n36 = 'stance 1 2'\n", "[notes].36", "unexpected argument '2'"),
        ("[notes]\n36 = 'step curve=mine'\n", "[notes].36", "unknown curve 'mine'"),
        ("[notes]\n4 = 'timing'\n", "[notes].4", "bind it under controls, not notes"),
        ("[controls]\n4 = 'tap'\n", "[controls].4", "bind it under notes, not controls"),
        (
            "[controls]\n4 = 'timing 0..2'\n",
            "[controls].4",
            "LOW..HIGH must be two numbers in 0..1",
        ),
        # routes
        (
            "route = 3\n" + GOOD,
            "[[route]]",
            "must be an array of tables [[route]], found an integer",
        ),
        ("[route]\nlion = 1\n" + GOOD, "[[route]]", "write [[route]] (not [route])"),
        (
            GOOD + "[[route]]\nlions = 1\n",
            "[[route]] 1",
            "unknown key 'lions' (allowed: port, channel, lion, midi_offset_ms, [notes], "
            "[controls])",
        ),
        (GOOD + "[[route]]\nport = 5\n", "[[route]] 1.port", "must be a string, found an integer"),
        (GOOD + "[[route]]\nport = ''\n", "[[route]] 1.port", "must not be empty"),
        (
            GOOD + "[[route]]\nchannel = 0\n",
            "[[route]] 1.channel",
            "a channel must be 1-16, found 0",
        ),
        (
            GOOD + "[[route]]\nchannel = 17\n",
            "[[route]] 1.channel",
            "a channel must be 1-16, found 17",
        ),
        (
            GOOD + "[[route]]\nchannel = '10'\n",
            "[[route]] 1.channel",
            "a channel must be an integer 1-16, found a string",
        ),
        (GOOD + "[[route]]\nchannel = true\n", "[[route]] 1.channel", "found a boolean"),
        (GOOD + "[[route]]\nlion = -1\n", "[[route]] 1.lion", "a lion must be 0-1023, found -1"),
        (
            GOOD + "[[route]]\nlion = 1.0\n",
            "[[route]] 1.lion",
            "a lion must be an integer 0-1023, found a float",
        ),
        (
            GOOD + "[[route]]\nchannel = 2\n[[route]]\nchannel = 2\n",
            "[[route]] 2",
            "matches the same port and channel as [[route]] 1",
        ),
        (
            GOOD + "[[route]]\nport = 'A'\n[[route]]\nport = 'a'\n",
            "[[route]] 2",
            "matches the same port and channel as [[route]] 1",
        ),
        (
            GOOD + "[[route]]\nchannel = 2\n[route.notes]\n38 = 'jump'\n",
            "[[route]] 1.notes.38",
            "unknown command 'jump'",
        ),
        (
            GOOD + "[[route]]\nchannel = 2\n[route.controls]\n999 = 'timing'\n",
            "[[route]] 1.controls.999",
            "a key must be a controller (CC) number 0-127",
        ),
        (
            GOOD + "[[route]]\nchannel = 2\nnotes = 1\n",
            "[[route]] 1.notes",
            "must be a table, found an integer",
        ),
        # drums out
        ("drums_out = 1\n" + GOOD, "[drums_out]", "must be a table, found an integer"),
        (
            GOOD + "[drums_out]\nbell = 1\n",
            "[drums_out]",
            "unknown key 'bell' (allowed: drum, strike, gong, cymbal, channel)",
        ),
        (GOOD + "[drums_out]\ngong = 128\n", "[drums_out].gong", "a note must be 0-127, found 128"),
        (
            GOOD + "[drums_out]\ndrum = 'B1'\n",
            "[drums_out].drum",
            "a note must be an integer 0-127, found a string",
        ),
        (
            GOOD + "[drums_out]\nchannel = 0\n",
            "[drums_out].channel",
            "a channel must be 1-16, found 0",
        ),
    ],
)
def test_bad_mappings_name_the_place_and_the_reason(text: str, where: str, phrase: str) -> None:
    err = mapping_error(text)
    assert err.where == where
    assert phrase in err.reason


def test_drums_out_keys_left_out_take_the_general_midi_notes() -> None:
    mapping = parse_mapping(GOOD + "[drums_out]\ngong = 57\nchannel = 1\n", SRC)
    assert mapping.drums_out == {**DEFAULT_DRUMS_OUT, "gong": 57}
    assert mapping.drums_out_channel == 1


def test_a_mapping_may_bind_only_in_routes() -> None:
    mapping = parse_mapping("[[route]]\nchannel = 2\nlion = 1\n[route.notes]\n36 = 'step'\n", SRC)
    assert mapping.notes == {} and mapping.note(note_on(36, channel=2)) is not None
    assert mapping.note(note_on(36, channel=3)) is None


# ------------------------------------------------------------------ junk never crashes

_SCALARS = st.one_of(
    st.integers(-200, 200),
    st.floats(allow_nan=True, allow_infinity=True),
    st.booleans(),
    st.text(max_size=12),
    st.sampled_from(["step", "gesture 1 left 4", "timing 1..0", "stance 9", "phrase x", "soft"]),
)
_KEYS = st.one_of(
    st.sampled_from(["name", "reference", "curve", "curves", "notes", "controls", "route"]),
    st.sampled_from(["drums_out", "port", "channel", "lion", "drum", "gong", "36", "4", "x"]),
    st.integers(0, 200).map(str),
)


def _tables(depth: int) -> st.SearchStrategy[dict[str, Any]]:
    value: st.SearchStrategy[Any] = st.one_of(_SCALARS, st.lists(_SCALARS, max_size=3))
    if depth:
        value = st.one_of(value, _tables(depth - 1), st.lists(_tables(depth - 1), max_size=3))
    return st.dictionaries(_KEYS, value, max_size=5)


def _command_text() -> st.SearchStrategy[str]:
    words = st.sampled_from(
        [*COMMANDS, "left", "front", "up", "home", "1", "4", "9", "17", "0", "-1", "x",
         "curve=soft", "curve=", "=", "1..0", "2..0", "..", "0.5..0.5", "plays/a.toml"]
    )  # fmt: skip
    return st.lists(words, max_size=5).map(" ".join)


def _check(call: Any, *args: Any) -> None:
    try:
        mapping = call(*args)
    except MappingError as err:
        assert err.file == SRC and err.reason
    else:
        assert isinstance(mapping, Mapping)


@settings(max_examples=300, deadline=None)
@given(st.text(max_size=200))
def test_junk_text_raises_only_mapping_errors(text: str) -> None:
    _check(parse_mapping, text, SRC)


@settings(max_examples=300, deadline=None)
@given(_tables(2))
def test_junk_tables_raise_only_mapping_errors(table: dict[str, Any]) -> None:
    _check(mapping_from_table, table, SRC)


@settings(max_examples=300, deadline=None)
@given(st.sampled_from(["notes", "controls"]), st.integers(0, 127), _command_text())
def test_junk_commands_raise_only_mapping_errors(table: str, number: int, text: str) -> None:
    _check(mapping_from_table, {table: {str(number): text}}, SRC)


@settings(max_examples=200, deadline=None)
@given(st.data())
def test_edited_readme_example_raises_only_mapping_errors(data: st.DataObject) -> None:
    example = _readme_example()
    at = data.draw(st.integers(0, len(example) - 1))
    cut = data.draw(st.integers(0, 20))
    insert = data.draw(st.text(max_size=6))
    _check(parse_mapping, example[:at] + insert + example[at + cut :], SRC)
