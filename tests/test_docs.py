"""The docs site builds with every warning an error, and its Python code blocks run as written."""
from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = sorted((ROOT / "docs").glob("*.md"))
BLOCK = re.compile(r"^```python\n(.*?)^```", flags=re.S | re.M)
LINK = re.compile(r"""(?:href|src)=["']([^"']*)["']""")


def python_blocks(path: Path) -> list[str]:
    """The ```python blocks of a Markdown file, in order."""
    return BLOCK.findall(path.read_text())


def run_blocks(path: Path) -> None:
    """Run a page's blocks in turn in one namespace, as a script would (``__name__ == "__main__"``)."""
    namespace = {"__name__": "__main__"}
    for i, code in enumerate(python_blocks(path)):
        exec(compile(code, f"{path.name}, block {i + 1}", "exec"), namespace)


def internal_links(html: str) -> set[str]:
    """The relative targets of an HTML page's ``href`` and ``src`` attributes, without their ``#`` fragment
    or ``?`` query (links to other sites, ``mailto:``, ``data:`` and ``javascript:`` left out)."""
    targets = {m.split("#")[0].split("?")[0] for m in LINK.findall(html)}
    return {t for t in targets if t and not re.match(r"^(?:[a-z][a-z0-9+.-]*:|//)", t)}


@pytest.mark.slow
def test_docs_build_strict(tmp_path):
    out = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(tmp_path / "site")],
                         cwd=ROOT, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    site = tmp_path / "site"
    # site/index.html opened from disk (no web server): every internal link leads to a file, not a folder
    # (404.html is a web server's answer to any path: its links are absolute, and no page links to it)
    pages = [p for p in site.rglob("*.html") if p.name != "404.html"]
    broken = {f"{page.relative_to(site)} -> {link}" for page in pages
              for link in internal_links(page.read_text()) if not (page.parent / link).is_file()}
    assert not broken, sorted(broken)[:20]
    api = (site / "api.html").read_text()
    # the reference is generated from the docstrings: a function and a class of each layer
    for name in ("ftc_core.run.simulate", "ftc_core.scenario.Scenario", "ftc_core.regions.min_transfer_time",
                 "ftc_core.campaign.core.Campaign", "ftc_core.display.plot"):
        assert f'id="{name}"' in api, name
    # every page of docs/ is in the navigation
    nav = (ROOT / "mkdocs.yml").read_text()
    assert all(p.name in nav for p in PAGES), [p.name for p in PAGES if p.name not in nav]


def test_the_paper_map_names_every_equation():
    text = (ROOT / "docs" / "paper.md").read_text()
    rows = re.findall(r"^\| \(([0-9]+)\)(?:–\(([0-9]+)\))? \|", text, flags=re.M)
    covered = {n for a, b in rows for n in range(int(a), int(b or a) + 1)}
    assert covered == set(range(1, 16))


@pytest.mark.slow
@pytest.mark.parametrize("page", [p for p in PAGES if python_blocks(p)], ids=lambda p: p.name)
def test_docs_code_blocks_run(page):
    run_blocks(page)


def test_campaign_examples_guard_their_processes():
    # issue 18: a script that starts worker processes runs its campaign under the main guard
    for page in PAGES + [ROOT / "README.md"]:
        for code in python_blocks(page):
            if ".run(" in code and "Campaign" in code:
                assert 'if __name__ == "__main__":' in code, page.name


def test_the_tests_extending_names_exist():
    # issue 34: each path to the page names the tests that prove it; a renamed or removed test fails here
    named = re.findall(r"`(tests/[\w/]+\.py)(?:::(\w+))?`", (ROOT / "docs" / "extending.md").read_text())
    assert len(named) >= 10
    for path, test in named:
        source = (ROOT / path).read_text()
        assert not test or re.search(rf"^def {test}\(", source, flags=re.M), f"{path}::{test}"
