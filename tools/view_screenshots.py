"""Screenshots of recordings as a person sees them: the real Rerun viewer, as it opens a
recording, with its time cursor at the start and at the end of the run, on the first tab of the
blueprint and on the other tabs named (default "Robots" and "Maps", where the layout has them).

    python tools/view_screenshots.py RUN/recording.rrd [...] --out shots/
    python tools/view_screenshots.py --scenarios --duration 20 --out shots/   # each shipped scenario
    python tools/view_screenshots.py RUN/recording.rrd --out shots/ --times end --tabs ""  # one frame time

Without a display it starts a virtual one (`Xvfb`, its own display number; also with
VIEW_SCREENSHOTS_OWN_DISPLAY=1); the viewer renders with whatever Vulkan driver it finds
(software rendering works, slowly). The viewer is driven through `rerun viewer-mcp`, its own
control server (JSON-RPC over stdio): move the time cursor (paused), switch tabs (by editing
the blueprint's active tab), save a screenshot, profile a few frames. Each shot prints a JSON
line, also kept in OUT/shots.json: `seek_to_screenshot_s` (from moving the cursor to the
screenshot on disk, round trips included), `frame_s` (the mean duration of the next frames, from
the viewer's own profiler), the viewer's memory (`rss_mb`, `peak_rss_mb`), and where the
cursor was and whether it played when the recording had loaded (`opened_at`).

Needs: xvfb (or a display), a Vulkan driver (e.g. mesa-vulkan-drivers), rerun-sdk's `rerun`.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TIMELINE = "sim_time"
TOAST_S = 6.0


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _rerun_exe() -> str:
    here = Path(sys.executable).parent / "rerun"
    return str(here) if here.exists() else (shutil.which("rerun") or "rerun")


def _descendants(pid: int) -> list[int]:
    """pid and every process below it (the `rerun` launcher runs the viewer binary as a child)."""
    children: dict[int, list[int]] = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
            children.setdefault(int(fields[1]), []).append(int(stat.parent.name))
        except (OSError, IndexError, ValueError):
            continue
    out, todo = [], [pid]
    while todo:
        p = todo.pop()
        out.append(p)
        todo += children.get(p, [])
    return out


def _rss_mb(pid: int) -> dict[str, float]:
    """Resident and peak resident memory of the viewer (the process and its children) [MB]."""
    out = {"rss_mb": 0.0, "peak_rss_mb": 0.0}
    for p in _descendants(pid):
        try:
            for line in Path(f"/proc/{p}/status").read_text().splitlines():
                key, _, val = line.partition(":")
                if key in ("VmRSS", "VmHWM"):
                    k = "rss_mb" if key == "VmRSS" else "peak_rss_mb"
                    out[k] = round(out[k] + int(val.split()[0]) / 1024, 1)
        except OSError:
            continue
    return out


class Mcp:
    """A minimal MCP client (newline-delimited JSON-RPC over the server's stdio)."""

    def __init__(self, endpoint: str):
        self.proc = subprocess.Popen([_rerun_exe(), "viewer-mcp", "--endpoint", endpoint], stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True,
                                     env={**os.environ, "RERUN_ANALYTICS": "0"})
        self._id = 0
        self._rpc("initialize", {"protocolVersion": "2024-11-05", "capabilities": {},
                                 "clientInfo": {"name": "view_screenshots", "version": "1"}})
        self._send({"jsonrpc": "2.0", "method": "notifications/initialized"})

    def _send(self, msg: dict) -> None:
        self.proc.stdin.write(json.dumps(msg) + "\n")
        self.proc.stdin.flush()

    def _rpc(self, method: str, params: dict) -> dict:
        self._id += 1
        self._send({"jsonrpc": "2.0", "id": self._id, "method": method, "params": params})
        while True:
            line = self.proc.stdout.readline()
            if not line:
                raise RuntimeError("viewer-mcp ended")
            msg = json.loads(line)
            if msg.get("id") == self._id:
                if "error" in msg:
                    raise RuntimeError(f"{method}: {msg['error']}")
                return msg["result"]

    def tool(self, name: str, **args) -> str:
        """Call a tool; its text result (the first text item), raising on a tool error."""
        res = self._rpc("tools/call", {"name": name, "arguments": args})
        text = "\n".join(c.get("text", "") for c in res.get("content", []) if c.get("type") == "text")
        if res.get("isError"):
            raise RuntimeError(f"{name}: {text[:500]}")
        return text

    def close(self) -> None:
        self.proc.stdin.close()
        try:
            self.proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            self.proc.kill()


def _json_head(text: str) -> dict:
    """The JSON object a tool answered (its log lines, appended after it, are dropped)."""
    dec = json.JSONDecoder()
    return dec.raw_decode(text.lstrip())[0]


class Viewer:
    """The native viewer on one recording, under a virtual display unless one is given."""

    def __init__(self, rrd: Path, size: tuple[int, int], log_dir: Path):
        self.xvfb = None
        self.size = size
        env = {**os.environ, "RERUN_ANALYTICS": "0"}
        if not env.get("DISPLAY") or env.get("VIEW_SCREENSHOTS_OWN_DISPLAY"):
            display = self._free_display()
            self.xvfb = subprocess.Popen(["Xvfb", display, "-screen", "0", f"{size[0]}x{size[1]}x24", "-nolisten", "tcp"],
                                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            env["DISPLAY"] = display
            time.sleep(1.0)
        env.setdefault("WGPU_BACKEND", "vulkan")
        self.port = _free_port()
        self.log = open(log_dir / f"viewer-{rrd.parent.name}.log", "w")
        self.t_start = time.monotonic()
        self.proc = subprocess.Popen([_rerun_exe(), "--window-size", f"{size[0]}x{size[1]}", "--port", str(self.port),
                                      str(rrd)], env=env, stdout=self.log, stderr=subprocess.STDOUT)
        self.mcp = None
        deadline = time.monotonic() + 60
        while True:
            try:
                self.mcp = Mcp(f"http://127.0.0.1:{self.port}")
                self.mcp.tool("rerun_get_state")
                break
            except Exception:
                if self.mcp:
                    self.mcp.close()
                    self.mcp = None
                if time.monotonic() > deadline or self.proc.poll() is not None:
                    raise RuntimeError(f"the viewer did not come up (see {self.log.name})")
                time.sleep(1.0)

    @staticmethod
    def _free_display() -> str:
        for n in range(99, 200):
            if not Path(f"/tmp/.X11-unix/X{n}").exists() and not Path(f"/tmp/.X{n}-lock").exists():
                return f":{n}"
        raise RuntimeError("no free X display number")

    def state(self) -> dict:
        return _json_head(self.mcp.tool("rerun_get_state"))

    def wait_loaded(self, timeout_s: float = 300) -> tuple[int, int]:
        """Wait until the recording's `sim_time` range stops growing; its (min, max) [ns]."""
        last, stable = None, 0
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            rng = _sim_range(self.state())
            if os.environ.get("VIEW_SCREENSHOTS_DEBUG"):
                print(f"  {time.monotonic() - self.t_start:.1f} s: sim_time range {rng}", file=sys.stderr, flush=True)
            if rng is not None and rng == last:
                stable += 1
                if stable >= 2:
                    return rng
            else:
                stable = 0
            last = rng
            time.sleep(1.0)
        raise RuntimeError("the recording did not finish loading")

    def frames(self, n: int) -> tuple[list[float], float, str]:
        """Time n frames: each frame's duration [s], the wall time of it all [s] and how they were
        measured. Under the viewer's profiler where it answers; for frames too slow for that (its
        calls give up after some seconds), by the wall time between frames, one at a time."""
        prof = Path(tempfile.mkdtemp(prefix="view_screenshots_prof_")) / "frames.puffin"
        t0 = time.monotonic()
        try:
            try:
                self.mcp.tool("rerun_capture_profile_trace", file_path=str(prof), num_frames=n)
            except RuntimeError as e:  # the call gives up on slow frames; the capture goes on
                if "did not answer" not in str(e):
                    raise
            deadline = time.monotonic() + 900
            while not prof.exists() and time.monotonic() < deadline:
                time.sleep(0.5)
            time.sleep(0.5)
            dump = subprocess.run([_rerun_exe(), "dump-puffin", str(prof)], capture_output=True, text=True,
                                  env={**os.environ, "RERUN_ANALYTICS": "0"})
            frames = json.loads(dump.stdout)["frames"]
            return ([f["duration_ns"] / 1e9 for f in sorted(frames, key=lambda f: f["frame_index"])],
                    time.monotonic() - t0, "profiler")
        except (RuntimeError, json.JSONDecodeError, KeyError):
            pass
        finally:
            shutil.rmtree(prof.parent, ignore_errors=True)
        durations = []
        t_prev = time.monotonic()
        while len(durations) < n and time.monotonic() - t0 < 900:
            try:
                self.mcp.tool("wait_for", min_steps=1, timeout_secs=600)
            except RuntimeError as e:
                if "did not paint" in str(e) or "did not answer" in str(e):
                    continue
                raise
            now = time.monotonic()
            durations.append(now - t_prev)
            t_prev = now
        return durations, time.monotonic() - t0, "wall clock"

    def seek(self, t_ns: int) -> None:
        self.mcp.tool("rerun_set_time_cursor", timeline={"name": TIMELINE}, time={"time": int(t_ns)},
                      play_state="PLAY_STATE_PAUSED")

    def screenshot(self, path: Path, max_size: int, timeout_s: float = 900) -> None:
        """Save a screenshot of the next frame (waiting past the control call's own deadline)."""
        path.unlink(missing_ok=True)
        try:
            self.mcp.tool("rerun_save_screenshot", file_path=str(path.resolve()), max_size=max_size)
        except RuntimeError as e:
            if "did not answer" not in str(e):
                raise
        deadline = time.monotonic() + timeout_s
        while not path.exists() and time.monotonic() < deadline:
            time.sleep(0.2)
        if not path.exists():
            raise RuntimeError(f"no screenshot after {timeout_s:.0f} s")
        time.sleep(0.3)  # written by the viewer: let it finish

    def park_pointer(self) -> None:
        """Move the pointer to an empty part of the top bar, so no tooltip covers the views."""
        try:
            self.mcp.tool("hover", pos={"x": int(self.size[0] * 0.75), "y": 12})
        except RuntimeError:
            pass

    def select_tab(self, name: str) -> bool:
        """Make the blueprint tab called `name` the active one (the tab bar is not in the viewer's
        widget tree, so this edits the blueprint: the Tabs container's `active_tab`)."""
        bp = json.loads(_json_head(self.mcp.tool("rerun_get_blueprint", recording={}))["json"])
        containers = {k.lstrip("/"): v.get("ContainerBlueprint", {}) for k, v in bp.items() if k.startswith("/container/")}
        for path, c in containers.items():
            if c.get("container_kind") != "Tabs":
                continue
            for child in c.get("contents", []):
                if containers.get(child, {}).get("display_name") == name:
                    self.mcp.tool("rerun_set_blueprint", mode="partial", recording={},
                                  json=json.dumps({f"/{path}": {"ContainerBlueprint": {"active_tab": child}}}))
                    return True
        return False

    def close(self) -> None:
        if self.mcp:
            self.mcp.close()
        # The viewer binary runs under the `rerun` launcher: end it (and anything below it) by
        # pid before the launcher, then the virtual display.
        for pid in reversed(_descendants(self.proc.pid)[1:]):
            try:
                os.kill(pid, signal.SIGTERM)
            except ProcessLookupError:
                pass
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline and len(_descendants(self.proc.pid)) > 1:
            time.sleep(0.2)
        for p in (self.proc, self.xvfb):
            if p is not None and p.poll() is None:
                p.terminate()
                try:
                    p.wait(timeout=10)
                except subprocess.TimeoutExpired:
                    p.kill()
        self.log.close()


def _sim_range(state: dict) -> tuple[int, int] | None:
    """(start, end) of the `sim_time` timeline of the active recording in a get_state answer [ns]."""
    rec = _active(state)
    for tl in (rec or {}).get("timelines", []):
        rng = tl.get("time_range") or {}
        if tl.get("timeline", {}).get("name") == TIMELINE and rng:
            return int(rng.get("start", 0)), int(rng.get("end", 0))  # a zero is left out of the answer
    return None


def _active(state: dict) -> dict | None:
    return next((r for r in state.get("recordings", []) if r.get("store_id") == state.get("active_store_id")), None)


def shoot(rrd: Path, out: Path, name: str, size: tuple[int, int], max_size: int, tabs: list[str],
          settle_frames: int, times: tuple[str, ...] = ("open", "start", "end")) -> list[dict]:
    """Screenshots of one recording: as it opens, then at its start and its end, on the tab it
    opens on and on each named tab; a row per shot."""
    rows = []
    viewer = Viewer(rrd, size, out)
    try:
        lo, hi = viewer.wait_loaded()
        load_s = time.monotonic() - viewer.t_start
        rec = _active(viewer.state()) or {}
        opened = {"cursor_s": (rec.get("current_time") or {}).get("time", {}).get("time"), "play_state": rec.get("play_state")}
        if opened["cursor_s"] is not None:
            opened["cursor_s"] = int(opened["cursor_s"]) / 1e9
        print(json.dumps({"recording": str(rrd), "loaded_s": round(load_s, 1), "sim_time_s": [lo / 1e9, hi / 1e9],
                          "opened_at": opened, **_rss_mb(viewer.proc.pid)}), flush=True)

        def take(png: Path, t_ns: int | None, tab: str) -> None:
            if t_ns is not None:
                viewer.seek(t_ns)
            viewer.park_pointer()
            t0 = time.monotonic()
            viewer.screenshot(png, max_size)  # waits for a frame at the new time
            shot_s = time.monotonic() - t0
            durations, wall, how = viewer.frames(settle_frames)
            steady = sum(durations) / len(durations) if durations else float("nan")
            row = {"recording": str(rrd), "shot": str(png), "time_s": None if t_ns is None else t_ns / 1e9, "tab": tab,
                   "seek_to_screenshot_s": round(shot_s, 2), "frame_s": round(steady, 2),
                   "frames_s": [round(d, 2) for d in durations], "timed_by": how, "load_s": round(load_s, 1),
                   "opened_at": opened, **_rss_mb(viewer.proc.pid)}
            print(json.dumps(row), flush=True)
            rows.append(row)
            time.sleep(TOAST_S)  # the profiler's "saved" notice fades before the next screenshot

        if "open" in times:
            take(out / f"{name}_open.png", None, "first")
        for tab in [None, *tabs]:
            if tab is not None and not viewer.select_tab(tab):
                print(f"{rrd}: no tab {tab!r}", file=sys.stderr)
                continue
            suffix = "" if tab is None else "_" + tab.lower()
            for label, t_ns in (("start", lo), ("end", hi)):
                if label in times:
                    take(out / f"{name}_{label}{suffix}.png", t_ns, tab or "first")
    finally:
        viewer.close()
    return rows


def shipped_scenarios() -> list[Path]:
    """The scenarios under scenarios/, less includes-only files and those that wait for an
    outside program (a robot with drive: external)."""
    sys.path.insert(0, str(ROOT))
    from testbed.scenario import load_scenario
    out = []
    for p in sorted((ROOT / "scenarios").rglob("*.yaml")):
        if p.name == "base.yaml":
            continue
        try:
            if any(r.drive == "external" for r in load_scenario(p).robots):
                print(f"{p.relative_to(ROOT)}: skipped (needs an external agent)", file=sys.stderr)
                continue
        except Exception as e:  # an invalid scenario is its own finding, not this tool's
            print(f"{p.relative_to(ROOT)}: skipped ({e})", file=sys.stderr)
            continue
        out.append(p)
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0].replace("\n", " "))
    ap.add_argument("recordings", nargs="*", type=Path, help=".rrd files")
    ap.add_argument("--scenarios", nargs="*", type=Path, default=None,
                    help="run these scenarios (all shipped ones if none named) for --duration and shoot their recordings")
    ap.add_argument("--duration", type=float, default=20.0, help="sim seconds per scenario run (with --scenarios)")
    ap.add_argument("--out", type=Path, required=True, help="folder for the PNGs and shots.json")
    ap.add_argument("--size", default="1600x1000", help="viewer window, WIDTHxHEIGHT")
    ap.add_argument("--max-size", type=int, default=0, help="longest side of the saved PNGs (0: as rendered)")
    ap.add_argument("--tabs", default="Robots,Maps", help="comma-separated tab names to shoot as well ('' for none)")
    ap.add_argument("--settle-frames", type=int, default=3, help="frames averaged for the steady frame time")
    ap.add_argument("--times", default="open,start,end",
                    help="which shots: 'open' (as the viewer opens it), 'start', 'end' (comma-separated)")
    a = ap.parse_args(argv)
    a.out.mkdir(parents=True, exist_ok=True)
    size = tuple(int(v) for v in a.size.lower().split("x"))
    tabs = [t for t in a.tabs.split(",") if t]
    jobs = [(rrd, rrd.parent.name if rrd.name == "recording.rrd" else rrd.stem) for rrd in a.recordings]
    if a.scenarios is not None:
        runs = a.out / "runs"  # the short runs' outputs, kept next to their screenshots
        for scn in a.scenarios or shipped_scenarios():
            name = scn.stem if scn.parent.name == "scenarios" else f"{scn.parent.name}_{scn.stem}"
            res = subprocess.run([sys.executable, "-m", "testbed.cli", "run", str(scn), "--out", str(runs / name),
                                  "--duration", str(a.duration), "--no-progress", "--overwrite"], cwd=ROOT,
                                 capture_output=True, text=True)
            if res.returncode != 0:
                print(f"{scn}: run failed ({res.returncode}): {res.stderr.strip()[-300:]}", file=sys.stderr)
                continue
            jobs.append((runs / name / "recording.rrd", name))
    rows = []
    for rrd, name in jobs:
        try:
            rows += shoot(rrd, a.out, name, size, a.max_size, tabs, a.settle_frames, tuple(a.times.split(",")))
        except RuntimeError as e:
            print(f"{rrd}: {e}", file=sys.stderr)
    (a.out / "shots.json").write_text(json.dumps(rows, indent=1))
    return 0 if rows else 1


if __name__ == "__main__":
    sys.exit(main())
