"""Bad scenario files and bad command lines: one clear line each, a documented exit code, no
traceback, and nothing written. The corpus is `bad_scenarios/`: each file's first line says
which error it must give (`# error: REGEX`)."""

import re
from pathlib import Path

import pytest

from testbed import exit_codes
from testbed.cli import main

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
DEMO = ROOT / "scenarios" / "drive_demo.yaml"
CORPUS = sorted((HERE / "bad_scenarios").glob("*.yaml"))
NOT_TEXT = {"binary_file.yaml": r"binary_file\.yaml: not a scenario file: not UTF-8 text",
            "latin1_file.yaml": r"latin1_file\.yaml: not a scenario file: not UTF-8 text"}


def expected_error(path: Path) -> str:
    if path.name in NOT_TEXT:
        return NOT_TEXT[path.name]
    first = path.read_text().splitlines()[0]
    assert first.startswith("# error: "), f"{path.name}: the corpus file must say which error it gives"
    return first.removeprefix("# error: ")


def run_main(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    assert "Traceback" not in err
    return code, out, err


def test_the_corpus_is_large_enough():
    assert len(CORPUS) >= 40


@pytest.mark.parametrize("path", CORPUS, ids=[p.stem for p in CORPUS])
def test_bad_scenario_file_is_refused_by_name_and_nothing_is_written(tmp_path, capsys, path):
    out = tmp_path / "out"
    code, stdout, err = run_main(capsys, "run", path, "--out", out, "--no-progress")
    assert code == exit_codes.BAD_INPUT
    assert re.search(expected_error(path), err), err
    assert stdout == "" and not out.exists()
    code, _, err2 = run_main(capsys, "validate", path)
    assert code == exit_codes.BAD_INPUT and err2 == err


def test_validate_reports_every_problem_in_one_pass(capsys):
    code, _, err = run_main(capsys, "validate", HERE / "bad_scenarios" / "many_at_once.yaml")
    assert code == exit_codes.BAD_INPUT
    assert "(4 problems)" in err
    for where in ("name:", "robots[0].pose:", "robots[2].pose:", "mocap.latency_frames:"):
        assert f"\n  {where}" in err, where


def _existing_file(tmp):
    f = tmp / "file"
    f.write_text("x")
    return f


def _full_dir(tmp):
    d = tmp / "mine"
    d.mkdir()
    (d / "notes.txt").write_text("keep me")
    return d


# (arguments after `run DEMO`, the error, where the output would go)
BAD_RUN_ARGS = [
    (lambda t: ["--out", _existing_file(t)], r"exists and is not a folder"),
    (lambda t: ["--out", _existing_file(t) / "sub"], r"cannot create the folder"),
    (lambda t: ["--out", "/proc/testbed-cannot-be-here"], r"cannot create the folder"),
    (lambda t: ["--out", str(t / "a") + "\0b"], r"not a usable path"),
    (lambda t: ["--out", _full_dir(t)], r"not empty .*pass --overwrite"),
    (lambda t: ["--out", _full_dir(t), "--overwrite"], r"not a run folder .*refusing to clear it"),
    (lambda t: ["--out", t / "o", "--set", "physics.hz"], r"--set 'physics\.hz': expected PATH=VALUE"),
    (lambda t: ["--out", t / "o", "--set", "robots.r9.pose=[0, 0, 0]"], r"no item with id 'r9'"),
    (lambda t: ["--out", t / "o", "--set", "physics.hz=[1"], r"value is not valid YAML"),
    (lambda t: ["--out", t / "o", "--set", "robots[7].pose=[1, 1, 0]"], r"index out of range"),
    (lambda t: ["--out", t / "o", "--duration", "-1"], r"duration_s: expected greater than 0, got -1"),
    (lambda t: ["--out", t / "o", "--seed", "-2"], r"seed: expected greater than or equal to 0, got -2"),
    (lambda t: ["--out", t / "o", "--set", "robots.r0.pose=[99, 1, 0]"], r"robots\[0\]\.pose: .*does not fit inside the arena"),
]


@pytest.mark.parametrize("make,error", BAD_RUN_ARGS, ids=[e for _, e in BAD_RUN_ARGS])
def test_bad_run_arguments_are_refused_in_one_line(tmp_path, capsys, make, error):
    args = make(tmp_path)
    before = sorted(tmp_path.rglob("*"))
    code, stdout, err = run_main(capsys, "run", DEMO, "--no-progress", *args)
    assert code == exit_codes.BAD_INPUT
    assert re.search(error, err), err
    assert len(err.strip().splitlines()) <= 2, err
    assert stdout == "" and sorted(tmp_path.rglob("*")) == before, "nothing is written"


@pytest.mark.parametrize("argv", [["run"], ["frobnicate"], ["validate"], ["run", str(DEMO), "--duration", "abc"],
                                  ["run", str(DEMO), "--bogus"]])
def test_bad_command_lines_exit_2_with_usage(capsys, argv):
    with pytest.raises(SystemExit) as info:
        main(argv)
    assert info.value.code == exit_codes.BAD_INPUT
    err = capsys.readouterr().err
    assert "usage: testbed" in err and "error:" in err


def test_missing_scenario_file(tmp_path, capsys):
    code, _, err = run_main(capsys, "run", tmp_path / "nope.yaml", "--out", tmp_path / "o")
    assert code == exit_codes.BAD_INPUT and "cannot read scenario file" in err and not (tmp_path / "o").exists()


def test_an_exposed_unsigned_run_validates_when_the_scenario_accepts_the_risk_and_says_so(capsys):
    code, _, err = run_main(capsys, "validate", HERE / "bad_scenarios" / "exposed_unsigned.yaml",
                            "--set", "runtime.allow_unsigned_exposure=true")
    assert code == exit_codes.OK
    assert "runtime.host is 0.0.0.0: the run's ports are reachable from other machines (UNSIGNED" in err
