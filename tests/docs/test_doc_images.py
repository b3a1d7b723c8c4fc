"""The documentation's images are what their commands show today: each command, run again, gives the
digest kept beside its image (tools/doc_images.py); no display is needed to tell."""

import importlib.util
import json
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from testbed.recording import recorder as R
from testbed.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[2]
spec = importlib.util.spec_from_file_location("doc_images", ROOT / "tools" / "doc_images.py")
doc_images = sys.modules["doc_images"] = importlib.util.module_from_spec(spec)
spec.loader.exec_module(doc_images)


def test_every_image_is_made_by_a_command_printed_beside_it():
    assert doc_images.page_problems(doc_images.docs_texts()) == []
    for name, image in doc_images.IMAGES.items():
        assert (doc_images.IMAGES_DIR / f"{name}.png").stat().st_size > 50_000, name
        kept = json.loads(doc_images.manifest_path(name).read_text())
        assert kept["command"] == image.command
        assert set(kept["digest"]) == {"sim_time_s", "final_poses", "metrics", "drawing", "viewer"}


def test_an_image_without_its_command_or_without_an_entry_is_caught(tmp_path, monkeypatch):
    texts = doc_images.docs_texts()
    thesis = doc_images.IMAGES["thesis_exp1_end"]
    where = [page for page, text in texts.items() if "images/thesis_exp1_end.png" in text]
    assert where
    moved = {page: text.replace(f"`{thesis.command}`", "`testbed run elsewhere.yaml`") for page, text in texts.items()}
    problems = doc_images.page_problems(moved)
    assert problems == [f"thesis_exp1_end: {page} does not print `{thesis.command}` right below the image" for page in where]
    problems = doc_images.page_problems({**texts, "docs/x.md": "![old](images/old_run.png)\n"})
    assert problems == ["old_run: docs/x.md shows docs/images/old_run, which no command makes (add it to IMAGES)"]
    problems = doc_images.page_problems({page: text.replace("images/tracking_two_sensors.png", "images/x.png")
                                         for page, text in texts.items()})
    assert "tracking_two_sensors: no page shows docs/images/tracking_two_sensors.png" in problems
    monkeypatch.setattr(doc_images, "IMAGES_DIR", tmp_path)
    (tmp_path / "stray.png").write_bytes(b"")
    assert any("stray.png: an image no command makes" in p for p in doc_images.page_problems(texts))


def test_digests_compare_numbers_within_the_tolerance_and_the_drawing_exactly():
    kept = {"sim_time_s": 30.0, "final_poses": {"s1": [2.821, 2.135, 3.14]}, "metrics": {"tracking.final_error_m": 0.0591},
            "drawing": "sha256:a", "viewer": "rerun-sdk 0.41.0"}
    diff = doc_images.differences
    assert diff(kept, kept) == []
    near = {**kept, "final_poses": {"s1": [2.83, 2.13, -3.14]}, "metrics": {"tracking.final_error_m": 0.0595}}
    assert diff(kept, near) == []                                 # 1 cm, the same heading across pi, 0.7 %
    moved = {**kept, "final_poses": {"s1": [2.9, 2.135, 3.14]}, "metrics": {"tracking.final_error_m": 0.07}}
    assert diff(kept, moved) == ["final pose of s1: [2.821, 2.135, 3.14] -> [2.9, 2.135, 3.14]",
                                 "tracking.final_error_m: 0.0591 -> 0.07"]
    assert diff(kept, {**kept, "drawing": "sha256:b"}) == ["the drawing (layout, styling or entities of the recording) changed"]
    assert diff(kept, {**kept, "viewer": "rerun-sdk 0.42.0"}) == ["viewer: rerun-sdk 0.41.0 -> rerun-sdk 0.42.0"]


def _recording(path: Path, scn, **style) -> Path:
    """A recording of 2 s of robots at rest, with the recorder's module constants in `style` changed."""
    saved = {k: getattr(R, k) for k in style}
    try:
        for k, v in style.items():
            setattr(R, k, v)
        rec = R.Recorder(path, scn, SimpleNamespace(footprint_m=(0.2, 0.15)), f"test-{path.stem}")
        n = len(scn.robots)
        for k in range(201):
            rec.add(SimpleNamespace(tick=k, t_s=k / 100, pose=np.array([r.pose for r in scn.robots]),
                                    velocity=np.zeros((n, 3)), wheel_speed_radps=np.zeros((n, 2)), torque_nm=np.zeros((n, 2))))
        rec.close(2.0)
    finally:
        for k, v in saved.items():
            setattr(R, k, v)
    return path


def test_the_drawing_hash_is_the_layout_and_styling_not_the_recordings_ids(tmp_path):
    # Two recordings of the same run differ in every view's and container's random id and in
    # their start time: the same drawing. A colour changed is another drawing.
    scn = load_scenario(ROOT / "scenarios/tracking/two_sensors.yaml", ["duration_s=2"])
    a = doc_images.drawing_hash(_recording(tmp_path / "a.rrd", scn))
    b = doc_images.drawing_hash(_recording(tmp_path / "b.rrd", scn))
    c = doc_images.drawing_hash(_recording(tmp_path / "c.rrd", scn, OBSTACLE_COLOR=[10, 20, 30],
                                              ESTIMATE_COLOR=[0, 255, 0]))
    assert a == b != c


def test_a_stale_image_is_caught(tmp_path, monkeypatch):
    # The check reruns the command and compares with the kept digest: a run that now ends
    # elsewhere is a stale image, named with what moved and how to make it again.
    image = doc_images.IMAGES["tracking_two_sensors"]
    kept = json.loads(doc_images.manifest_path(image.name).read_text())["digest"]
    now = {**kept, "final_poses": {**kept["final_poses"], "s1": [0.0, 0.0, 0.0]}}
    monkeypatch.setattr(doc_images, "run", lambda image, out, check=False: out)
    monkeypatch.setattr(doc_images, "digest", lambda image, out: now)
    problems = doc_images.check([image.name])
    assert len(problems) == 1 and problems[0].startswith("tracking_two_sensors: the image is stale")
    assert "final pose of s1:" in problems[0] and "python tools/doc_images.py write tracking_two_sensors" in problems[0]


@pytest.mark.long
@pytest.mark.parametrize("name", sorted(doc_images.IMAGES))
def test_an_image_is_what_its_command_shows_today(name):
    assert doc_images.check([name]) == []
