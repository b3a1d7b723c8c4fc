"""Every code block of README.md and the docs' pages is run or checked, or says why not
(tests/doc_code_blocks.py says what each kind of block gets)."""

from __future__ import annotations

import functools
import json
import os
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest
import yaml

import doc_code_blocks as D
from testbed.scenario import validate_scenario

ROOT = D.ROOT
BLOCKS = D.all_blocks()
CI = (ROOT / ".ci" / "run").read_text()


def _of(pred) -> list[D.Block]:
    return [b for b in BLOCKS if pred(b)]


def _where(b: D.Block) -> str:
    return b.where


def test_every_block_says_what_it_is():
    assert len(BLOCKS) > 40 and {b.page for b in BLOCKS} >= {"README.md", "docs/protocol.md", "docs/controllers.md"}
    assert [p for p in map(D.problem, BLOCKS) if p] == []


def test_a_block_that_says_nothing_is_caught(tmp_path):
    page = tmp_path / "p.md"
    page.write_text("text\n\n```\nsomething\n```\n\n<!-- not run: -->\n```bash\nrm -rf x\n```\n\n"
                    "<!-- checked as: poem -->\n```yaml\na: 1\n```\n\n  ```text\n  indented\n  ```\n")
    found = D.blocks(page, root=tmp_path)
    assert [(b.line, b.marker) for b in found] == [(3, None), (8, "not run"), (13, "checked as"), (17, None)]
    problems = [D.problem(b) for b in found]
    assert "says what it is" in problems[0]
    assert "says what it is" in D.problem(D.Block("p.md", 1, "yaml", None, "", "a: 1\n"))   # a yaml block says which kind
    assert "needs its reason" in problems[1]
    assert "'poem'" in problems[2]
    assert problems[3] is None and found[3].code == "indented\n"


def test_commands_are_split_as_a_shell_would():
    code = "python3 -m venv .venv && . .venv/bin/activate && pip install -e . && testbed run a.yaml --out 'runs/x y'   # note\n" \
           "rerun --serve-grpc --port 9876 &\ntestbed run b.yaml \\\n  --duration 3\n"
    assert D.commands(code) == [["python3", "-m", "venv", ".venv"], [".", ".venv/bin/activate"], ["pip", "install", "-e", "."],
                                ["testbed", "run", "a.yaml", "--out", "runs/x y"], ["rerun", "--serve-grpc", "--port", "9876"],
                                ["testbed", "run", "b.yaml", "--duration", "3"]]
    assert [D.is_install(c) for c in D.commands(code)] == [True, True, True, False, False, False]


# --- excerpts and data -------------------------------------------------------------------

@pytest.mark.parametrize("b", _of(lambda b: b.marker == "excerpt"), ids=_where)
def test_an_excerpt_is_its_files_own_text(b):
    assert b.code in (ROOT / b.arg).read_text(), f"{b.where}: the block marked as an excerpt of {b.arg} is no longer in it"


@pytest.mark.parametrize("b", _of(lambda b: b.marker == "run by .ci/run"), ids=_where)
def test_a_block_run_by_ci_is_what_ci_runs(b):
    ci_lines = {ln.strip() for ln in CI.splitlines()}
    for line in b.code.strip().splitlines():
        assert line.strip() in ci_lines, f"{b.where}: `{line}` is not a line of .ci/run"


def _check_scenario(b, tmp_path):
    validate_scenario(yaml.safe_load(b.code), source=b.where)


def _check_sweep(b, tmp_path):
    from testbed.sweep.plan import plan
    from testbed.sweep.spec import SweepSpec
    spec = SweepSpec.model_validate(yaml.safe_load(b.code))
    # Its relative scenario paths are written from sweeps/, where the shipped sweep files are.
    assert plan(spec.model_copy(update={"seeds": [1]}), ROOT / "sweeps" / "docs_example.yaml")


def _check_bridge_config(b, tmp_path):
    from testbed.natnet.bridge_config import load_bridge_file
    f = tmp_path / "lab.yaml"
    f.write_text(b.code)
    assert load_bridge_file(f).robots


