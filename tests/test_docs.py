"""The documentation's own checks: README's findings quote the measured tables, and every relative
link of README.md and docs/*.md resolves (file, and heading anchor by GitHub's slug rules)."""
import re
from decimal import ROUND_HALF_UP, Decimal
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
DOCS = sorted((ROOT / "docs").glob("*.md"))

LINK = re.compile(r"(?<!!)\[([^\]]*)\]\(([^)\s]+)\)")
# A number in prose: not part of a word or name (RK4, C2, n41), nor of a longer number.
PROSE_NUMBER = re.compile(r"(?<![\w.])(\d+(?:\.\d+)?)(?![\w]|\.\d)")
TABLE_NUMBER = re.compile(r"\d+(?:\.\d+)?")
FENCE = re.compile(r"^(```|~~~).*?^\1", re.S | re.M)


def section(text, title):
    """The lines of the ``## title`` section of a markdown text."""
    match = re.search(rf"^## {re.escape(title)}\n(.*?)(?=^## |\Z)", text, re.S | re.M)
    assert match, f"no section '## {title}'"
    return match.group(1)


def paragraphs(text):
    """The bullets (and plain paragraphs) of a section, each joined to one line."""
    found, current = [], []
    for line in text.splitlines():
        if line.startswith("- ") or not line.strip():
            if current:
                found.append(" ".join(current))
            current = [line[2:]] if line.startswith("- ") else []
        else:
            current.append(line.strip())
    if current:
        found.append(" ".join(current))
    return [p for p in found if p.strip()]


def cited_tables(paragraph):
    """The docs/measured/*.md files a paragraph of README.md links."""
    return [ROOT / target.split("#")[0] for _, target in LINK.findall(paragraph)
            if target.startswith("docs/measured/") and target.split("#")[0].endswith(".md")]


def prose_numbers(paragraph):
    """The numbers a paragraph states, its links' targets and inline code left out."""
    text = LINK.sub(lambda m: m.group(1), paragraph)
    text = re.sub(r"`[^`]*`", " ", text)
    return PROSE_NUMBER.findall(text)


def quotes(number, table_text):
    """True if ``number`` (as written) is a number of the table rounded to the digits written: the
    table must hold at least as many decimals (0.33 quotes 0.3263; 0.0010 does not quote 0.001)."""
    decimals = len(number.partition(".")[2])
    wanted = Decimal(number)
    step = Decimal(1).scaleb(-decimals)
    for found in TABLE_NUMBER.findall(table_text):
        if len(found.partition(".")[2]) >= decimals and \
                Decimal(found).quantize(step, rounding=ROUND_HALF_UP) == wanted:
            return True
    return False


def unquoted(paragraph):
    """(the tables cited, the numbers of the paragraph none of them holds)."""
    tables = cited_tables(paragraph)
    text = "\n".join(path.read_text() for path in tables if path.is_file())
    return tables, [number for number in prose_numbers(paragraph) if not quotes(number, text)]


FINDINGS = paragraphs(section(README.read_text(), "What it finds"))


def test_findings_section_has_its_bullets():
    assert len(FINDINGS) >= 8
    assert sum(bool(prose_numbers(p)) for p in FINDINGS) >= 8


@pytest.mark.parametrize("paragraph", FINDINGS, ids=[p[:40] for p in FINDINGS])
def test_every_finding_number_is_in_a_table_it_cites(paragraph):
    if not prose_numbers(paragraph):
        return
    tables, missing = unquoted(paragraph)
    assert tables, f"numbers {prose_numbers(paragraph)} cite no docs/measured table: {paragraph[:80]}..."
    for path in tables:
        assert path.is_file(), f"cited table {path.relative_to(ROOT)} does not exist"
        assert "Written by `python benchmarks/" in path.read_text(), f"{path.name}: no script named"
    assert not missing, (f"{missing} not in {[str(p.relative_to(ROOT)) for p in tables]} "
                         f"(rounded to the digits written): {paragraph[:80]}...")


def test_a_changed_or_uncited_number_is_caught():
    """The check itself: a digit changed, or a table link dropped, fails."""
    paragraph = next(p for p in FINDINGS if "1.2485" in p)
    assert unquoted(paragraph)[1] == []
    assert "1.2495" in unquoted(paragraph.replace("1.2485", "1.2495"))[1]
    assert cited_tables(LINK.sub(lambda m: m.group(1), paragraph)) == []
    assert quotes("0.33", "| 0.3263 |") and not quotes("0.34", "| 0.3263 |")
    assert not quotes("0.0010", "0.001") and quotes("1.0010", "1.0010")


def slug(heading):
    """GitHub's anchor of a heading: lower case, markup and punctuation dropped, spaces to hyphens."""
    text = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", heading.strip().lower())
    text = re.sub(r"[^\w\- ]", "", text)
    return text.replace(" ", "-")


def anchors(path):
    """Every heading anchor of a markdown file, repeats numbered -1, -2, ... as GitHub does."""
    seen, found = {}, set()
    for line in FENCE.sub("", path.read_text()).splitlines():
        match = re.match(r"#{1,6} (.+)", line)
        if match:
            base = slug(match.group(1))
            count = seen.get(base, 0)
            seen[base] = count + 1
            found.add(base if count == 0 else f"{base}-{count}")
    found.update(re.findall(r"<a (?:id|name)=\"([^\"]+)\"", path.read_text()))  # explicit anchors
    return found


def relative_links(path):
    text = FENCE.sub("", path.read_text())
    text = re.sub(r"`[^`\n]*`", "", text)
    return [target for _, target in LINK.findall(text)
            if not re.match(r"[a-z][a-z0-9+.-]*:", target)]


def test_slug_follows_github():
    assert slug("Kernels and Laplacians (`params/kernels.yaml`)") == "kernels-and-laplacians-paramskernelsyaml"
    assert slug("A study: batches of cases") == "a-study-batches-of-cases"
    assert slug("The optimum refined by root finding") == "the-optimum-refined-by-root-finding"


@pytest.mark.parametrize("path", [README, *DOCS], ids=lambda p: str(p.relative_to(ROOT)))
def test_relative_links_resolve(path):
    broken = []
    for target in relative_links(path):
        file, _, anchor = target.partition("#")
        resolved = (path.parent / file).resolve() if file else path
        if not resolved.exists():
            broken.append(f"{target}: no file {resolved.relative_to(ROOT) if resolved.is_relative_to(ROOT) else resolved}")
        elif anchor and resolved.suffix == ".md" and anchor not in anchors(resolved):
            broken.append(f"{target}: no heading #{anchor} in {resolved.name}")
    assert not broken, f"{path.relative_to(ROOT)}: " + "; ".join(broken)
