"""The documentation's images, made by the commands printed beside them, and their check.

Each image a page shows (README.md or a page under docs/) is docs/images/NAME.png and an entry of
IMAGES: the run it shows (a `testbed run` command, printed right below the image) and where the viewer stands
(its window, the time cursor at the end of the run, the first tab). `write` runs the command,
takes the screenshot in the real Rerun viewer (tools/view_screenshots.py; the viewer's top bar
cut off) and keeps beside the image docs/images/NAME.json: the command and a digest of what the
image shows, taken from the run's own outputs: the final poses and the figures its views plot
(metrics.json), a hash of how they are drawn (the recording's layout, its styling, its
entities) and the viewer's version.

`check` runs each command again and compares its digest with the kept one, so that no display
is needed to tell a stale image: numbers within a tolerance (another machine's last bits), the
drawing's hash exactly. A digest that moved means the picture would not be the same: make it
again with `write` (on a machine with a display or Xvfb, and a Vulkan driver; software
rendering works).

    python tools/doc_images.py write [NAME ...]   # run, screenshot, digest (default: every image)
    python tools/doc_images.py check [NAME ...]   # exit 1 if an image is stale or unmanaged
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import re
import shlex
import subprocess
import sys
import tempfile
import uuid
from dataclasses import dataclass
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from doc_pages import pages  # noqa: E402  (a sibling module of these tools)

ROOT = Path(__file__).resolve().parents[1]
IMAGES_DIR = ROOT / "docs" / "images"


@dataclass(frozen=True)
class Image:
    name: str
    command: str                 # as the page prints it
    metrics: tuple[str, ...]     # dotted paths into metrics.json ("*" for every key) of what the views plot
    size: str = "1400x875"       # the viewer's window: labels keep their size, so a smaller window shows them larger


IMAGES = {i.name: i for i in (
    # The first 40 s of experiment 1 (500 s): a run the check can afford, with the paths,
    # the first coverage and the rings of the filters.
    Image("thesis_exp1_end", "testbed run scenarios/thesis/exp1.yaml --duration 40",
          ("coverage.final_coverage_error", "coverage.time_inside_R_s", "coverage.time_pair_beyond_R_hat_s",
           "robots.*.distance_travelled_m", "robots.*.min_distance_to_robot_m")),
    # The paper's robot experiment, whole (30 s).
    Image("tracking_two_sensors", "testbed run scenarios/tracking/two_sensors.yaml",
          ("tracking.final_error_m", "tracking.rms_error_m", "tracking.mean_nees", "tracking.final_trace_m2",
           "robots.*.distance_travelled_m")),
)}

#: How far a digest's figure may move before the image counts as stale. Lockstep runs repeat to
#: the bit on one machine; another CPU may differ in the last bits, which a run can grow; a pose
#: is compared to POSE_TOL (2 cm is a few pixels of the arena view).
REL_TOL = 0.02
POSE_TOL = 0.02
TOP_BAR_PT = 37  # the viewer's menu bar and the line under it (Rerun 0.41), in points
# Components that carry a run's data, not how it is drawn: left out of the drawing's hash.
_DATA = (":positions", ":centers", ":strips", ":translation", ":quaternion", ":data", ":start_time")
_REF = re.compile(r"(container|view)/[0-9a-f]{8}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{12}")


def _argv(command: str, out: Path, check: bool) -> list[str]:
    """The command as a process: `testbed ...` through this interpreter, into `out`."""
    words = shlex.split(command)
    if words[0] != "testbed":
        raise ValueError(f"doc_images: a command must be a `testbed ...` command, got {command!r}")
    extra = ["--out", str(out), "--overwrite", "--no-progress"]
    if check:
        # In-process runs are bit-identical to UDP (lockstep), in half the time: what the
        # README tables' short versions run too.
        extra += ["--set", "runtime.transport=inprocess"]
    return [sys.executable, "-m", "testbed", *words[1:], *extra]


def run(image: Image, out: Path, check: bool = False) -> Path:
    """Run the image's command into `out`; its output folder."""
    res = subprocess.run(_argv(image.command, out, check), cwd=ROOT, capture_output=True, text=True)
    if res.returncode != 0 or not (out / "metrics.json").exists():
        raise RuntimeError(f"{image.name}: `{image.command}` failed ({res.returncode}): {res.stderr.strip()[-800:]}")
    return out


def _pick(metrics: dict, path: str) -> dict[str, object]:
    """{dotted path: value} of one path into metrics.json, a "*" standing for every key."""
    found = {"": metrics}
    for part in path.split("."):
        nxt = {}
        for prefix, node in found.items():
            if not isinstance(node, dict):
                continue
            keys = sorted(node) if part == "*" else [part] if part in node else []
            nxt.update({f"{prefix}.{k}".lstrip("."): node[k] for k in keys})
        found = nxt
    if not found:
        raise KeyError(f"doc_images: metrics.json has no {path}")
    return found


