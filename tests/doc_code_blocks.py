"""The fenced code blocks of README.md and the docs' pages, and what each of them is.

Every block says what it is, so that the documentation cannot go stale unnoticed
(docs/development.md, "Code blocks in the docs"). A block is one of:

- a shell command (`bash`, no marker before it): run by tests/docs/test_code_blocks.py
  (`pytest -m long`), a page's blocks in its order in one folder where `scenarios/`,
  `examples/`, `sweeps/`, `assets/`, `tools/` and `tests/` are the project's; each `testbed run` /
  `testbed test` for RUN_SECONDS of sim time (its own `--duration`, where it gives one, up to
  MAX_SECONDS); a `rerun FILE.rrd` (the viewer, which needs a display) checks that file with
  `rerun rrd verify`; the install (`python3 -m venv`, `. .venv/bin/activate`, `pip install`) is
  what `.ci/run` does on a fresh machine, and is skipped;
- Python (`python`, no marker): run as a script, or with pytest when it defines `test_`
  functions (its fixtures are the installed package's);
- marked by an HTML comment on the line before the fence:
  ``<!-- excerpt: PATH -->`` the block is that file's own text (which its own tests run);
  ``<!-- checked as: KIND -->`` data checked by its parser (KINDS below);
  ``<!-- run by .ci/run -->`` every line of it is a line of .ci/run;
  ``<!-- not run: REASON -->`` not run, for the reason given; its `testbed` and `tools/`
  commands are still checked against their `--help` (the subcommand and every option exist);
- `text`: output, a layout or a tree, not a program; `hex example=NAME` / `hex natnet=NAME`: a
  datagram of docs/protocol.md, decoded by tests/protocol; `{directive}`: Sphinx markup.
"""

from __future__ import annotations

import importlib.util
import re
import shlex
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RUN_SECONDS = 6.0   # the shortest that every shipped scenario's whole-run claims hold in (.ci/run)
MAX_SECONDS = 20.0  # a command's own --duration is kept up to this
KINDS = ("scenario", "sweep", "bridge-config", "expect", "pyproject", "endpoints")
MARKERS = ("excerpt", "checked as", "run by .ci/run", "not run")
#: The first commands of the README's quick start: what .ci/run does on a fresh machine.
INSTALL = ("python3 -m venv", ". .venv/bin/activate", "pip install")

_FENCE = re.compile(r"^(?P<indent> *)```(?P<info>[^`]*)$")
_MARKER = re.compile(r"^\s*<!-- (?P<what>excerpt|checked as|not run|run by \.ci/run)(?::\s*(?P<arg>.*?))?\s*-->\s*$")


@dataclass(frozen=True)
class Block:
    page: str                # relative to the project root
    line: int                # of the opening fence, 1-based
    info: str                # the fence's info string
    marker: str | None       # excerpt / checked as / run by .ci/run / not run
    arg: str                 # the marker's argument (a path, a kind, a reason)
    code: str

    @property
    def lang(self) -> str:
        return self.info.split()[0] if self.info.split() else ""

    @property
    def where(self) -> str:
        return f"{self.page}:{self.line}"


def pages() -> list[Path]:
    """The pages the tools' tables and images live on (tools/doc_pages.py)."""
    spec = importlib.util.spec_from_file_location("doc_pages", ROOT / "tools" / "doc_pages.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.pages()


def blocks(page: Path, root: Path = ROOT) -> list[Block]:
    lines = page.read_text().splitlines()
    found, k = [], 0
    while k < len(lines):
        m = _FENCE.match(lines[k])
        if not m:
            k += 1
            continue
        indent, start = len(m["indent"]), k
        body = []
        k += 1
        while k < len(lines) and lines[k].strip() != "```":
            body.append(lines[k][indent:] if lines[k][:indent].strip() == "" else lines[k])
            k += 1
        prev = next((ln for ln in reversed(lines[:start]) if ln.strip()), "")
        mk = _MARKER.match(prev)
        found.append(Block(str(page.relative_to(root)), start + 1, m["info"].strip(),
                           mk["what"] if mk else None, (mk["arg"] or "") if mk else "", "\n".join(body) + "\n"))
        k += 1
    return found


def all_blocks() -> list[Block]:
    return [b for page in pages() for b in blocks(page)]


def problem(b: Block) -> str | None:
    """What is wrong with how a block says what it is (None: nothing)."""
    if b.lang.startswith("{"):
        return None
    if b.marker == "excerpt":
        return None if (ROOT / b.arg).is_file() else f"{b.where}: excerpt of {b.arg}, which does not exist"
    if b.marker == "checked as":
        return None if b.arg in KINDS else f"{b.where}: checked as {b.arg!r}: not one of {KINDS}"
    if b.marker == "not run":
        return None if b.arg.strip() else f"{b.where}: `not run` needs its reason"
    if b.marker == "run by .ci/run":
        return None
    if b.lang == "text":
        return None
    if b.lang == "hex":
        return None if re.fullmatch(r"hex (example|natnet)=\w+", b.info) else f"{b.where}: a hex block names its datagram: ```hex example=NAME"
    if b.lang in ("bash", "python"):
        return None
    return (f"{b.where}: a ```{b.info} block says what it is: bash / python (run), text (not a program), or a"
            " marker before it (<!-- not run: why -->, <!-- excerpt: PATH -->, <!-- checked as: KIND -->, e.g. a"
            " yaml block: <!-- checked as: scenario -->)")


def commands(code: str) -> list[list[str]]:
    """The commands of a shell block: continuation lines joined, comments dropped, `&&` and `&`
    chains split; each as its words."""
    out = []
    for line in code.replace("\\\n", " ").splitlines():
        words = shlex.split(line, comments=True)
        cmd: list[str] = []
        for w in words + ["&&"]:
            if w in ("&&", "&", ";"):
                if cmd:
                    out.append(cmd)
                cmd = []
            else:
                cmd.append(w)
    return out


def is_install(cmd: list[str]) -> bool:
    return any(" ".join(cmd).startswith(p) for p in INSTALL)
