"""One run assembly: a source, the Director, a clock and a list of sinks (``loop.Run``).

Every way in (``play``, ``replay``, ``live``) builds a :class:`~rhycap_live.run.loop.Run`
and hands it to :func:`~rhycap_live.run.loop.run_frames`, which opens the sinks in one
``ExitStack`` and runs the frame loop: take what the source has due, schedule it, advance the
director, hand the frame to every sink, and (on the wall clock) draw the newest state.
"""
