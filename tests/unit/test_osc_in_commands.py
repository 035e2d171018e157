"""OSC in, the logic: addresses and arguments -> command texts (``osc.listen.command_text``),
the texts checked (``core.remote``), packets taken off a real UDP socket with their time
tags (``OscIn``), and the conductor taking a remote command as it takes a pad's hit."""

from __future__ import annotations

import socket
import time
from dataclasses import replace

import numpy as np
import pytest
from pythonosc.osc_bundle_builder import OscBundleBuilder
from pythonosc.osc_message_builder import OscMessageBuilder

from rhycap_live.core.commands import AccentCommand, ActionCommand, GoalCommand
from rhycap_live.core.conductor import Conductor
from rhycap_live.core.events import MidiEvent
from rhycap_live.core.mapping import CommandError
from rhycap_live.core.remote import Level, Point, RemoteCommand, parse_remote
from rhycap_live.formats.mapping import default_mapping
from rhycap_live.osc.endpoint import Target, parse_target
from rhycap_live.osc.listen import OscIn, command_text

BPM = 120.0


@pytest.mark.parametrize(
    ("address", "args", "expected"),
    [
        ("/rhycap/step", [], (0, "step", 96)),
        ("/rhycap/step", [4], (0, "step 4", 96)),
        ("/rhycap/step", [4, 1.0], (0, "step 4", 127)),
        ("/rhycap/2/step", [0.5], (2, "step", 64)),
        ("/rhycap/step", [0.0], (0, "step", None)),  # a button's release
        ("/rhycap/gesture", [1, "left", 2], (0, "gesture 1 left 2", 96)),
        ("/rhycap/stance", [3], (0, "stance 3", 96)),
        ("/rhycap/goal", ["home"], (0, "goal home", 96)),
        ("/rhycap/goal", [1.5, -2], (0, "goal 1.5 -2", 96)),
        ("/rhycap/phrase", ["plays/x.toml"], (0, "phrase plays/x.toml", 96)),
        ("/rhycap/tempo", [132.5], (0, "tempo 132.5", 96)),
        ("/rhycap/tempo", [90], (0, "tempo 90", 96)),
        ("/rhycap/1/timing", [0.25], (1, "timing 0.25", 96)),
        ("/rhycap/exaggeration", [0.9], (0, "exaggeration 0.9", 96)),  # a 32-bit float
    ],
)
def test_addresses_and_arguments_become_command_texts(
    address: str, args: list[object], expected: tuple[int, str, int | None]
) -> None:
    if address.endswith("exaggeration"):
        args = [float(np.float32(0.9))]  # as python-osc reads an OSC float
    assert command_text(address, args) == expected


@pytest.mark.parametrize(
    ("address", "args", "reason"),
    [
        ("/other/step", [], "ours start with /rhycap/"),
        ("/rhycap/jump", [], "unknown address '/rhycap/jump'"),
        ("/rhycap/x/step", [], "unknown address"),
        ("/rhycap/tempo", [], "expected one number, found none"),
        ("/rhycap/tempo", ["fast"], "expected one number, found 's'"),
        ("/rhycap/step", [4, 1.5], "velocity must be in 0..1"),
        ("/rhycap/step", [b"\x00"], "wrong argument types 'b'"),
        ("/rhycap/step", [True], "wrong argument types"),
    ],
)
def test_bad_addresses_and_arguments_say_what_is_wrong(
    address: str, args: list[object], reason: str
) -> None:
    with pytest.raises(CommandError, match=reason.replace("(", r"\(").replace(")", r"\)")):
        command_text(address, args)


def test_command_texts_are_checked_as_a_mappings_are() -> None:
    assert parse_remote("tempo 140") == Level("tempo", 140.0)
    assert parse_remote("goal 1 2") == Point(1.0, 2.0)
    assert parse_remote("gesture 2 left").facing == 2  # type: ignore[union-attr]
    for text, reason in [
        ("tempo 400", "tempo must be in 20..300"),
        ("timing 1.5", "timing must be in 0..1"),
        ("tempo", "usage: tempo BPM"),
        ("goal 1 nan", "finite"),
        ("goal up", "WHERE must be left|right|ahead|home"),
        ("stance", "FORM: missing"),
        ("stance 7", "FORM must be 1-5"),
        ("step x", "unexpected argument 'x'"),
        ("jump", "unknown command 'jump'"),
    ]:
        with pytest.raises(CommandError, match=reason):
            parse_remote(text)
    with pytest.raises(CommandError, match=r"velocity must be 1\.\.127"):
        RemoteCommand.of(0.0, "osc", 0, "step", velocity=0)


def test_listen_endpoint_defaults_to_this_machine() -> None:
    assert parse_target("9000", "--osc-in", "127.0.0.1") == Target("127.0.0.1", 9000)
    assert parse_target("0.0.0.0:9000", "--osc-in", "127.0.0.1") == Target("0.0.0.0", 9000)
    with pytest.raises(Exception, match=r"--osc-in: 'x': expected \[HOST:\]PORT"):
        parse_target("x", "--osc-in", "127.0.0.1")


def _message(address: str, *args: object) -> OscMessageBuilder:
    msg = OscMessageBuilder(address=address)
    for arg in args:
        msg.add_arg(arg)
    return msg


