"""The documentation is for a newcomer and cites what exists: the README stays short, every file
it or the docs link or the code cites is in the repository."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]


def test_the_readme_is_a_guide_not_a_lab_notebook():
    text = (ROOT / "README.md").read_text()
    assert len(text.splitlines()) <= 250
    for phrase in ("this session", "remeasured", "sharing the CPU"):
        assert phrase not in text


def test_every_linked_file_exists():
    missing = []
    for doc in DOCS:
        for target in re.findall(r"\]\(([^)#\s]+)\)", doc.read_text()):
            if not target.startswith(("http://", "https://")) and not (doc.parent / target).exists():
                missing.append(f"{doc.relative_to(ROOT)} -> {target}")
    assert missing == []


def test_cited_documents_are_in_the_repository():
    cited = set()
    for p in [*ROOT.glob("*/**/*.py"), *DOCS]:
        if ".venv" in p.parts:
            continue
        cited |= set(re.findall(r"\b(docs/[\w./-]+\.md)\b", p.read_text(errors="ignore")))
        assert "OPERATOR_MODEL.md" not in p.read_text(errors="ignore") or p.name == "test_docs.py", p
    assert cited and all((ROOT / c).is_file() for c in cited), sorted(c for c in cited if not (ROOT / c).is_file())
