"""ISO 2631-1 Wk weighting against the standard's table, and the comfort-reaction labels."""

from __future__ import annotations

import math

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


# ISO 2631-1:1997 Annex C, likely reactions to the overall weighted RMS acceleration:
#   less than 0.315 m/s² not uncomfortable; 0.315 to 0.63 a little uncomfortable; 0.5 to 1 fairly
#   uncomfortable; 0.8 to 1.6 uncomfortable; 1.25 to 2.5 very uncomfortable; greater than 2
#   extremely uncomfortable.
# Every label whose range holds the value is reported, joined by " / " in the order above. On
# either side of an edge the standard is unambiguous; exactly at an edge it is silent for the
# "to" ranges, and mounttune takes every range as [lower, upper): an edge value belongs to the
# range it opens, not to the one it closes. (At exactly 2 m/s² this reports "extremely", which
# the standard's "greater than 2" would not.) Each row: edge, label just below, label at and
# just above; "just" is one floating-point step (math.nextafter).
_NU, _LU, _FU, _U, _VU, _EU = (
    "not uncomfortable",
    "a little uncomfortable",
    "fairly uncomfortable",
    "uncomfortable",
    "very uncomfortable",
    "extremely uncomfortable",
)
ANNEX_C_EDGES = [
    (0.315, _NU, _LU),  # "not" ends, "a little" starts
    (0.5, _LU, f"{_LU} / {_FU}"),  # "fairly" starts
    (0.63, f"{_LU} / {_FU}", _FU),  # "a little" ends
    (0.8, _FU, f"{_FU} / {_U}"),  # "uncomfortable" starts
    (1.0, f"{_FU} / {_U}", _U),  # "fairly" ends
    (1.25, _U, f"{_U} / {_VU}"),  # "very" starts
    (1.6, f"{_U} / {_VU}", _VU),  # "uncomfortable" ends
    (2.0, _VU, f"{_VU} / {_EU}"),  # "extremely" starts
    (2.5, f"{_VU} / {_EU}", _EU),  # "very" ends
]


@pytest.mark.parametrize("edge, below, at_and_above", ANNEX_C_EDGES)
def test_comfort_reaction_at_annex_c_edges(edge: float, below: str, at_and_above: str) -> None:
    assert comfort_reaction(math.nextafter(edge, 0.0)) == below
    assert comfort_reaction(edge) == at_and_above
    assert comfort_reaction(math.nextafter(edge, math.inf)) == at_and_above


def test_comfort_reaction_ends_of_the_scale() -> None:
    assert comfort_reaction(0.0) == _NU
    assert comfort_reaction(1e3) == _EU
    assert comfort_reaction(math.nan) == "undefined" and comfort_reaction(math.inf) == "undefined"
