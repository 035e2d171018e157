"""OSC to and from the rest of a stage (a lighting desk, Resolume, TouchDesigner): the
addresses are in ``docs/osc.md``."""
