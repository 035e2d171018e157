"""Smoke test of the live benchmark (``rhycap_live.bench.live``) at a small size: it runs on
the JACK server of the ``jack`` fixture (tests/conftest.py), reports the keys the report
needs, and our RtMidi queue and the show lose nothing.

Behaviour only: no timing thresholds here (benchmarks report numbers, tests check behaviour).
"""

from __future__ import annotations

from typing import Any

import pytest
from conftest import server_trouble, xfail_if_jack_ran_late

rtmidi = pytest.importorskip("rtmidi")

from rhycap_live.bench import live  # noqa: E402
from rhycap_live.core.conductor import HitRecord  # noqa: E402
from rhycap_live.core.director import ActionRecord, Frame  # noqa: E402

LATENCY_KEYS = {
    "fps", "hits", "received", "lost", "strays", "frames", "late_frames", "polled_late",
    "effect", "shown", "never_shown", "at_once", "frame_work_ms", "send_to_stamp_ms",
    "send_to_poll_ms", "send_to_frame_ms", "send_to_shown_ms", "prepare_ms", "accents_ahead",
}  # fmt: skip
LOSS_KEYS = {"receiver", "main", "sent", "received", "lost", "strays", "busy_frames",
             "send_to_receipt_ms"}  # fmt: skip


def test_bench_live_small(
    jack: dict[str, str], monkeypatch: pytest.MonkeyPatch, tmp_path_factory: pytest.TempPathFactory
) -> None:
    monkeypatch.setattr(live, "QUICK_RECEIVER_HITS", 200)
    trouble = server_trouble(tmp_path_factory)
    res = live.bench_live(quick=True, lions=1)
    lost = [run["lost"] + run["strays"] for run in res["latency"]] + [res["show_loss"]["lost"]]
    # a cycle the dummy server ran late can drop what a client had not read in it: JACK's
    # loss on a loaded machine, not ours (CI under load once lost 1 of 60 kicks)
    xfail_if_jack_ran_late(
        tmp_path_factory, trouble, any(lost), "during the benchmark",
        f"{sum(lost)} messages lost or strayed (latency runs, show): {lost}",
    )  # fmt: skip
    assert res["available"] and res["api"] == "jack"
    assert [run["fps"] for run in res["latency"]] == [60.0, 120.0]
    for run in res["latency"]:
        assert set(run) >= LATENCY_KEYS
        assert run["hits"] == live.QUICK_HITS
        assert run["lost"] == 0 and run["received"] == run["hits"] and run["strays"] == 0
        # every kick finds lion 0 free, so every one starts its own step
        assert run["shown"] == run["hits"] and run["never_shown"] == 0
        for key in ("send_to_stamp_ms", "send_to_poll_ms", "send_to_frame_ms"):
            s = run[key]
            assert s["n"] == run["hits"] and s["p50"] <= s["p99"] <= s["max"], key
        # a frame cannot show a kick before it has polled it
        assert run["send_to_shown_ms"]["p50"] >= run["send_to_frame_ms"]["p50"] - 1e-9
    show = res["show_loss"]
    assert show["sent"] == round(live.RATE * live.QUICK_LOSS_SECONDS)
    assert show["lost"] == 0 and show["hits_in_trace"] == show["sent"]
    assert show["summary"].startswith("live:")
    rows = {(r["receiver"], r["main"]): r for r in res["loss"]}
    assert set(rows) == {("queue", "busy"), ("mido", "idle"), ("mido", "busy"),
                         ("rtmidi_callback", "busy")}  # fmt: skip
    for row in rows.values():
        assert set(row) >= LOSS_KEYS
        assert row["received"] + row["lost"] == 200
    assert rows[("queue", "busy")]["lost"] == 0
    report = "\n".join(live.report_lines(res))
    assert "send -> shown (its action starts)" in report and "loss in the show" in report


def _frame(actions: tuple[ActionRecord, ...]) -> Any:
    return Frame(0.0, None, None, actions)  # type: ignore[arg-type]  # (poses unused)


def _step(t: float, dancer: int = 0, source: str = "midi") -> ActionRecord:
    return ActionRecord(dancer, "stance", "1114", t, t, t + 0.4, 0.5, 0.5, 150.0, (), source)


def _hit(t: float) -> HitRecord:
    return HitRecord(t, "kit", 1, 36, 100, "step", t)


def test_action_start_gives_each_step_to_the_newest_kick_before_it() -> None:
    effect = live.ActionStart(None, None)  # type: ignore[arg-type]  # (it needs neither)
    assert effect.shown(_frame(()), [(0, _hit(0.10)), (1, _hit(0.13))]) == []
    # a step of another dancer, or of a play, is no kick's
    assert effect.shown(_frame((_step(0.2, dancer=2), _step(0.2, source="play"))), []) == []
    # the step on the line at 0.2 is the newest waiting kick's; the older one was replaced
    assert effect.shown(_frame((_step(0.2),)), []) == [1]
    assert effect.pending == []
    # a late kick starts at once, at its own time
    assert effect.shown(_frame((_step(0.71),)), [(2, _hit(0.71))]) == [2]
    assert effect.at_once == {2}


def test_no_midi_system_is_a_note_not_a_crash(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setattr(live, "find_api", lambda: None)
    assert live.run(["--quick"]) == 0
    out = capsys.readouterr().out
    assert "skipped" in out and "jackd" in out