def test_packets_off_the_socket_are_stamped_on_arrival_or_at_their_time_tag() -> None:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    start = time.monotonic()
    osc = OscIn(Target("127.0.0.1", port), lambda: time.monotonic() - start)
    try:
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as out:
            out.sendto(_message("/rhycap/step", 2).build().dgram, ("127.0.0.1", port))
            bundle = OscBundleBuilder(time.time() + 0.5)  # half a second ahead
            bundle.add_content(_message("/rhycap/1/stance", 4).build())  # type: ignore[arg-type]
            out.sendto(bundle.build().dgram, ("127.0.0.1", port))
            far = OscBundleBuilder(time.time() + 3600.0)
            far.add_content(_message("/rhycap/step").build())  # type: ignore[arg-type]
            out.sendto(far.build().dgram, ("127.0.0.1", port))
            out.sendto(b"#bundle\x00\x00\x00", ("127.0.0.1", port))  # cut off
            out.sendto(_message("/rhycap/nope").build().dgram, ("127.0.0.1", port))
            sent = time.monotonic() - start
        got: list[object] = []
        deadline = time.monotonic() + 5.0
        while len(got) < 2 or osc.bad < 3:
            assert time.monotonic() < deadline, (got, osc.bad, osc.last_bad)
            got += osc.poll()
            time.sleep(0.01)
        assert isinstance(got[0], RemoteCommand) and isinstance(got[1], RemoteCommand)
        step, stance = got
        assert (step.text, step.lion, stance.text, stance.lion) == ("step 2", 0, "stance 4", 1)
        assert step.t == pytest.approx(sent, abs=0.05)
        assert stance.t - step.t == pytest.approx(0.5, abs=0.05)  # its time tag
        assert osc.bad == 3 and "unknown address '/rhycap/nope'" in osc.last_bad
        assert "3 bad OSC" in osc.status.state
    finally:
        osc.close()


def test_a_port_in_use_is_a_clear_error() -> None:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as taken:
        taken.bind(("127.0.0.1", 0))
        port = taken.getsockname()[1]
        with pytest.raises(Exception, match=rf"--osc-in: 127.0.0.1:{port}: cannot listen"):
            OscIn(Target("127.0.0.1", port), time.monotonic)


def conductor(lions: int = 2) -> Conductor:
    return Conductor(default_mapping(), lions, BPM)


def test_a_remote_step_is_the_pads_step_but_for_its_source() -> None:
    by_pad, by_osc = conductor(), conductor()
    for k, t in enumerate((0.01, 0.51, 1.02)):
        velocity = 60 + 20 * k
        by_pad.feed(MidiEvent(t, "kit", "note_on", 10, 36, velocity))
        hit = by_osc.feed(RemoteCommand.of(t, "OSC in", 0, "step 4", velocity))
        assert hit is not None and (hit.source, hit.command, hit.lion) == ("osc", "step 4", 0)
    pad = by_pad.due(2.0)
    osc = by_osc.due(2.0)
    assert len(pad) == len(osc) == 6  # three steps and their accents
    for a, b in zip(pad, osc, strict=True):
        assert isinstance(b, ActionCommand | AccentCommand) and b.source == "osc"
        assert replace(b, source="midi") == a


def test_remote_levels_goals_and_a_missing_lion() -> None:
    c = conductor()
    c.feed(RemoteCommand.of(0.1, "OSC in", 1, "exaggeration 0.8"))
    c.feed(RemoteCommand.of(0.1, "OSC in", 1, "timing 0.2"))
    c.feed(RemoteCommand.of(0.2, "OSC in", 0, "tempo 90"))
    c.feed(RemoteCommand.of(0.3, "OSC in", 1, "goal 1.5 -2"))
    c.feed(RemoteCommand.of(0.3, "OSC in", 0, "goal left"))
    c.feed(RemoteCommand.of(0.4, "OSC in", 5, "step"))
    assert (c.state[1].ex, c.state[1].timing) == (0.8, 0.2)
    assert c.bpm(1.0) == 90.0 and c.tempo_source == "osc"
    goals = [g for g in c.due(1.0) if isinstance(g, GoalCommand)]
    assert goals == [
        GoalCommand(0.3, 1, (1.5, -2.0), "osc"),
        GoalCommand(0.3, 0, None, "osc", "left"),
    ]
    assert "osc step: no lion 5 in this troupe" in list(c.messages)


def test_accents_coming_guesses_remote_hits_as_feed_takes_them() -> None:
    c = conductor()
    events = [
        MidiEvent(0.01, "kit", "note_on", 10, 38, 90),
        RemoteCommand.of(0.02, "OSC in", 0, "gesture 4", 110),
        RemoteCommand.of(0.03, "OSC in", 1, "exaggeration 0.3"),  # no accent
        RemoteCommand.of(0.04, "OSC in", 0, "step", 70),
    ]
    guess = c.accents_coming(events)
    for e in events:
        c.feed(e)
    due = [a for a in c.due(0.05) if isinstance(a, AccentCommand)]
    assert guess == due and len(due) == 3
    assert [a.source for a in due] == ["midi", "osc", "osc"]


def test_a_remote_phrase_starts_a_bundled_play_on_the_next_bar() -> None:
    from rhycap_live.app import load_phrases

    phrases = load_phrases(default_mapping(), bundled_too=True)
    c = Conductor(default_mapping(), 1, BPM, phrases=phrases)
    c.feed(RemoteCommand.of(0.3, "OSC in", 0, "phrase sneaking_lion"))
    started = [a for a in c.due(100.0) if isinstance(a, ActionCommand)]
    assert started and {a.source for a in started} == {"phrase"}
    assert min(a.t for a in started) == pytest.approx(2.0)  # bar 2 at 120 BPM
    c.feed(RemoteCommand.of(0.4, "OSC in", 0, "phrase no_such_play"))
    assert "phrase no_such_play: not loaded" in list(c.messages)