def _check_expect(b, tmp_path):
    # An expect: block as a user adds it to a shipped scenario: it must validate there (its
    # metric paths are checked against what such a run produces).
    from testbed.scenario.loader import load_scenario
    f = ROOT / "scenarios" / "thesis" / f".docs_block_{os.getpid()}.yaml"
    try:
        f.write_text(yaml.safe_dump({"include": "exp5.yaml", **yaml.safe_load(b.code)}))
        assert load_scenario(f).expect
    finally:
        f.unlink(missing_ok=True)


def _check_pyproject(b, tmp_path):
    from testbed.plugin import Controller, Estimator
    from testbed.plugin.loading import GROUPS
    doc = tomllib.loads(b.code)
    groups = set(doc["project"]["entry-points"])
    assert groups and groups <= set(GROUPS.values()), groups
    assert GROUPS[Controller] in groups or GROUPS[Estimator] in groups


def _check_endpoints(b, tmp_path):
    from testbed.transport.endpoints import read_run_info
    f = tmp_path / "endpoints.json"
    f.write_text(b.code)
    info, doc = read_run_info(f), json.loads(b.code)
    assert [(e.host, e.port) for e in info.endpoints] == [(e["host"], e["port"]) for e in doc["endpoints"]]
    assert (info.run_id, info.signing, info.mocap_to_arena) == (doc["run_id"], doc["signing"], doc["mocap_to_arena"])


@pytest.mark.parametrize("b", _of(lambda b: b.marker == "checked as"), ids=_where)
def test_a_data_block_is_what_its_parser_reads(b, tmp_path):
    globals()["_check_" + b.arg.replace("-", "_")](b, tmp_path)


def test_every_kind_of_data_block_has_its_check():
    assert all(callable(globals().get("_check_" + k.replace("-", "_"))) for k in D.KINDS)


@pytest.mark.parametrize("b", _of(lambda b: b.lang == "python" and b.marker is None), ids=_where)
def test_a_python_block_compiles(b):
    compile(b.code, b.where, "exec")


# --- commands that are not run: they still exist, with the options they are given -----------

@functools.cache
def _help(*argv: str) -> str:
    """The --help text of `python -m testbed SUB` or `python tools/X.py [SUB]`, printed in this
    process (argparse prints it and exits 0): a subprocess each would cost a second of imports."""
    import contextlib
    import io
    import runpy
    prog, args = (["testbed"], list(argv[3:])) if argv[1:2] == ("-m",) else ([argv[1]], list(argv[2:]))
    out, old_argv, old_cols = io.StringIO(), sys.argv, os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = "300"
    try:
        with contextlib.redirect_stdout(out), pytest.raises(SystemExit) as ended:
            if prog == ["testbed"]:
                from testbed.cli import main
                main([*args, "--help"])
            else:
                sys.argv = [str(ROOT / prog[0]), *args, "--help"]
                runpy.run_path(str(ROOT / prog[0]), run_name="__main__")
    finally:
        sys.argv = old_argv
        if old_cols is None:
            os.environ.pop("COLUMNS", None)
        else:
            os.environ["COLUMNS"] = old_cols
    assert ended.value.code in (0, None), f"`{' '.join(argv)} --help` exited {ended.value.code}"
    return out.getvalue()


def _checkable(cmd: list[str]) -> tuple[tuple[str, ...], list[str]] | None:
    """(the program and its subcommand, to ask for --help; the rest of the words) of a
    project command, by its words alone (collection runs nothing)."""
    if cmd[0] == "testbed" and len(cmd) > 1:
        return (sys.executable, "-m", "testbed", cmd[1]), cmd[2:]
    if cmd[0] in ("python", "python3") and len(cmd) > 1 and cmd[1].startswith("tools/"):
        sub = cmd[2:3] if len(cmd) > 2 and re.fullmatch(r"[a-z][a-z_-]*", cmd[2]) else []
        return (sys.executable, cmd[1], *sub), cmd[2 + len(sub):]
    return None


