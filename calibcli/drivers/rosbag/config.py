"""The `measure.rosbag` settings of cell.yaml: defaults, number checks, and the tracker topics they name."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ...errors import CalibError

DEFAULTS: dict[str, Any] = {
    "joint_states": "/joint_states",
    "still_tolerance": 1e-4,  # [rad or m] peak-to-peak band of every joint on a plateau
    "min_duration": 1.0,  # [s] shortest plateau
    "edge": 0.2,  # [s] dropped at both ends of a plateau
    "clock_offset": "auto",  # tracker stamp + offset = robot stamp; "auto" or seconds
    "match_tolerance": 0.01,  # [rad or m] largest joint difference between a plateau and its planned pose
    "min_samples": 3,  # tracker samples a marker needs on a plateau to count as seen
    "max_std": 5e-4,  # [m] a plateau whose marker spread is above this is "too_noisy"
    "unmatched": "keep",  # plateaus matching no planned pose: keep (as p<N>) or drop
    "stamps": "header",  # header (message stamps, bag time when zero) or bag (record time)
    "scale": 1.0,  # multiply tracker coordinates (0.001 for millimetres)
}
WHERE = "field measure.rosbag"


@dataclass(frozen=True)
class BagSettings:
    """cell.yaml's measure.rosbag merged over DEFAULTS, with the markers it maps to topics."""

    cfg: dict[str, Any]
    markers: tuple[str, ...]  # the model's marker names
    cell: Path  # cell.yaml, named in errors
    where: str = WHERE


def bag_settings(raw: Any, markers: list[str], cell: Path) -> BagSettings:
    """Check measure.rosbag and merge it over DEFAULTS (numbers as floats)."""
    raw = raw or {}
    if not isinstance(raw, dict):
        raise CalibError("measure.rosbag must be a mapping of settings", cell, WHERE)
    cfg = DEFAULTS | raw
    if not any(k in raw for k in ("markers", "marker_array", "rigid_body")):
        raise CalibError("measure.rosbag names no tracker topic: give markers: {marker: topic}, "
                         "marker_array: TOPIC, or rigid_body: {topic: TOPIC, points: {marker: [x, y, z]}}",
                         cell, WHERE)
    for key in ("still_tolerance", "min_duration", "edge", "match_tolerance", "scale"):
        try:
            cfg[key] = float(cfg[key])
        except (TypeError, ValueError):
            raise CalibError(f"{key} must be a number, got {cfg[key]!r}", cell, f"{WHERE}.{key}") from None
    return BagSettings(cfg, tuple(markers), cell)


def tracker_topics(s: BagSettings) -> dict[str, str]:
    """Topic -> role (marker name, 'marker_array' or 'rigid_body') from the settings."""
    cfg, cell, where = s.cfg, s.cell, s.where
    names = list(s.markers)
    roles: dict[str, str] = {}
    if cfg.get("markers"):
        if not isinstance(cfg["markers"], dict):
            raise CalibError("markers must map each marker to its PointStamped topic", cell, f"{where}.markers")
        for m, topic in cfg["markers"].items():
            if m not in names:
                raise CalibError(f"names marker '{m}', which the cell does not define; markers are: "
                                 + ", ".join(names), cell, f"{where}.markers")
            roles[str(topic)] = str(m)
    if cfg.get("marker_array"):
        ma = cfg["marker_array"]
        topic = ma.get("topic") if isinstance(ma, dict) else ma
        if not topic:
            raise CalibError("marker_array needs a topic", cell, f"{where}.marker_array")
        roles[str(topic)] = "marker_array"
    if cfg.get("rigid_body"):
        rb = cfg["rigid_body"]
        if not isinstance(rb, dict) or not rb.get("topic") or not isinstance(rb.get("points"), dict):
            raise CalibError("rigid_body needs topic: TOPIC and points: {marker: [x, y, z]} (the markers "
                             "in the tracked body's frame)", cell, f"{where}.rigid_body")
        for m, v in rb["points"].items():
            if m not in names:
                raise CalibError(f"names marker '{m}', which the cell does not define; markers are: "
                                 + ", ".join(names), cell, f"{where}.rigid_body.points")
            if not (isinstance(v, (list, tuple)) and len(v) == 3):
                raise CalibError(f"point of marker {m} must be [x, y, z], got {v!r}", cell,
                                 f"{where}.rigid_body.points")
        roles[str(rb["topic"])] = "rigid_body"
    return roles


def marker_ids(s: BagSettings) -> dict[str, str]:
    """MarkerArray key ('<id>', '<ns>' or '<ns>/<id>') -> model marker (default: i-th id = i-th marker)."""
    ma = s.cfg["marker_array"]
    names = list(s.markers)
    ids = ma.get("ids") if isinstance(ma, dict) else None
    if not ids:
        return {str(i): m for i, m in enumerate(names)}
    for key, m in ids.items():
        if m not in names:
            raise CalibError(f"maps id {key} to marker '{m}', which the cell does not define; markers are: "
                             + ", ".join(names), s.cell, f"{s.where}.marker_array.ids")
    return {str(k): str(v) for k, v in ids.items()}