def _canonical_blueprint(bp: dict[str, dict]) -> list:
    """The blueprint with its random ids replaced by each container's and view's place in the
    layout (depth first from the root), as sorted (entity, components) pairs."""
    children = {k.lstrip("/"): v.get("ContainerBlueprint:contents", []) for k, v in bp.items() if _REF.fullmatch(k.lstrip("/"))}
    inside = {c for cs in children.values() for c in cs}
    order: list[str] = []
    todo = sorted(r for r in children if r not in inside)[::-1]
    while todo:
        ref = todo.pop()
        if ref not in order:
            order.append(ref)
            todo += children.get(ref, [])[::-1]
    label = {ref: f"{ref.split('/')[0]}#{k}" for k, ref in enumerate(order)}
    bp = dict(bp)
    root = bp.get("/viewport", {}).get("ViewportBlueprint:root_container")
    if root is not None:  # the root's id as its 16 bytes
        bp["/viewport"] = {**bp["/viewport"], "ViewportBlueprint:root_container": f"container/{uuid.UUID(bytes=bytes(root))}"}
    text = json.dumps(bp, sort_keys=True, default=str)
    return sorted(json.loads(_REF.sub(lambda m: label.get(m.group(0), m.group(1)), text)).items())


def drawing_hash(rrd: Path) -> str:
    """A hash of how a recording is drawn: its blueprint, the static components that style it
    (colours, sizes, labels, names, markers) and the entities it has; not the run's data."""
    sys.path.insert(0, str(ROOT))
    from testbed.recording.readback import blueprint, entity_rows, static_components
    static = {e: {c: v for c, v in comps.items() if not c.endswith(_DATA)}
              for e, comps in static_components(rrd).items() if not e.startswith("/__")}
    blob = json.dumps({"blueprint": _canonical_blueprint(blueprint(rrd)), "static": static,
                       "entities": sorted(entity_rows(rrd))}, sort_keys=True, default=str)
    return "sha256:" + hashlib.sha256(blob.encode()).hexdigest()


def _round(v):
    return float(f"{v:.4g}") if isinstance(v, float) else v


def digest(image: Image, out: Path) -> dict:
    """What the image of the run in `out` shows, from the run's own outputs."""
    import rerun
    m = json.loads((out / "metrics.json").read_text())
    picked = {}
    for p in image.metrics:
        picked.update({k: _round(v) for k, v in _pick(m, p).items()})
    return {"sim_time_s": m["sim_time_s"],
            "final_poses": {rid: [round(v, 3) for v in pose] for rid, pose in m["final_poses"].items()},
            "metrics": picked, "drawing": drawing_hash(out / "recording.rrd"), "viewer": f"rerun-sdk {rerun.__version__}"}


def differences(kept: dict, now: dict) -> list[str]:
    """What moved between two digests, one line each (empty: the same picture)."""
    out = []
    for key in sorted(set(kept) | set(now)):
        a, b = kept.get(key), now.get(key)
        if key == "final_poses":
            for rid in sorted(set(a or {}) | set(b or {})):
                pa, pb = (a or {}).get(rid), (b or {}).get(rid)
                if pa is None or pb is None:
                    out.append(f"final pose of {rid}: {pa} -> {pb}")
                    continue
                dyaw = math.remainder(pb[2] - pa[2], 2 * math.pi)  # the same heading across +-pi
                if max(abs(pb[0] - pa[0]), abs(pb[1] - pa[1]), abs(dyaw)) > POSE_TOL:
                    out.append(f"final pose of {rid}: {pa} -> {pb}")
        elif key == "metrics":
            for name in sorted(set(a or {}) | set(b or {})):
                x, y = (a or {}).get(name), (b or {}).get(name)
                same = (x == y if not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in (x, y))
                        else abs(x - y) <= REL_TOL * max(abs(x), abs(y)) + 1e-12)
                if not same:
                    out.append(f"{name}: {x} -> {y}")
        elif key == "sim_time_s" and a is not None and b is not None:
            if abs(a - b) > 1e-6:
                out.append(f"sim_time_s: {a} -> {b}")
        elif a != b:
            out.append(f"{key}: {a} -> {b}" if key != "drawing" else
                       "the drawing (layout, styling or entities of the recording) changed")
    return out


def manifest_path(name: str) -> Path:
    return IMAGES_DIR / f"{name}.json"


def _without_top_bar(src: Path, dst: Path, size: tuple[int, int]) -> None:
    """The screenshot less the viewer's top bar, whose badges tell of the machine that took it
    (its renderer, its container), not of the run."""
    import cv2
    shot = cv2.imread(str(src))
    cv2.imwrite(str(dst), shot[round(TOP_BAR_PT * shot.shape[0] / size[1]):])


