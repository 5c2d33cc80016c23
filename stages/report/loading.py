"""The report's tolerant view of a run: every artifact loaded if it is there, with its state.

Artifacts are read without the staleness check (a report describes what is there); a stale or
unreadable one is kept with a message instead of raising.
"""

from __future__ import annotations

import io
import re
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from calibcli.artifacts import check_header, input_path, read_yaml, split_csv_header
from calibcli.errors import CalibError
from calibcli.run import IDENTIFIED, MODEL, SAMPLES, SELECTION, SELECTIONS, SETS, VERIFICATION, measurement_path


@dataclass
class Artifact:
    """One artifact of the run as the report sees it."""

    name: str  # path relative to RUN
    stage: str
    doc: dict | None = None  # YAML body, or a CSV's header
    frame: Any = None  # a CSV's table (pandas)
    status: str = "missing"  # missing | ok | stale | unreadable
    message: str = ""


@dataclass
class RunData:
    run: Path
    artifacts: dict[str, Artifact] = field(default_factory=dict)

    def doc(self, name: str) -> dict | None:
        a = self.artifacts.get(name)
        return a.doc if a is not None else None


def _rerun(stage: str, run: Path) -> str:
    return {"model": f"calib model {run} --cell CELL.yaml", "sample": f"calib sample {run}",
            "select": f"calib select {run}", "measure": f"calib measure {run}",
            "identify": f"calib identify {run}", "verify": f"calib verify {run}"}.get(stage, stage)


def _finish(a: Artifact, path: Path, schema: str, run: Path) -> None:
    """Schema and staleness of a loaded artifact."""
    if a.doc.get("schema") != schema:
        a.status, a.message, a.doc, a.frame = "unreadable", f"is a '{a.doc.get('schema')}' file, not {schema}", None, None
        return
    try:
        check_header(path, a.doc, schema, _rerun(a.stage, run))
        a.status = "ok"
    except CalibError as exc:
        a.status, a.message = "stale", exc.detail


def _load_yaml(run: Path, name: str, schema: str, stage: str) -> Artifact:
    a = Artifact(name, stage)
    path = run / name
    if not path.is_file():
        return a
    try:
        a.doc = read_yaml(path, schema, _rerun(stage, run), check_inputs=False)
    except CalibError as exc:
        a.status, a.message = "unreadable", exc.detail
        return a
    _finish(a, path, schema, run)
    return a


def _load_csv(run: Path, name: str, schema: str, stage: str) -> Artifact:
    import pandas as pd

    a = Artifact(name, stage)
    path = run / name
    if not path.is_file():
        return a
    try:
        header, body = split_csv_header(path.read_text(encoding="utf-8"))
        a.doc = header if isinstance(header, dict) else {}
        a.frame = pd.read_csv(io.StringIO(body), dtype={"pose": str, "kind": str, "status": str, "message": str},
                              keep_default_na=False, na_values=[""]) if body.strip() else pd.DataFrame()
    except Exception as exc:  # noqa: BLE001 - a broken file is reported, not raised
        a.status, a.message, a.doc, a.frame = "unreadable", f"cannot be read ({exc})", None, None
        return a
    _finish(a, path, schema, run)
    return a


def load_run(run: Path) -> RunData:
    """Every artifact the report knows, each possibly missing."""
    data = RunData(run)
    loaders = [
        (MODEL, "calib/model", "model", _load_yaml),
        (SAMPLES, "calib/samples", "sample", _load_csv),
        (SELECTION, "calib/selection", "select", _load_csv),
        (SELECTIONS["verification"], "calib/selection", "select", _load_csv),
        *[(str(measurement_path(Path(), s)), "calib/measurements", "measure", _load_csv) for s in SETS],
        (IDENTIFIED, "calib/identified", "identify", _load_yaml),
        (VERIFICATION, "calib/verification", "verify", _load_yaml),
    ]
    for name, schema, stage, loader in loaders:
        data.artifacts[name] = loader(run, name, schema, stage)
    return data


def pose_errors(per_pose: list[dict], key: str) -> np.ndarray:
    return np.array([[np.nan if v is None else float(v) for v in p[key]] for p in per_pose], float)


def robot_name(run: Path, model: dict | None) -> str | None:
    if not model:
        return None
    try:
        text = input_path(run / MODEL, model, "urdf").read_text(encoding="utf-8", errors="replace")[:20000]
    except (KeyError, OSError, TypeError):
        return None
    m = re.search(r"<robot\b[^>]*\bname\s*=\s*[\"']([^\"']*)[\"']", text)
    return m.group(1) if m else None


def measure_summary(a: Artifact) -> dict | None:
    """Counts and timing of a measurement file."""
    if a.doc is None or a.frame is None:
        return None
    f = a.frame
    markers = list(a.doc.get("markers") or [])
    out: dict[str, Any] = {"driver": a.doc.get("driver"), "plan": a.doc.get("plan") or {}, "sim": a.doc.get("sim"),
                           "rows": len(f), "markers": markers}
    if len(f) == 0 or "status" not in f.columns:
        out.update(poses=0, ok=0, statuses={}, approach=0, readings=0, possible=0, span=None, per_pose=None)
        return out
    kind = f["kind"] if "kind" in f.columns else np.array(["measure"] * len(f))
    meas = f[kind == "measure"]
    out["approach"] = int((kind == "approach").sum())
    out["statuses"] = dict(Counter(meas["status"]))
    out["poses"] = len(meas)
    ok = meas[meas["status"] == "ok"]
    out["ok"] = len(ok)
    seen = {m: int(ok[f"{m}_x"].notna().sum()) for m in markers if f"{m}_x" in ok.columns}
    out["seen"] = seen
    out["readings"] = sum(seen.values())
    out["possible"] = len(ok) * len(seen)
    span = None
    if "time" in f.columns:
        import pandas as pd

        t = pd.to_numeric(f["time"], errors="coerce").to_numpy(float)
        t = t[np.isfinite(t) & (t > 0)]
        if len(t) >= 2 and t.max() > t.min():
            span = float(t.max() - t.min())
            out["start"] = float(t.min())
    out["span"] = span
    out["per_pose"] = span / (len(f) - 1) if span and len(f) > 1 else None
    return out

