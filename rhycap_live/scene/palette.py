"""Colours per lion, so a troupe is told apart: linear RGB in 0..1.

Southern lions are named by their colours (Liu Bei's gold, Guan Yu's red, Zhang Fei's black,
...); lion ``k`` takes ``PALETTES[k % len(PALETTES)]``.
"""

from __future__ import annotations

from dataclasses import dataclass

RGB = tuple[float, float, float]


@dataclass(frozen=True)
class LionPalette:
    """The colours of one lion and its two dancers.

    Attributes:
        name: what the lion is called after its colours.
        main: the head's and the costume's main colour.
        accent: the head's second colour (cheeks, horn, costume scales).
        trim: the fur trim (beard, eyebrows, the costume's edges).
        face: the face around the eyes and the mouth's inside.
        trousers: both dancers' trousers.
        shoes: both dancers' shoes.
        sash: the belt the tail dancer holds.
    """

    name: str
    main: RGB
    accent: RGB
    trim: RGB
    face: RGB
    trousers: RGB
    shoes: RGB
    sash: RGB


#: Skin of the dancers' arms and hands (linear RGB).
SKIN: RGB = (0.62, 0.40, 0.28)
#: Lion-head fixtures shared by every lion (linear RGB).
MIRROR: RGB = (0.85, 0.88, 0.92)
EYE_WHITE: RGB = (0.92, 0.92, 0.88)
PUPIL: RGB = (0.02, 0.02, 0.02)

PALETTES: tuple[LionPalette, ...] = (
    LionPalette(
        "gold (Liu Bei)",
        main=(0.90, 0.62, 0.08),
        accent=(0.75, 0.12, 0.05),
        trim=(0.95, 0.93, 0.88),
        face=(0.95, 0.85, 0.55),
        trousers=(0.80, 0.50, 0.05),
        shoes=(0.05, 0.05, 0.05),
        sash=(0.70, 0.05, 0.05),
    ),
    LionPalette(
        "red (Guan Yu)",
        main=(0.70, 0.05, 0.04),
        accent=(0.10, 0.10, 0.10),
        trim=(0.08, 0.08, 0.08),
        face=(0.85, 0.20, 0.10),
        trousers=(0.55, 0.04, 0.03),
        shoes=(0.05, 0.05, 0.05),
        sash=(0.90, 0.70, 0.10),
    ),
    LionPalette(
        "black (Zhang Fei)",
        main=(0.06, 0.06, 0.07),
        accent=(0.60, 0.60, 0.62),
        trim=(0.95, 0.95, 0.95),
        face=(0.30, 0.30, 0.32),
        trousers=(0.05, 0.05, 0.06),
        shoes=(0.80, 0.80, 0.80),
        sash=(0.70, 0.05, 0.05),
    ),
    LionPalette(
        "green (Zhao Yun)",
        main=(0.05, 0.40, 0.12),
        accent=(0.85, 0.85, 0.85),
        trim=(0.95, 0.95, 0.95),
        face=(0.30, 0.65, 0.30),
        trousers=(0.03, 0.30, 0.08),
        shoes=(0.05, 0.05, 0.05),
        sash=(0.90, 0.70, 0.10),
    ),
    LionPalette(
        "yellow-white (Huang Zhong)",
        main=(0.95, 0.85, 0.30),
        accent=(0.10, 0.30, 0.70),
        trim=(0.95, 0.95, 0.95),
        face=(0.95, 0.92, 0.70),
        trousers=(0.85, 0.75, 0.20),
        shoes=(0.05, 0.05, 0.05),
        sash=(0.10, 0.30, 0.70),
    ),
    LionPalette(
        "blue",
        main=(0.05, 0.20, 0.70),
        accent=(0.90, 0.60, 0.05),
        trim=(0.95, 0.95, 0.95),
        face=(0.40, 0.60, 0.95),
        trousers=(0.04, 0.15, 0.55),
        shoes=(0.05, 0.05, 0.05),
        sash=(0.90, 0.60, 0.05),
    ),
)


def palette_for(lion: int) -> LionPalette:
    """The palette of lion ``lion`` (0-based)."""
    return PALETTES[lion % len(PALETTES)]
