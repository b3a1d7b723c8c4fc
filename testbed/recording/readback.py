"""Read a recording back with Rerun's own reader: for tests, notebooks and post-processing."""

from __future__ import annotations

from pathlib import Path

import numpy as np

TIMELINE = "sim_time"


def entity_rows(path: str | Path) -> dict[str, int]:
    """Entity path -> number of logged rows."""
    from rerun.chunk import RrdReader
    rows: dict[str, int] = {}
    for chunk in RrdReader(str(path)).stream():
        rows[chunk.entity_path] = rows.get(chunk.entity_path, 0) + chunk.num_rows
    return rows


def scalar_series(path: str | Path, entity: str) -> tuple[np.ndarray, np.ndarray]:
    """(sim time [s], value) of a Scalars entity such as '/plots/speed/r0', sorted by time."""
    from rerun.chunk import RrdReader
    ts, vs = [], []
    for chunk in RrdReader(str(path)).stream():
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


def heatmaps(path: str | Path, entity: str) -> tuple[np.ndarray, list[np.ndarray]]:
    """(sim time [s], maps) of a heat-map entity such as '/coverage/global': each map a uint8
    (rows, cols) array with row 0 at y = 0, as the recorder was given it, sorted by time."""
    import cv2
    from rerun.chunk import RrdReader
    found: list[tuple[float, np.ndarray]] = []
    for chunk in RrdReader(str(path)).stream():
        if chunk.entity_path != entity:
            continue
        batch = chunk.to_record_batch()
        names = batch.schema.names
        if TIMELINE not in names or "EncodedImage:blob" not in names:
            continue
        t = batch.column(names.index(TIMELINE)).to_numpy(zero_copy_only=False)
        t = t.astype("timedelta64[ns]").astype(np.int64) / 1e9
        for ti, blob in zip(t, batch.column(names.index("EncodedImage:blob")).to_pylist()):
            png = np.frombuffer(bytes(blob[0]), dtype=np.uint8)
            found.append((float(ti), cv2.imdecode(png, cv2.IMREAD_UNCHANGED)[::-1]))
    if not found:
        raise KeyError(f"{entity}: no heat maps in {path}")
    found.sort(key=lambda f: f[0])
    return np.array([f[0] for f in found]), [f[1] for f in found]
