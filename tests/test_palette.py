"""The page's colours for every reader (issue 33): text >= 4.5:1 in both themes, and the classes told
apart under deuteranopia, protanopia and tritanopia (Machado et al. 2009's simulation at full severity,
through ``colorspacious``; distances in CAM02-UCS), each class with a shape and a symbol as well."""
from __future__ import annotations

import itertools

import numpy as np
import pytest
from colorspacious import cspace_convert, deltaE

import ftc_core
from app.contrast import LARGE_TEXT_MIN, TEXT_MIN, contrast, rgb
from app.style import (ACTUATOR_COLORS, CLASS_COLORS, CLASS_MARKERS, CLASS_NAMES, CLASS_SYMBOLS, CLASS_TINTS,
                       DISAGREE_COLORS, FOCUS_HALO, FOCUS_RING, INFEASIBLE, OFF_TINT, TEXT_ON_TINT, VERDICT_COLORS)

BACKGROUNDS = {"default": "#ffffff", "dark": "#212529"}      # Bootstrap's --bs-body-bg of each theme
DEFICIENCIES = ("deuteranomaly", "protanomaly", "tritanomaly")  # severity 100: deuteranopia, protanopia, tritanopia
MAP_MIN_DISTANCE = 20.0        # CAM02-UCS Delta E' between any two classes of a map (1 is a just-noticeable step)
LINE_MIN_DISTANCE = 20.0       # between the two actuators' curves
ALL_CLASSES = (ftc_core.NO_FAULT, *CLASS_NAMES, INFEASIBLE)


def seen(color: str, deficiency: str | None) -> np.ndarray:
    """``color`` as sRGB in [0, 1], as a reader with ``deficiency`` (``None``: normal vision) sees it."""
    c = np.array(rgb(color))
    if deficiency is None:
        return c
    cvd = {"name": "sRGB1+CVD", "cvd_type": deficiency, "severity": 100}
    return np.clip(cspace_convert(c, cvd, "sRGB1"), 0, 1)


def closest(colors, deficiency) -> float:
    """The smallest CAM02-UCS distance between two of ``colors`` as seen with ``deficiency``."""
    return min(float(deltaE(seen(a, deficiency), seen(b, deficiency), input_space="sRGB1"))
               for a, b in itertools.combinations(colors, 2))


def test_the_contrast_ratio_is_wcags():
    assert contrast("#000000", "#ffffff") == pytest.approx(21.0)
    assert contrast("#777777", "#ffffff") == pytest.approx(4.48, abs=0.01)      # the classic just-failing grey
    assert contrast("#ffffff", "#777") == contrast("#777777", "#ffffff")
    with pytest.raises(ValueError, match="#12345"):
        rgb("#12345")


@pytest.mark.parametrize("deficiency", [None, *DEFICIENCIES])
def test_the_maps_classes_stay_apart_under_each_colour_vision(deficiency):
    assert closest([CLASS_COLORS[c] for c in CLASS_NAMES], deficiency) >= MAP_MIN_DISTANCE
    assert closest(ACTUATOR_COLORS, deficiency) >= LINE_MIN_DISTANCE


def test_the_old_map_colours_would_fail_under_deuteranopia():
    # the palette before issue 33: accommodable and severe nearly alike for a deuteranope
    assert closest(["#1a9850", "#f0a000", "#d7301f"], "deuteranomaly") < MAP_MIN_DISTANCE


def test_every_class_has_a_shape_and_a_symbol_of_its_own():
    for table in (CLASS_MARKERS, CLASS_SYMBOLS):
        assert len({table[c] for c in (*CLASS_NAMES, INFEASIBLE)}) == len(CLASS_NAMES) + 1
    assert len({CLASS_SYMBOLS[c] for c in ALL_CLASSES}) == len(ALL_CLASSES)


def test_words_on_colour_are_readable_in_both_themes():
    for tint in [*CLASS_TINTS.values(), OFF_TINT, *VERDICT_COLORS.values()]:
        assert contrast(TEXT_ON_TINT, tint) >= TEXT_MIN, tint        # the badge, the chip, the timeline cells
    assert set(CLASS_TINTS) == set(ALL_CLASSES)
    for theme, bg in BACKGROUNDS.items():
        assert contrast(DISAGREE_COLORS[theme], bg) >= TEXT_MIN, theme
        ring = max(contrast(FOCUS_RING, bg), contrast(FOCUS_HALO, bg))
        assert ring >= LARGE_TEXT_MIN, theme                          # non-text contrast, 3:1
    assert contrast(FOCUS_RING, FOCUS_HALO) >= LARGE_TEXT_MIN          # the ring on its halo


def test_every_category_of_a_campaign_map_and_the_tolerance_map_has_a_shape_of_its_own():
    # issue 33: the campaign map and the tolerance map carry each class and verdict by a shape too, and
    # the legend shows it as a character; none looks like the crosses of a disagreeing cell
    from app.style import MARKER_SYMBOLS, VERDICT_MARKERS
    from app.views.campaign import CATEGORIES, COLOR_BY, MARKERS

    assert set(VERDICT_MARKERS) == set(ftc_core.VERDICTS)
    for column in COLOR_BY.values():
        shapes = [MARKERS[c] for c in CATEGORIES[column]]
        assert len(set(shapes)) == len(shapes) and "x" not in shapes, column
    assert {MARKERS[c] for c in CLASS_NAMES} == {CLASS_MARKERS[c] for c in CLASS_NAMES}   # as on the tolerance map
    used = set(MARKERS.values()) | set(CLASS_MARKERS.values())
    assert used <= set(MARKER_SYMBOLS) and len(set(MARKER_SYMBOLS.values())) == len(MARKER_SYMBOLS)
