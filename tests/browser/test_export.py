"""The run's CSV download says what the page says: the timeline row by row, the verdict and the badge."""
from __future__ import annotations

import pytest

from pagetools import badge_text, outcome

pytestmark = pytest.mark.browser


def test_csv_download(open_dashboard):
    page, errors = open_dashboard()
    with page.expect_download() as info:
        page.locator("a, button", has_text="Download the run").first.click()
    text = open(info.value.path()).read()
    lines = text.splitlines()
    header = next(line for line in lines if not line.startswith("#"))
    assert header.startswith("t,x1,x2,x3")
    assert len(lines) > 20_000
    events = [line for line in lines if line.startswith("# event ")]       # the page's timeline, row by row
    assert [e.split(":")[0] for e in events] == ["# event 1", "# event 2"]
    assert "class = accommodable" in events[0] and events[0].endswith(", decisive")
    verdict, words = outcome(page)
    assert f"# verdict = {verdict}" in lines
    assert f"# badge = {badge_text(page)} | {words}" in lines             # says what the page says
    assert errors == []
