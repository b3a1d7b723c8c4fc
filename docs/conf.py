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
# Only .md files are pages (images/*.json are the PNGs' digests, never read as pages); the build
# output goes outside docs/ (runs/docs), but a local `-b html docs docs/_build` must not be read back.
exclude_patterns = ["_build"]

# Links between pages are written as GitHub renders them (`getting-started.md#running-scenarios`):
# MyST makes the same slugs for headings down to ###.
myst_heading_anchors = 3
# No MyST syntax extensions: the pages are CommonMark + tables as GitHub shows them (no $ maths,
# no ::: fences), and the API pages need only ```{eval-rst} and ```{toctree}, which are core.
myst_enable_extensions: list[str] = []

# Every cross-reference must resolve (-n). Those below are the standard library's and numpy's
# types in signatures: only intersphinx could link them, and the build makes no network calls.
nitpicky = True
nitpick_ignore = [
    # The standard library: Path in the run functions, Mapping / Sequence in signatures, ABC
    # as the plug-in base classes' base.
    ("py:class", "pathlib.Path"),
    ("py:class", "collections.abc.Mapping"),
    ("py:class", "collections.abc.Sequence"),
    ("py:class", "abc.ABC"),
]
nitpick_ignore_regex = [
    # numpy: Estimate.covariance (ndarray), Setup.rng (numpy.random.Generator, which autodoc
    # names by its private module numpy.random._generator).
    ("py:class", r"numpy\..+"),
]

# A fence without a language is shown as it is, as GitHub shows it (most are command output and
# layouts, not Python). The protocol page's byte examples are fenced as ```hex example=NAME
# (tests/protocol parses that form): "hex" is no Pygments lexer, so setup() registers a small one.
highlight_language = "text"

html_theme = "furo"
html_title = "testbed"
html_static_path: list[str] = []

# No defaults: each directive names what it shows (:members:, a list where only some are the API;
# :show-inheritance: where the base says something), and undoc-members stays off (an
# undocumented member is not part of what a page promises). A default "members: True" would
# even override a directive's own list.
autodoc_default_options: dict[str, str | bool] = {}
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
    stands on instead (its documented members are shown on the subclass, :inherited-members:)."""
    i = 0
    while i < len(bases):
        if bases[i].__name__.startswith("_"):
            bases[i:i + 1] = list(bases[i].__bases__)
        else:
            i += 1


def no_type_docstring(app, what, name, obj, options, lines):
    """A constant re-exported by a package (``testbed.plugin.API_VERSION``, ``STOP``) has no
    ``#:`` comment there, and autodoc then shows its type's docstring (int's, Command's): drop
    that; the page's directive says what the constant is."""
    doc = getattr(type(obj), "__doc__", None)
    if what in ("data", "attribute") and doc and "\n".join(lines).strip() == inspect.cleandoc(doc).strip():
        lines.clear()


def factory_defaults(app, what, name, obj, options, signature, return_annotation):
    """A dataclass field's default_factory shows as ``<factory>``, which is no Python expression:
    the signature parser then gives up on the whole signature (no type links, a stray ``~``)."""
    if signature and "<factory>" in signature:
        return signature.replace("<factory>", "..."), return_annotation
    return None


def setup(app):
    app.add_lexer("hex", HexBytesLexer)
    app.connect("autodoc-process-bases", public_bases)
    app.connect("autodoc-process-docstring", no_type_docstring)
    app.connect("autodoc-process-signature", factory_defaults)
