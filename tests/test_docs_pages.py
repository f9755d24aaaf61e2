"""The generated pages and the README carry no unformatted f-string field (a string literal that missed its
``f`` prefix prints ``{name[0]:.0f}`` to the reader instead of the number)."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
# {identifier followed by [ . } or a format spec: what Python's format fields look like, not prose or TOML/JSON
FIELD = re.compile(r"\{[A-Za-z_][A-Za-z_0-9]*(\[|\.[A-Za-z_]|\}|:[.0-9+,<>^]*[dfegs%])")


def test_no_page_prints_a_format_field():
    pages = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]
    assert len(pages) > 10
    found = []
    for page in pages:
        for n, line in enumerate(page.read_text().splitlines(), 1):
            if FIELD.search(line):
                found.append(f"{page.relative_to(ROOT)}:{n}: {FIELD.search(line).group(0)}")
    assert not found, "\n".join(found)


def test_the_pattern_finds_what_it_is_for():
    assert FIELD.search("It reaches ({fibre_ankle_at[1].label}: {100 * x:.0f} %")
    assert FIELD.search("{tilt:+.1f}") and FIELD.search("{name}")
    assert not FIELD.search("a set {1, 2} or a TOML table { a = 1 }")


def test_every_snippet_line_includes_a_file_that_exists():
    """pymdownx.snippets includes a file where a line reads exactly ``--8<-- "path"`` (optionally ``:lines``); a line
    formatted as Python (``--8 < --"path"``) is shown as it is instead (docs/guide/examples.md showed it for every
    example script)."""
    snippet = re.compile(r'^--8<-- "([^":]+)(:[0-9:]*)?"$')
    pages = sorted((ROOT / "docs").rglob("*.md"))
    broken, included = [], 0
    for page in pages:
        for n, line in enumerate(page.read_text().splitlines(), 1):
            if "--8" not in line:
                continue
            found = snippet.match(line.strip())
            if found is None or not (ROOT / found.group(1)).is_file():
                broken.append(f"{page.relative_to(ROOT)}:{n}: {line.strip()}")
            else:
                included += 1
    assert not broken, "\n".join(broken)
    assert included >= 6  # the four example scripts, the contributing guide and the changelog
