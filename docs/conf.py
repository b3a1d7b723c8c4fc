"""Sphinx configuration of the documentation site (docs/ as Markdown through MyST, the furo theme).

Build it strictly, outside docs/ (runs/ is git-ignored):

    sphinx-build -W -n --keep-going -b html docs runs/docs

The pages are read on GitHub too, so they stay plain Markdown: GitHub-style heading anchors
(``page.md#a-heading``), ordinary fenced code blocks, no directive a GitHub reader would see as
noise except the toctrees of index.md and the API pages under api/.
"""

from __future__ import annotations

import inspect
import sys
from pathlib import Path

from pygments.lexer import RegexLexer
from pygments.token import Number, Text

ROOT = Path(__file__).resolve().parents[1]
# autodoc imports the package from this checkout, also where it is not installed (-e) in the environment.
sys.path.insert(0, str(ROOT))

project = "testbed"
author = "testbed contributors"
copyright = "testbed contributors"

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.viewcode",
]

source_suffix = {".md": "markdown"}
root_doc = "index"
# images/*.json are the digests tools/doc_images.py checks the PNGs against, not pages; conf.py's
# own folder holds nothing else that is not a page.
exclude_patterns = ["_build", "images/*.json", "**/.ipynb_checkpoints"]

# Links between pages are written as GitHub renders them (`getting-started.md#running-scenarios`):
# MyST makes the same slugs for headings down to ###.
myst_heading_anchors = 3
# colon_fence: ```{eval-rst} is all the API pages need, but ::: fences read better inside lists.
myst_enable_extensions = ["colon_fence"]

# Every cross-reference must resolve (-n); those below are third-party or standard-library names
# that only intersphinx could link, and the build makes no network calls.
nitpicky = True
nitpick_ignore_regex = [
    # numpy's types in signatures and dataclass fields (np.ndarray, np.random.Generator).
    ("py:class", r"(numpy|np)(\..+)?"),
    # pydantic: Params may be a BaseModel.
    ("py:class", r"pydantic(\..+)?"),
    # Standard-library types in signatures (Path, Mapping, Sequence, socket, ...): Python's own
    # documentation is not linked without intersphinx.
    ("py:class", r"(pathlib|collections\.abc|typing|abc|socket|selectors|enum|dataclasses)\..+"),
    ("py:class", r"(Path|Mapping|Sequence|Iterator|Any|ClassVar|Literal|ABC)"),
    ("py:class", r"(int|float|str|bytes|bool|dict|list|tuple|type|object|None|NoneType)"),
    ("py:obj", r"(typing\.)?(Any|ClassVar|Literal|None)"),
]

# The protocol page's byte examples are fenced as ```hex example=NAME (tests/protocol parses that
# form): "hex" is no Pygments lexer, so it gets the small one registered in setup() below.
highlight_language = "text"

html_theme = "furo"
html_title = "testbed"
html_static_path: list[str] = []

# Each page names the members it shows (:members: on the directive, a list where only some are
# the API), and undoc-members stays off: an undocumented member is not part of what a page
# promises. No "members" default here: a default of True would override a directive's own list.
autodoc_default_options = {"show-inheritance": True}
autodoc_member_order = "bysource"
# Signatures keep their annotations; the description repeats none of them.
autodoc_typehints = "signature"
# Docstrings are the project's plain prose with ``literals``; a single-backtick name is emphasis.
default_role = None


class HexBytesLexer(RegexLexer):
    """Bytes written as two-digit hex pairs (the protocol's worked examples): numbers, nothing else."""

    name = "Hex bytes"
    aliases = ["hex"]
    tokens = {"root": [(r"[0-9a-fA-F]{2}\b", Number.Hex), (r"\s+", Text), (r".", Text)]}


def public_bases(app, name, obj, options, bases):
    """A private base class (``_Plugin``) is no page's and no import's: show the public ones it
    stands on instead (its documented members are shown on the subclass, :inherited-members:).
    "Bases: object" says nothing, so a class with no other base shows none."""
    i = 0
    while i < len(bases):
        if bases[i].__name__.startswith("_"):
            bases[i:i + 1] = list(bases[i].__bases__)
        else:
            i += 1
    if bases == [object]:
        bases.clear()


def no_type_docstring(app, what, name, obj, options, lines):
    """A constant re-exported by a package (``testbed.plugin.API_VERSION``, ``STOP``) has no
    ``#:`` comment there, and autodoc then shows its type's docstring (int's, Command's): drop
    that; the page's directive says what the constant is."""
    doc = getattr(type(obj), "__doc__", None)
    if what in ("data", "attribute") and doc and "\n".join(lines).strip() == inspect.cleandoc(doc).strip():
        lines.clear()


def setup(app):
    app.add_lexer("hex", HexBytesLexer)
    app.connect("autodoc-process-bases", public_bases)
    app.connect("autodoc-process-docstring", no_type_docstring)
