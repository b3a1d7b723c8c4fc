"""The README's links lead somewhere: every page it names exists, and every anchor is a heading
of that page (GitHub's slugs, as the README is read there; the site checks its own links)."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
README = (ROOT / "README.md").read_text()


def slug(heading: str) -> str:
    return re.sub(r"[^\w\- ]", "", heading.strip().lower()).replace(" ", "-")


def anchors(page: Path) -> set[str]:
    text = re.sub(r"^```.*?^```", "", page.read_text(), flags=re.S | re.M)
    return {slug(m.group(1)) for m in re.finditer(r"^#{1,6} (.+)$", text, re.M)}


def test_slugs_are_githubs():
    assert slug("NatNet in: `testbed mocap-bridge`, real OptiTrack to the testbed's agents") == \
        "natnet-in-testbed-mocap-bridge-real-optitrack-to-the-testbeds-agents"
    assert slug("Past the thesis: escaping the stuck equilibrium, walls (opt-in)") == \
        "past-the-thesis-escaping-the-stuck-equilibrium-walls-opt-in"


def test_every_link_of_the_readme_resolves():
    links = re.findall(r"\]\(([^)\s]+)\)", README)
    local = [u for u in links if not u.startswith(("http://", "https://", "#"))]
    assert len(local) > 15
    for url in local:
        path, _, anchor = url.partition("#")
        target = ROOT / path
        assert target.exists(), f"README links {url}: no {path}"
        if anchor:
            assert anchor in anchors(target), f"README links {url}: {path} has no heading with that anchor"
