"""README.md and docs/*.md: their links and pictures resolve, the README stays short, prose lines stay readable."""

import re
import tomllib
from pathlib import Path
from urllib.parse import unquote

import pytest

ROOT = Path(__file__).resolve().parents[2]
README = ROOT / "README.md"
DOCUMENTS = [README, *sorted((ROOT / "docs").glob("*.md"))]
MAX_README_WORDS = 2100
MAX_PROSE_LINE = 120
#: [text](target) and ![alt](target), the target up to a space (a title) or the closing parenthesis
LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")
COMMENT = re.compile(r"<!--.*?-->", re.DOTALL)


def prose(text: str) -> list[str]:
    """The lines a reader reads as text: outside fenced code blocks, not table rows, HTML comments removed."""
    lines, fenced = [], False
    for line in COMMENT.sub("", text).splitlines():
        if line.lstrip().startswith("```"):
            fenced = not fenced
            continue
        if not fenced and not line.lstrip().startswith("|"):
            lines.append(line)
    return lines


def anchors(path: Path) -> set[str]:
    """The heading anchors GitHub makes for a Markdown file: lower case, punctuation dropped, spaces to hyphens."""
    headings = re.findall(r"^#+\s+(.+?)\s*$", "\n".join(prose(path.read_text())), re.MULTILINE)
    return {re.sub(r"[^\w\- ]", "", h.lower()).replace(" ", "-") for h in headings}


def links(path: Path) -> list[str]:
    return [m.group(1) for line in prose(path.read_text()) for m in LINK.finditer(line)]


@pytest.mark.parametrize("path", DOCUMENTS, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_relative_link_and_picture_resolves(path):
    broken = []
    for target in links(path):
        if re.match(r"^[a-z]+:", target):                  # https:, mailto: (not checked offline)
            continue
        file, _, anchor = unquote(target).partition("#")
        resolved = (path.parent / file).resolve() if file else path
        if not resolved.exists():
            broken.append(f"{target}: no such file")
        elif anchor and resolved.suffix == ".md" and anchor not in anchors(resolved):
            broken.append(f"{target}: no heading #{anchor} in {resolved.name}")
    assert not broken, broken


def test_the_documents_link_to_each_other():
    """Every docs page is reachable from the README, directly or through another page."""
    reached, todo = set(), [README.resolve()]
    while todo:
        page = todo.pop()
        if page in reached:
            continue
        reached.add(page)
        for target in links(page):
            file = unquote(target).partition("#")[0]
            if file.endswith(".md") and (page.parent / file).resolve().exists():
                todo.append((page.parent / file).resolve())
    assert {p.resolve() for p in DOCUMENTS} <= reached


def test_the_readme_is_short():
    words = len(COMMENT.sub("", README.read_text()).split())
    assert words <= MAX_README_WORDS, f"README.md has {words} words: move detail to docs/"


@pytest.mark.parametrize("path", DOCUMENTS, ids=lambda p: str(p.relative_to(ROOT)))
def test_no_prose_line_is_over_the_limit(path):
    long = [f"{len(line)}: {line[:60]}..." for line in prose(path.read_text()) if len(line) > MAX_PROSE_LINE]
    assert not long, long


def test_the_readme_names_the_zip_the_build_writes():
    manifest = tomllib.loads((ROOT / "blender_manifest.toml").read_text())
    # scripts/build_extension.py: OUT/{id}-{version}-{platform with "_"}.zip, OUT = build/extension
    assert f"build/extension/{manifest['id']}-{manifest['version']}-linux_x64.zip" in README.read_text()
