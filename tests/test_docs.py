"""The docs cite only files that exist, and their Python examples name real modules."""

from __future__ import annotations

import importlib
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = sorted(
    [ROOT / "README.md", *(ROOT / "docs").glob("*.md"), *(ROOT / "benchmarks").glob("*.md")]
)
#: a repository path in backticks: starts at a top-level folder, ends in a file name
PATH = re.compile(r"`((?:src|cpp|docs|tests|scripts|benchmarks|\.ci)/[A-Za-z0-9_./*<>{}-]+)`")
MODULE = re.compile(r"`(flexjoint(?:\.[a-z_][a-z0-9_]*)+)")


def _cited_paths(doc: Path):
    for m in PATH.finditer(doc.read_text()):
        p = m.group(1).rstrip(".,;:")
        if any(c in p for c in "*<>{}"):  # a pattern, not one file
            continue
        yield p


@pytest.mark.parametrize("doc", DOCS, ids=[d.name for d in DOCS])
def test_cited_files_exist(doc):
    missing = [p for p in _cited_paths(doc) if not (ROOT / p).exists()]
    assert not missing, f"{doc.name} cites missing files: {missing}"


@pytest.mark.parametrize("doc", DOCS, ids=[d.name for d in DOCS])
def test_cited_modules_and_names_exist(doc):
    bad = []
    for m in MODULE.finditer(doc.read_text()):
        dotted = m.group(1)
        parts = dotted.split(".")
        # the longest importable prefix, then attributes
        for k in range(len(parts), 0, -1):
            try:
                obj = importlib.import_module(".".join(parts[:k]))
            except ImportError:
                continue
            try:
                for a in parts[k:]:
                    obj = getattr(obj, a)
            except AttributeError:
                bad.append(dotted)
            break
        else:
            bad.append(dotted)
    assert not bad, f"{doc.name} names what does not exist: {sorted(set(bad))}"


def test_the_path_pattern_sees_citations():
    doc = ROOT / "docs" / "architecture.md"
    assert len(list(_cited_paths(doc))) >= 3


def test_source_names_papers_not_internal_ids():
    """Docstrings cite papers by their authors, not by an id of the project's tracker."""
    pattern = re.compile(r"\bpaper 00\d\b|\(issue \d+\)|\bissue \d+\b", re.IGNORECASE)
    hits = [
        f"{p.relative_to(ROOT)}:{i}"
        for p in sorted((ROOT / "src" / "flexjoint").rglob("*.py"))
        for i, line in enumerate(p.read_text().splitlines(), 1)
        if pattern.search(line)
    ]
    assert not hits, hits
