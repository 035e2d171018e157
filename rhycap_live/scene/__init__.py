"""What the show draws and the glTF export writes, as plain numpy geometry (no GL, no I/O).

Frames: metres, y up, the floor at y = 0; a lion head or a dancer at rest faces +z with its
left towards +x (the body's convention, ``core.body``).
"""
