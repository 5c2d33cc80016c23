"""Fixed-point sets verified: MUKCa's consistency and distortion per tool position, before and after.

No tracker means no error against a measured position: a model is as good as it maps all
postures of one socket to one point (consistency) at the known distances (distortion). The
points' own positions need not be known, so held-out tool positions verify like any other set.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

from .fixed_points import FixedPointSet, figures
from .measurements import MeasurementSet

Predict = Callable[[np.ndarray, np.ndarray], np.ndarray]  # (Q, direction) -> markers (N, M, 3)


def tool_point_clouds(predict: Predict, data: MeasurementSet, fps: FixedPointSet,
                      markers: list[str]) -> dict[str, np.ndarray]:
    """Each fixed point's postures mapped to its tool point by `predict`: name -> (n, 3)."""
    rows = np.flatnonzero(data.fixed_rows)
    if not len(rows):
        return {}
    P = predict(data.Q[rows], data.direction[rows])
    out: dict[str, list[np.ndarray]] = {}
    for k, i in enumerate(rows):
        name = data.points[i]
        fp = fps.find(name)
        j = markers.index(fp.tool_point) if fp is not None else 0
        out.setdefault(name, []).append(P[k, j])
    return {n: np.array(v) for n, v in out.items()}


def _spread(clouds: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    return {n: np.linalg.norm(c - c.mean(axis=0), axis=1) for n, c in clouds.items()}


def compare(nominal: Predict, calibrated: Predict, data: MeasurementSet, fps: FixedPointSet,
            markers: list[str], fitted: set[str] = frozenset()) -> dict:
    """Per group (tool position) the figures of both models [m], their per-posture spreads, and the means."""
    before = tool_point_clouds(nominal, data, fps, markers)
    after = tool_point_clouds(calibrated, data, fps, markers)
    fb = {g.group: g for g in figures(before, fps)}
    fa = {g.group: g for g in figures(after, fps)}
    sb, sa = _spread(before), _spread(after)
    groups = []
    for group, g in fa.items():
        names = [n for n in after if (fps.find(n).group if fps.find(n) else "fixed points") == group]
        groups.append({
            "group": group, "postures": g.postures, "fitted": bool(set(names) & set(fitted)),
            "nominal": {"consistency": fb[group].consistency, "distortion": fb[group].distortion},
            "calibrated": {"consistency": g.consistency, "distortion": g.distortion},
            "distances": g.per_distance,
            "per_posture": {n: {"nominal": sb[n].tolist(), "calibrated": sa[n].tolist()} for n in names},
        })
    held = [g for g in groups if not g["fitted"]] or groups

    def mean(model: str, figure: str) -> float | None:
        v = [g[model][figure] for g in held if g[model][figure] is not None]
        return float(np.mean(v)) if v else None

    return {"groups": groups, "held_out_positions": len([g for g in groups if not g["fitted"]]),
            "mean": {m: {f: mean(m, f) for f in ("consistency", "distortion")} for m in ("nominal", "calibrated")}}


def plot_group(path: Path, group: dict) -> Path:
    """One tool position: each posture's distance to its point's mean, nominal vs calibrated [mm]."""
    from .plots import CALIBRATED, NOMINAL, _pyplot, _save, label

    plt = _pyplot()
    names = list(group["per_posture"])
    fig, ax = plt.subplots(figsize=(8, 3.6), dpi=110)
    x0, ticks = 0, []
    for n in names:
        nb = np.array(group["per_posture"][n]["nominal"]) * 1e3
        na = np.array(group["per_posture"][n]["calibrated"]) * 1e3
        x = np.arange(x0, x0 + len(nb))
        ax.bar(x - 0.2, nb, 0.4, color=NOMINAL, label="nominal" if x0 == 0 else None)
        ax.bar(x + 0.2, na, 0.4, color=CALIBRATED, label="calibrated" if x0 == 0 else None)
        ticks.append((x0 + (len(nb) - 1) / 2, label(n)))
        x0 += len(nb) + 2
    ax.set_xticks([t for t, _ in ticks])
    ax.set_xticklabels([t for _, t in ticks], fontsize=8)
    ax.set_ylabel("distance to the point's mean [mm]")

    def fig_text(model: str) -> str:
        c, d = group[model]["consistency"], group[model]["distortion"]
        return f"{c * 1e3:.3f} mm" + ("" if d is None else f" / {d * 1e3:.3f} mm")

    role = "fitted" if group["fitted"] else "held out"
    ax.set_title(f"{label(group['group'])} ({role}): consistency / distortion  nominal {fig_text('nominal')}"
                 f"  ->  calibrated {fig_text('calibrated')}", fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return _save(fig, path)