def write(names: list[str], keep: Path | None = None) -> None:
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import view_screenshots
    IMAGES_DIR.mkdir(parents=True, exist_ok=True)
    for name in names:
        image = IMAGES[name]
        with tempfile.TemporaryDirectory(prefix="doc_images_") as d:
            work = Path(d) if keep is None else keep / name
            out = run(image, work / "run")
            size = tuple(int(v) for v in image.size.split("x"))
            view_screenshots.shoot(out / "recording.rrd", work, name, size, 0, [], 1, ("end",))
            _without_top_bar(work / f"{name}_end.png", IMAGES_DIR / f"{name}.png", size)
            manifest = {"command": image.command, "viewer_window": image.size, "time_cursor": "end of the run",
                        "shown": "the viewer's window less its top bar", "digest": digest(image, out)}
            manifest_path(name).write_text(json.dumps(manifest, indent=1) + "\n")
        print(f"{IMAGES_DIR / (name + '.png')}: `{image.command}`, digest in {manifest_path(name)}")


#: Images drawn by a tool of their own, which checks them itself (NAME -> the command, printed
#: right below the image as for a run's screenshot).
DRAWN = {"architecture": "python tools/architecture_diagram.py write"}

_SHOWN = re.compile(r"!\[[^\]]*\]\((?:docs/)?images/([\w-]+)\.(?:png|svg)\)")


def page_problems(texts: dict[str, str]) -> list[str]:
    """Images a page shows without their command right below, or that no entry makes
    (`texts`: page name -> its text)."""
    problems = []
    shown: dict[str, list[str]] = {}
    for page, text in texts.items():
        lines = text.splitlines()
        for k, line in enumerate(lines):
            for m in _SHOWN.finditer(line):
                name = m.group(1)
                shown.setdefault(name, []).append(page)
                command = IMAGES[name].command if name in IMAGES else DRAWN.get(name)
                if command is None:
                    problems.append(f"{name}: {page} shows docs/images/{name}, which no command makes (add it to IMAGES)")
                elif not any(f"`{command}`" in ln for ln in lines[k:k + 4]):
                    problems.append(f"{name}: {page} does not print `{command}` right below the image")
    for name in IMAGES:
        if name not in shown:
            problems.append(f"{name}: no page shows docs/images/{name}.png")
    for png in sorted(IMAGES_DIR.glob("*.png")):
        if png.stem not in IMAGES:
            problems.append(f"docs/images/{png.name}: an image no command makes (add it to IMAGES, or remove it)")
    return problems


def docs_texts() -> dict[str, str]:
    return {str(p.relative_to(ROOT)): p.read_text() for p in pages()}


def check(names: list[str]) -> list[str]:
    """Problems found (empty: every image is what its command shows today)."""
    problems = page_problems(docs_texts()) if not names else []
    for name in names or sorted(IMAGES):
        image = IMAGES[name]
        png, mf = IMAGES_DIR / f"{name}.png", manifest_path(name)
        if not png.exists() or not mf.exists():
            problems.append(f"{name}: no {png.name} or {mf.name}: run `python tools/doc_images.py write {name}`")
            continue
        kept = json.loads(mf.read_text())
        if kept.get("command") != image.command:
            problems.append(f"{name}: made by `{kept.get('command')}`, its entry says `{image.command}`")
            continue
        with tempfile.TemporaryDirectory(prefix="doc_images_") as d:
            now = digest(image, run(image, Path(d) / "run", check=True))
        moved = differences(kept["digest"], now)
        if moved:
            problems.append(f"{name}: the image is stale, `{image.command}` now shows\n  " + "\n  ".join(moved)
                            + f"\n  make it again: `python tools/doc_images.py write {name}`")
    return problems


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    w = sub.add_parser("write", help="run each image's command, take its screenshot, keep its digest")
    w.add_argument("names", nargs="*", default=[], help=f"images (default: all of {sorted(IMAGES)})")
    w.add_argument("--keep", type=Path, default=None, help="keep the runs and raw screenshots in this folder")
    c = sub.add_parser("check", help="run each image's command again; fail if what it shows moved")
    c.add_argument("names", nargs="*", default=[], help=f"images (default: all of {sorted(IMAGES)}, and the pages' references)")
    args = ap.parse_args(argv)
    unknown = set(args.names) - set(IMAGES)
    if unknown:
        ap.error(f"unknown image(s) {sorted(unknown)}: choose from {sorted(IMAGES)}")
    if args.cmd == "write":
        write(args.names or sorted(IMAGES), args.keep)
        return 0
    problems = check(args.names)
    print("\n".join(problems) if problems else f"{len(args.names or IMAGES)} images match their commands")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
