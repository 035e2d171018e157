"""Benchmarks: how fast the motion engine runs and how its batched IK compares to a peer.

Benchmarks live here, not in the tests (tests check behaviour, benchmarks report numbers).
Run them with ``rhycap-live bench`` (``rhycap-live bench
[engine|ik|planner|live|render|targets] [--quick] [--json FILE]``), which calls
:func:`rhycap_live.bench.engine.run`. The IK comparison needs the optional peer ``ikpy``
(``pip install rhycap_live[bench]``); without it only our numbers are reported.
"""
