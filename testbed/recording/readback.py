"""Read a recording back with Rerun's own reader: for tests, notebooks and post-processing."""

from __future__ import annotations

from pathlib import Path

import numpy as np

TIMELINE = "sim_time"


class IncompleteRecording(ValueError):
    """Rerun's reader stopped before the end of the file: most often the file ends inside a
    message, its run killed while writing it."""


def _chunks(path: str | Path, store=None):
    """The chunks of the file's first recording (or of `store`), one at a time."""
    from rerun.chunk import RrdReader
    try:
        yield from RrdReader(str(path)).stream(store=store)
    except RuntimeError as exc:  # what Rerun's reader raises on a message cut short
        folder = Path(path).parent
        raise IncompleteRecording(f"{path}: {exc}. If its run was killed, `testbed recover {folder}` rewrites "
                                  "it with every whole message") from exc


def sim_time_range(path: str | Path) -> tuple[float, float] | None:
    """(first, last) sim time [s] of everything logged on the timeline; None when nothing is."""
    import pyarrow.compute as pc
    lo = hi = None
    for chunk in _chunks(path):
        if TIMELINE not in chunk.timeline_names or chunk.is_empty:
            continue
        batch = chunk.to_record_batch()
        span = pc.min_max(batch.column(batch.schema.names.index(TIMELINE)).cast("int64"))
        a, b = span["min"].as_py(), span["max"].as_py()
        if a is not None:
            lo, hi = (a, b) if lo is None else (min(lo, a), max(hi, b))
    return None if lo is None else (lo / 1e9, hi / 1e9)


def entity_rows(path: str | Path) -> dict[str, int]:
    """Entity path -> number of logged rows."""
    rows: dict[str, int] = {}
    for chunk in _chunks(path):
        rows[chunk.entity_path] = rows.get(chunk.entity_path, 0) + chunk.num_rows
    return rows


def scalar_series(path: str | Path, entity: str) -> tuple[np.ndarray, np.ndarray]:
    """(sim time [s], value) of a Scalars entity such as '/plots/speed/r0', sorted by time."""
    ts, vs = [], []
    for chunk in _chunks(path):
        if chunk.entity_path != entity:
            continue
        batch = chunk.to_record_batch()
        names = batch.schema.names
        if TIMELINE not in names:
            continue
        t = batch.column(names.index(TIMELINE)).to_numpy(zero_copy_only=False)
        col = next(n for n in names if n.endswith(":scalars"))
        values = batch.column(names.index(col)).to_pylist()
        ts.append(t.astype("timedelta64[ns]").astype(np.int64) / 1e9)
        vs.append(np.array([v[0] if v else np.nan for v in values], dtype=float))
    if not ts:
        raise KeyError(f"{entity}: no scalar series in {path}")
    t, v = np.concatenate(ts), np.concatenate(vs)
    order = np.argsort(t, kind="stable")
    return t[order], v[order]


def component_rows(path: str | Path, entity: str, component: str) -> tuple[np.ndarray, list[list]]:
    """(sim time [s], values) of one component of an entity on the timeline, sorted by time, such
    as ('/world/estimates/r1/ellipse', 'Ellipsoids3D:half_sizes'): a row's value is its list of
    instances, empty where the row logged none (the viewer then draws nothing of it)."""
    ts, vs = [], []
    for chunk in _chunks(path):
        if chunk.entity_path != entity:
            continue
        batch = chunk.to_record_batch()
        names = batch.schema.names
        if TIMELINE not in names or component not in names:
            continue
        t = batch.column(names.index(TIMELINE)).to_numpy(zero_copy_only=False)
        ts.append(t.astype("timedelta64[ns]").astype(np.int64) / 1e9)
        vs += [v or [] for v in batch.column(names.index(component)).to_pylist()]
    if not ts:
        raise KeyError(f"{entity}: no {component} on the timeline in {path}")
    t = np.concatenate(ts)
    order = np.argsort(t, kind="stable")
    return t[order], [vs[k] for k in order]


