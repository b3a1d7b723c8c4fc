"""The documentation's pages: the README and the docs site's Markdown. The tables, the images
and the code-block checks all read this one list."""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def pages() -> list[Path]:
    return [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]
