"""The architecture page's picture is the code's import graph today (tools/architecture_diagram.py):
the kept graph is the one read from the source now, and the maths imports no socket, PyBullet
or Rerun."""

import importlib.util
import io
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
spec = importlib.util.spec_from_file_location("architecture_diagram", ROOT / "tools" / "architecture_diagram.py")
arch = sys.modules["architecture_diagram"] = importlib.util.module_from_spec(spec)
spec.loader.exec_module(arch)


def test_the_kept_picture_is_the_graph_of_the_code_now():
    kept = json.loads(arch.JSON.read_text())
    moved = arch.differences(kept, arch.graph())
    assert moved == [], ("docs/images/architecture.svg no longer shows the code's imports:\n  " + "\n  ".join(moved)
                         + f"\nregenerate it with `{arch.COMMAND}`")
    assert kept["command"] == arch.COMMAND == "python tools/architecture_diagram.py write"
    assert arch.SVG.read_text().lstrip().startswith("<?xml") and "</svg>" in arch.SVG.read_text()
    page = (ROOT / "docs" / "architecture.md").read_text()
    assert "](images/architecture.svg)" in page and f"`{arch.COMMAND}`" in page


def test_the_maths_imports_neither_pybullet_nor_socket_nor_rerun():
    assert arch.maths_problems() == []
    kept = json.loads(arch.JSON.read_text())
    pure = set(kept["bands"][arch.PURE]["nodes"])
    for part in ("coverage", "tracking", "slam", "estimation", "robot", "control", "control.base", "plugin", "protocol"):
        assert f"testbed.{part}" in pure, part
    # The simulator, the sockets and the recording are where the marks say.
    assert kept["marks"]["testbed.sim"] == ["pybullet"]
    assert "socket" in kept["marks"]["testbed.transport"]
    assert "rerun" in kept["marks"]["testbed.recording"]


def test_a_forbidden_import_in_the_maths_is_caught():
    found = arch.scan()
    direct = arch.Import("testbed.tracking.ekf", "socket", True, 7)
    problems = arch.maths_problems(found + [direct])
    assert "testbed.tracking.ekf: imports socket (line 7)" in problems
    assert "testbed.tracking: loads testbed.tracking.ekf, which imports socket (line 7)" in problems
    # Through a module it loads at import: plugin.types (which control loads) importing the UDP layer.
    through = arch.Import("testbed.plugin.types", "testbed.transport.udp", False, 3)
    problems = arch.maths_problems(found + [through])
    assert any(p.startswith("testbed.plugin.types: loads testbed.transport.udp, which imports socket (line ")
               for p in problems), problems
    assert any(p.startswith("testbed.control.waypoint: loads testbed.transport.udp") for p in problems), problems


def test_a_new_import_is_caught_with_the_command_to_regenerate(monkeypatch):
    found = arch.scan()
    fake = arch.Import("testbed.coverage.grid", "testbed.transport.udp", False, 1)
    changed = arch.graph(found + [fake])
    moved = arch.differences(arch.graph(found), changed)
    assert "edge added: testbed.coverage -> testbed.transport (import)" in moved
    assert any(m.startswith("layer move: testbed.coverage: layer 0 -> ") for m in moved)
    assert "band move: testbed.coverage: 'pure maths and types (no sockets, no PyBullet)' -> " \
           "'protocol and transport (sockets)'" in moved
    lazy = arch.graph(found + [arch.Import("testbed.runner", "testbed.sim.world", False, 1)])
    assert "edge changed: testbed.runner -> testbed.sim: lazy -> import" in arch.differences(arch.graph(found), lazy)

    monkeypatch.setattr(arch, "graph", lambda: changed)
    out = io.StringIO()
    assert arch.check(out=out) == 1
    assert "edge added: testbed.coverage -> testbed.transport (import)" in out.getvalue()
    assert f"`{arch.COMMAND}`" in out.getvalue()


def test_layers_and_cycles_come_from_the_graph():
    known = ["testbed.a", "testbed.a.x", "testbed.b", "testbed.c"]
    found = [arch.Import("testbed.a.x", "testbed.b", False, 1),   # a above b above c ...
             arch.Import("testbed.b", "testbed.c", False, 1),
             arch.Import("testbed.c", "testbed.a.x", True, 9)]    # ... and c's function imports a: a cycle
    g = arch.graph(found, known)
    assert g["layers"] == [["testbed.c"], ["testbed.b"], ["testbed.a"]]
    assert g["edges"] == [["testbed.a", "testbed.b", "import"], ["testbed.b", "testbed.c", "import"],
                          ["testbed.c", "testbed.a", "lazy"]]
    assert g["cycles"] == [["testbed.a", "testbed.b", "testbed.c", "testbed.a"]]
    assert g["module_level_cycles"] == []
    # The runner starts the full stack, and both write metrics.json with testbed/run_outputs.py,
    # below them: the circle runner <-> runtime that write_metrics in runner.py made is gone.
    cycles = arch.graph()["cycles"]
    assert not any("testbed.runner" in c and "testbed.runtime" in c for c in cycles), cycles


def test_imports_are_read_as_python_runs_them():
    known = {"testbed.sim", "testbed.sim.world", "testbed.runtime", "testbed.runtime.slam_link", "testbed.cli"}
    source = ("import os\n"
              "from . import slam_link\n"
              "from ..sim.world import Arena\n"
              "def load():\n    import pybullet\n    return pybullet\n"
              "p = load()\n"
              "def later():\n    from testbed.cli import main\n"
              "if __name__ == '__main__':\n    later()\n")
    found = arch.imports_of("testbed.runtime.sim_node", source, known, is_package=False)
    assert [(i.target, i.lazy) for i in sorted(found, key=lambda i: i.line)] == [
        ("os", False), ("testbed.runtime.slam_link", False), ("testbed.sim.world", False),
        ("pybullet", False),          # imported in a function the module calls at import
        ("testbed.cli", True)]        # in a function called only when run as a script


def test_the_picture_is_the_same_bytes_for_the_same_graph(tmp_path):
    g = json.loads(arch.JSON.read_text())
    arch.save(g, tmp_path / "one.svg")
    arch.save(g, tmp_path / "two.svg")
    one = (tmp_path / "one.svg").read_bytes()
    assert one == (tmp_path / "two.svg").read_bytes()
    text = one.decode()
    assert "<dc:date>" not in text
    for v in ("coverage/", "runner.py", "control/base.py", "front ends", "pure maths and types"):
        assert v in text, v