def heatmaps(path: str | Path, entity: str) -> tuple[np.ndarray, list[np.ndarray]]:
    """(sim time [s], maps) of a heat-map entity such as '/coverage/global': each map a uint8
    (rows, cols) array with row 0 at y = 0, as the recorder was given it, sorted by time.
    Reads GridMap entities (8-bit cells, first row at the top, their format logged once, static)
    and, from older recordings, 8-bit grey PNGs (EncodedImage, row 0 at the top)."""
    import cv2
    found: list[tuple[float, np.ndarray]] = []
    shape = None
    grids: list[tuple[np.ndarray, list[np.ndarray]]] = []
    for chunk in _chunks(path):
        if chunk.entity_path != entity:
            continue
        batch = chunk.to_record_batch()
        names = batch.schema.names
        if "GridMap:format" in names:
            fmt = batch.column(names.index("GridMap:format")).to_pylist()[-1][0]
            shape = (fmt["height"], fmt["width"])
        if TIMELINE not in names:
            continue
        t = batch.column(names.index(TIMELINE)).to_numpy(zero_copy_only=False)
        t = t.astype("timedelta64[ns]").astype(np.int64) / 1e9
        if "GridMap:data" in names:
            col = batch.column(names.index("GridMap:data"))
            grids.append((t, [np.asarray(v.values.flatten(), dtype=np.uint8) for v in col]))
        elif "EncodedImage:blob" in names:
            for ti, blob in zip(t, batch.column(names.index("EncodedImage:blob")).to_pylist()):
                png = np.frombuffer(bytes(blob[0]), dtype=np.uint8)
                found.append((float(ti), cv2.imdecode(png, cv2.IMREAD_UNCHANGED)[::-1]))
    for t, cells in grids:
        if shape is None:
            raise KeyError(f"{entity}: grid maps without a format in {path}")
        found += [(float(ti), c.reshape(shape)[::-1]) for ti, c in zip(t, cells)]  # first row on top
    if not found:
        raise KeyError(f"{entity}: no heat maps in {path}")
    found.sort(key=lambda f: f[0])
    return np.array([f[0] for f in found]), [f[1] for f in found]


def blueprint(path: str | Path) -> dict[str, dict]:
    """The layout blueprint stored in a recording: blueprint entity path (e.g. '/view/<id>',
    '/container/<id>', '/time_panel') -> {component: latest value}, e.g.
    {'ViewBlueprint:display_name': 'Arena', 'ViewBlueprint:space_origin': '/world'}.
    One-element batches are unwrapped; {} when the file holds no blueprint."""
    from rerun.chunk import RrdReader
    reader = RrdReader(str(path))
    stores = reader.blueprints()
    out: dict[str, dict] = {}
    if not stores:
        return out
    for chunk in _chunks(path, store=stores[-1]):
        batch = chunk.to_record_batch()
        ent = out.setdefault(chunk.entity_path, {})
        for k, name in enumerate(batch.schema.names):
            if ":" not in name or name.startswith("rerun."):
                continue
            values = batch.column(k).to_pylist()
            value = next((v for v in reversed(values) if v is not None), None)
            if value is not None:
                ent[name] = value[0] if isinstance(value, list) and len(value) == 1 else value
    return out


def static_components(path: str | Path, entity: str | None = None) -> dict:
    """The static components of an entity (e.g. its colours and names), {component: value};
    without an entity, those of every entity, {entity: {component: value}}."""
    out: dict[str, dict] = {}
    for chunk in _chunks(path):
        if entity is not None and chunk.entity_path != entity:
            continue
        batch = chunk.to_record_batch()
        if TIMELINE in batch.schema.names or "log_time" in batch.schema.names:
            continue
        ent = out.setdefault(chunk.entity_path, {})
        for k, name in enumerate(batch.schema.names):
            if ":" in name and not name.startswith("rerun."):
                value = batch.column(k).to_pylist()[-1]
                ent[name] = value[0] if isinstance(value, list) and len(value) == 1 else value
    return out.get(entity, {}) if entity is not None else out


def transforms(path: str | Path, entity: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(sim time [s], translation (T, 3), quaternion (T, 4) xyzw) of a Transform3D entity such as
    '/world/robots/r0' (the truth of a robot), sorted by time."""
    ts, xyz, quat = [], [], []
    for chunk in _chunks(path):
        if chunk.entity_path != entity:
            continue
        batch = chunk.to_record_batch()
        names = batch.schema.names
        if TIMELINE not in names or "Transform3D:translation" not in names:
            continue
        t = batch.column(names.index(TIMELINE)).to_numpy(zero_copy_only=False)
        ts.append(t.astype("timedelta64[ns]").astype(np.int64) / 1e9)
        xyz.append(np.array([v[0] for v in batch.column(names.index("Transform3D:translation")).to_pylist()], dtype=float))
        quat.append(np.array([v[0] for v in batch.column(names.index("Transform3D:quaternion")).to_pylist()], dtype=float))
    if not ts:
        raise KeyError(f"{entity}: no transforms in {path}")
    t = np.concatenate(ts)
    order = np.argsort(t, kind="stable")
    return t[order], np.concatenate(xyz)[order], np.concatenate(quat)[order]
