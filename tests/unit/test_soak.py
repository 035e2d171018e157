"""A long show keeps its memory flat: the histories it appends to are bounded, and a short
soak (the ``bench soak`` replay of a generated groove, at a low fps) keeps its traced memory
and every history's size flat between its first reading and the end."""

from __future__ import annotations

import tracemalloc

from rhycap_live.bench.soak import bench_soak, groove
from rhycap_live.core.conductor import MESSAGES_KEPT, Conductor
from rhycap_live.core.events import MidiEvent
from rhycap_live.formats.mapping import parse_mapping


def test_the_generated_groove_is_a_realistic_density() -> None:
    messages = groove(60.0)
    ons = [m for m in messages if m[1][0] == 0x99]
    assert 5.0 <= len(ons) / 60.0 <= 8.0  # notes a second of a rock groove at 120 BPM
    assert {m[1][1] for m in ons} >= {36, 38, 42, 46, 49}
    assert [m[0] for m in messages] == sorted(m[0] for m in messages)


def test_the_conductors_messages_are_bounded_and_each_reader_keeps_its_place() -> None:
    mapping = parse_mapping('name = "x"\n[notes]\n36 = "step"\n[[route]]\nlion = 3\n', "x.toml")
    conductor = Conductor(mapping, 1, 120.0)
    read = 0
    for k in range(1000):
        conductor.feed(MidiEvent(0.1 * k, "kit", "note_on", 10, 36, 100))
        if k == 499:
            assert len(conductor.messages.since(read)) == MESSAGES_KEPT  # a reader far behind
            read = conductor.messages.told
    assert len(conductor.messages) == MESSAGES_KEPT and conductor.messages.told == 1000
    assert conductor.messages.since(read) == list(conductor.messages)[-MESSAGES_KEPT:]
    assert conductor.messages.since(conductor.messages.told) == []


def test_a_short_soak_keeps_its_memory_and_its_histories_flat() -> None:
    """12 minutes of groove at 1 fps: the Python memory allocated from minute 8 on and still
    held at the end (traced from the first reading) is under 0.25 MB, and no history
    outgrows its bound."""

    def traced() -> float:
        if not tracemalloc.is_tracing():
            tracemalloc.start()
            return 0.0
        return tracemalloc.get_traced_memory()[0] / 2**20

    try:
        res = bench_soak(720.0, 1.0, at=480.0, rss=traced)
    finally:
        tracemalloc.stop()
    assert res["hits"] == res["notes"] > 4000
    first, end = res["first"]["sizes"], res["end"]["sizes"]
    assert res["growth_mb"] < 0.25, res
    for name, size in end.items():
        assert size <= max(first[name], 256), (name, first[name], size)
