"""ISO 2631-1 Wk weighting against the standard's table, and the comfort-reaction labels."""

from __future__ import annotations

import numpy as np
import pytest

from mounttune.metrics.comfort import comfort_reaction, wk_gain

# ISO 2631-1:1997 Table 3: weighting factors Wk ×1000 at the nominal one-third-octave frequencies
# 0.1 Hz ... 400 Hz, as printed (three significant digits, "7.9" two).
ISO_WK_TABLE = {
    0.1: "31.2", 0.125: "48.6", 0.16: "79.0", 0.2: "121", 0.25: "182", 0.315: "263", 0.4: "352",
    0.5: "418", 0.63: "459", 0.8: "477", 1.0: "482", 1.25: "484", 1.6: "494", 2.0: "531", 2.5: "631",
    3.15: "804", 4.0: "967", 5.0: "1039", 6.3: "1054", 8.0: "1036", 10.0: "988", 12.5: "902",
    16.0: "768", 20.0: "636", 25.0: "513", 31.5: "405", 40.0: "314", 50.0: "246", 63.0: "186",
    80.0: "132", 100.0: "88.7", 125.0: "54.0", 160.0: "28.5", 200.0: "15.2", 250.0: "7.9",
    315.0: "3.98", 400.0: "1.95",
}


def _half_last_digit(text: str) -> float:
    decimals = len(text.split(".")[1]) if "." in text else 0
    return 0.5 * 10.0**-decimals


def test_wk_matches_iso_2631_table() -> None:
    """Each value agrees with the table to within the table's own rounding (plus 0.1 % slack for
    the standard having evaluated at nominal rather than exact band centres in some printings)."""
    f = np.array(list(ISO_WK_TABLE))
    got = wk_gain(f) * 1000.0
    for fi, g, text in zip(f, got, ISO_WK_TABLE.values()):
        ref = float(text)
        assert abs(g - ref) <= _half_last_digit(text) + 1e-3 * ref, (fi, g, ref)


@pytest.mark.parametrize(
    "aw, label",
    [
        (0.2, "not uncomfortable"),
        (0.4, "a little uncomfortable"),
        (0.55, "a little uncomfortable / fairly uncomfortable"),
        (0.9, "fairly uncomfortable / uncomfortable"),
        (1.4, "uncomfortable / very uncomfortable"),
        (3.0, "extremely uncomfortable"),
    ],
)
def test_comfort_reactions_iso_2631_annex_c(aw: float, label: str) -> None:
    assert comfort_reaction(aw) == label