def _shell_commands(bs):
    return [(b, c) for b in bs for c in D.commands(b.code) if _checkable(c)]


@pytest.mark.parametrize("b,cmd", _shell_commands(_of(lambda b: b.lang == "bash" and b.marker in (None, "not run"))),
                         ids=lambda v: v.where if isinstance(v, D.Block) else " ".join(v)[:50])
def test_a_commands_options_exist(b, cmd):
    prog, args = _checkable(cmd)
    if len(prog) == 3 and not prog[1] == "-m":                        # a tool and a word: its subcommand?
        if not re.search(rf"[{{,]{prog[2]}[,}}]", _help(*prog[:2])):
            prog, args = prog[:2], [prog[2], *args]
    text = _help(*prog)
    for opt in (o for a in args for o in re.findall(r"(?:^|[\[(|])(--[a-z][a-z-]*)", a)):
            assert re.search(rf"(^|[\s\[,]){re.escape(opt)}\b", text), f"{b.where}: `{' '.join(cmd)}`: {opt} is not an option of {' '.join(prog[1:])}"


# --- run: every shell and Python block that says nothing else -------------------------------

def _workdir(tmp_path: Path) -> Path:
    for name in ("scenarios", "examples", "sweeps", "assets", "tools", "tests"):
        (tmp_path / name).symlink_to(ROOT / name)
    return tmp_path


def _shortened(cmd: list[str]) -> list[str]:
    if cmd[:2] in (["testbed", "run"], ["testbed", "test"]):
        out, k = [], 0
        while k < len(cmd):
            if cmd[k] == "--duration":
                out += ["--duration", str(min(float(cmd[k + 1]), D.MAX_SECONDS))]
                k += 2
                continue
            out.append(cmd[k])
            k += 1
        if "--duration" not in out:
            out += ["--duration", str(D.RUN_SECONDS)]
        return out + (["--no-progress"] if cmd[1] == "run" else [])
    if cmd[0] == "rerun" and len(cmd) == 2 and cmd[1].endswith(".rrd"):
        return ["rerun", "rrd", "verify", cmd[1]]
    return cmd


_RUN_PAGES = sorted({b.page for b in BLOCKS if b.lang == "bash" and b.marker is None})


@pytest.mark.long
@pytest.mark.parametrize("page", _RUN_PAGES)
def test_a_pages_shell_blocks_run(page, tmp_path):
    # A page's blocks run in its order in one folder, as a reader types them: a later block
    # may open what an earlier one wrote (`rerun runs/demo/recording.rrd`).
    work = _workdir(tmp_path)
    env = {**os.environ, "RERUN_ANALYTICS": "0", "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}"}
    for b in (b for b in BLOCKS if b.page == page and b.lang == "bash" and b.marker is None):
        for cmd in D.commands(b.code):
            if D.is_install(cmd):
                continue
            run = _shortened(cmd)
            p = subprocess.run(run, cwd=work, capture_output=True, text=True, timeout=600, env=env)
            assert p.returncode == 0, f"{b.where}: `{' '.join(run)}` exited {p.returncode}\n{p.stdout[-2000:]}\n{p.stderr[-3000:]}"


@pytest.mark.long
@pytest.mark.parametrize("b", _of(lambda b: b.lang == "python" and b.marker is None), ids=_where)
def test_a_python_block_runs(b, tmp_path):
    work = _workdir(tmp_path)
    is_test = re.search(r"^def test_", b.code, re.M) is not None
    f = work / ("test_docs_block.py" if is_test else "docs_block.py")
    f.write_text(b.code)
    argv = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-n", "0", "--rootdir", str(work), str(f)] \
        if is_test else [sys.executable, str(f)]
    p = subprocess.run(argv, cwd=work, capture_output=True, text=True, timeout=600, env={**os.environ, "RERUN_ANALYTICS": "0"})
    assert p.returncode == 0, f"{b.where}: exited {p.returncode}\n{p.stdout[-3000:]}\n{p.stderr[-3000:]}"
    if is_test:
        assert re.search(r"\b[1-9]\d* passed", p.stdout), p.stdout[-2000:]
