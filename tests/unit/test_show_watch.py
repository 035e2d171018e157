"""What the show reads from a run (pure): goals and paths from plans, the lane, the HUD's
numbers, messages; and that watching changes nothing in the run."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rhycap_live.app import build_director
from rhycap_live.core.commands import PlaySettings, script_commands
from rhycap_live.core.conductor import Conductor
from rhycap_live.core.link_grid import LinkGrid, LinkSample
from rhycap_live.core.mapping import Mapping
from rhycap_live.formats.play import load_play
from rhycap_live.formats.stage import load_stage
from rhycap_live.show.watch import LANE_AHEAD, Status, Watch, action_name

REPO = Path(__file__).resolve().parents[2]


def watched(seconds: float) -> Watch:
    stage = load_stage(REPO / "plays" / "stages" / "courtyard.toml")
    director = build_director(stage)
    play = load_play(REPO / "plays" / "sneaking_lion.toml")
    director.schedule(script_commands([play], [0], PlaySettings())[0])
    conductor = Conductor(Mapping("test"), 1, play.tempo_bpm, "play")
    watch = Watch(director, conductor)
    for k in range(round(seconds * 60) + 1):
        watch.observe(director.advance(k / 60), [])
    return watch


def test_goals_paths_and_names_come_from_the_frames() -> None:
    watch = watched(1.0)
    assert watch.goals[0] == (0.0, 4.8)
    assert watch.paths[0].shape[1] == 2
    stance, gesture = watch.names(0)
    assert stance == "cat stance"  # the sneaking lion starts on AS3
    assert gesture in ("-", "aim")


def test_the_lane_shows_what_was_done_and_what_comes() -> None:
    watch = watched(1.0)
    items = watch.lane(0)
    rows = {i.row for i in items}
    assert {"stance", "ahead"} <= rows
    six = watch.sixteenth()
    ahead = [i for i in items if i.row == "ahead"]
    assert all(watch.t <= i.t <= watch.t + LANE_AHEAD * six + 1e-9 for i in ahead)
    assert all(i.length > 0 for i in items if i.row in ("stance", "gesture"))


def test_the_hud_numbers() -> None:
    watch = watched(1.0)
    status = watch.status()
    assert status.tempo_bpm == 92.0 and status.tempo_source == "play"
    # 1.0 s at 92 BPM is 6.13 sixteenths: bar 1, beat 2, sixteenth 3
    assert status.line == 6 and status.position == "1:2:3"
    assert Status(120.0, "clock", 37, "running").position == "3:2:2"
    assert watch.line_time(6) == np.float64(6 * 60 / 92 / 4)


def test_messages_stay_a_while_and_repeat_once() -> None:
    watch = watched(0.1)
    watch.say(0.0, "lion 0: no way")
    watch.say(0.0, "lion 0: no way")
    assert watch.shown_messages() == ["lion 0: no way"]
    watch.t = 100.0
    assert watch.shown_messages() == []


def test_action_names() -> None:
    assert action_name("stance", "3134") == "cat stance"
    assert action_name("gesture", "4124") == "shake"


def test_the_conductors_messages_are_read_not_taken() -> None:
    """The terminal and the window both read the conductor's messages: the watch keeps its
    own place and leaves them for the other reader."""
    watch = watched(0.1)
    watch.conductor.messages.append("phrase plays/x.toml: not found")
    frame = watch.director.advance(0.2)
    watch.observe(frame, [])
    watch.observe(watch.director.advance(0.25), [])
    assert watch.shown_messages() == ["phrase plays/x.toml: not found"]
    assert list(watch.conductor.messages) == ["phrase plays/x.toml: not found"]


def test_the_hud_says_who_holds_the_grid_and_links_peers() -> None:
    watch = watched(0.0)
    assert watch.status().link == ""  # no --link
    watch.conductor.link = LinkGrid(92.0)
    watch.conductor.follow_link(LinkSample(0.0, 2.0, 128.0, peers=2))
    status = watch.status()
    assert (status.tempo_bpm, status.tempo_source, status.link) == (128.0, "link", "link: 2 peers")
    assert status.line == -8  # line 0 on the bar at beat 4, two beats on
    assert watch.line_time(0) == 2 * 60 / 128
