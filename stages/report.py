"""`calib report`: RUN/report/index.html, one self-contained page of a whole run.

The page is plain HTML with inline CSS (no script, no network resource); its figures are PNG
files next to it (report/*.png, referenced relatively), so the report/ folder can be sent as is.
Every artifact is optional: what is missing or stale gets a note on the page instead of an error.
Artifacts are read without the staleness check (a report describes what is there); a stale one
is reported as such.
"""

from __future__ import annotations

import datetime as _dt
import html
import io
import re
import time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from calibcli import __version__
from calibcli.artifacts import (
    atomic_write_text,
    check_header,
    input_path,
    read_yaml,
    split_csv_header,
)
from calibcli.errors import CalibError
from calibcli.run import (
    IDENTIFIED,
    MODEL,
    REPORT,
    SAMPLES,
    SELECTION,
    SETS,
    VERIFICATION,
    measurement_path,
)

INDEX = "index.html"
SELECTION_VERIFICATION = "selection-verification.csv"
FIGURES = {  # file in report/ -> what it shows
    "verification.png": "error per verification pose",
    "errors-per-marker.png": "error per marker and pose",
    "error-histogram.png": "histogram of the verification errors",
    "residuals.png": "calibration residuals per marker",
}


@dataclass(frozen=True)
class ReportResult:
    path: Path
    images: list[Path]
    notes: list[str]
    seconds: float


# ----------------------------------------------------------------------------- reading the run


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
        (SELECTION_VERIFICATION, "calib/selection", "select", _load_csv),
        *[(str(measurement_path(Path(), s)), "calib/measurements", "measure", _load_csv) for s in SETS],
        (IDENTIFIED, "calib/identified", "identify", _load_yaml),
        (VERIFICATION, "calib/verification", "verify", _load_yaml),
    ]
    for name, schema, stage, loader in loaders:
        data.artifacts[name] = loader(run, name, schema, stage)
    return data


def _errors(per_pose: list[dict], key: str) -> np.ndarray:
    return np.array([[np.nan if v is None else float(v) for v in p[key]] for p in per_pose], float)


# ----------------------------------------------------------------------------- formatting


def e(x: Any) -> str:
    """Escaped text for HTML content and attribute values."""
    return html.escape(str(x), quote=True)


def _finite(v: Any) -> bool:
    try:
        return v is not None and bool(np.isfinite(float(v)))
    except (TypeError, ValueError):
        return False


def mm(v: Any, digits: int = 3) -> str:
    """A length in metres as millimetres (no unit: tables carry it in the header)."""
    return f"{1e3 * float(v):.{digits}f}" if _finite(v) else "–"


def mm_u(v: Any, digits: int = 3) -> str:
    return f"{mm(v, digits)} mm" if _finite(v) else "–"


def seconds(v: Any) -> str:
    if not _finite(v):
        return "–"
    v = float(v)
    if v < 120:
        return f"{v:.2f} s"
    if v < 7200:
        return f"{v / 60:.1f} min ({v:.0f} s)"
    return f"{v / 3600:.2f} h ({v:.0f} s)"


UNITS = {"m": ("mm", 1e3), "rad": ("mrad", 1e3), "rad/(N m)": ("µrad/(N m)", 1e6), "m/N": ("µm/N", 1e6)}


def scaled(v: Any, unit: str, digits: int = 4) -> str:
    u, k = UNITS.get(unit, (unit, 1.0))
    return f"{k * float(v):.{digits}f}" if _finite(v) else "–"


def display_unit(unit: str) -> str:
    return UNITS.get(unit, (unit, 1.0))[0]


def table(header: list[str], rows: list[list[str]], cls: str = "", raw: bool = False,
          row_classes: list[str] | None = None) -> str:
    """An HTML table; cells are escaped unless raw (then the caller escaped them)."""
    cell = (lambda c: str(c)) if raw else e
    out = [f'<table class="{e(cls)}"><thead><tr>' + "".join(f"<th>{e(h)}</th>" for h in header) + "</tr></thead><tbody>"]
    for i, r in enumerate(rows):
        rc = row_classes[i] if row_classes else ""
        out.append(f'<tr class="{e(rc)}">' + "".join(f"<td>{cell(c)}</td>" for c in r) + "</tr>")
    out.append("</tbody></table>")
    return "".join(out)


def kv(pairs: list[tuple[str, str]], raw: bool = False) -> str:
    """A two-column key/value table."""
    cell = (lambda c: str(c)) if raw else e
    return '<table class="kv"><tbody>' + "".join(f"<tr><th>{e(k)}</th><td>{cell(v)}</td></tr>" for k, v in pairs) \
        + "</tbody></table>"


def note(text: str, kind: str = "info") -> str:
    return f'<p class="note {e(kind)}">{e(text)}</p>'


def figure(src: str, caption: str, alt: str) -> str:
    return (f'<figure><img src="{e(src)}" alt="{e(alt)}"><figcaption>{e(caption)}</figcaption></figure>')


# ----------------------------------------------------------------------------- sections


@dataclass
class Page:
    run: Path
    data: RunData
    plots: bool
    images: list[Path] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)

    def draw(self, name: str, fn, *args) -> str | None:
        """Draw report/<name> with fn(path, *args); its relative src, or None (with a note)."""
        if not self.plots:
            return None
        try:
            path = fn(self.run / REPORT / name, *args)
        except Exception as exc:  # noqa: BLE001 - one failed figure must not lose the whole report
            self.notes.append(f"the figure {name} could not be drawn: {type(exc).__name__}: {exc}")
            return None
        self.images.append(path)
        return name


def _robot_name(run: Path, model: dict | None) -> str | None:
    if not model:
        return None
    try:
        text = input_path(run / MODEL, model, "urdf").read_text(encoding="utf-8", errors="replace")[:20000]
    except (KeyError, OSError, TypeError):
        return None
    m = re.search(r"<robot\b[^>]*\bname\s*=\s*[\"']([^\"']*)[\"']", text)
    return m.group(1) if m else None


def _measure_summary(a: Artifact) -> dict | None:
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


def section_summary(p: Page) -> str:
    d = p.data
    model, ident, ver = d.doc(MODEL), d.doc(IDENTIFIED), d.doc(VERIFICATION)
    cal = _measure_summary(d.artifacts[str(measurement_path(Path(), "calibration"))])
    cells = []
    robot = _robot_name(p.run, model)
    if model:
        r = model.get("robot", {})
        chain = f"{r.get('base_link')} → {r.get('tool_link')}, {len(model.get('joints', []))} joints"
        cells.append(("Robot", robot or "(unnamed URDF)", chain))
        cells.append(("Cell", (model.get("cell") or {}).get("name", "–"),
                      f"{len(model.get('markers') or {})} markers"))
    else:
        cells.append(("Robot", "unknown", "no model.yaml"))
    if ident:
        dd = ident.get("data", {})
        cells.append(("Calibration set", f"{dd.get('poses', '–')} poses",
                      f"{dd.get('used', '–')} readings used, {dd.get('rejected', 0)} rejected"))
        cells.append(("Identified", f"{(ident.get('counts') or {}).get('free', '–')} parameters",
                      f"model {ident.get('model', '–')}, residual RMS {mm_u((ident.get('residuals') or {}).get('rms'))}"))
    elif cal:
        cells.append(("Calibration set", f"{cal['ok']} poses measured", "not identified yet"))
    if ver:
        cells.append(("Verification set", f"{ver.get('poses', '–')} poses", f"{ver.get('readings', '–')} marker readings"))
    cards = "".join(f'<div class="card"><div class="k">{e(k)}</div><div class="v">{e(v)}</div>'
                    f'<div class="s">{e(s)}</div></div>' for k, v, s in cells)
    if ver:
        n, c = ver.get("nominal", {}), ver.get("calibrated", {})
        rate = ver.get("improvement_percent")
        rows = [[k, mm(n.get(key)), "→", mm(c.get(key))] for k, key in (("mean", "mean"), ("RMS", "rms"), ("max", "max"))]
        errs = table(["error [mm]", "nominal", "", "calibrated"], rows, "errs")
        big = (f'<div class="rate"><div class="k">improvement rate</div><div class="big">'
               f'{e(f"{rate:.1f}" if _finite(rate) else "–")} %</div>'
               '<div class="s">1 − mean calibrated / mean nominal error on the verification poses</div></div>')
        perf = f'<div class="perf">{big}<div class="errtab">{errs}</div></div>'
    else:
        perf = note("Not verified yet: measure a separate verification set "
                    f"(`calib measure {p.run} --set verification`) and run `calib verify {p.run}` "
                    "for the before/after errors.", "warn")
    return f'<section class="summary" id="summary"><div class="cards">{cards}</div>{perf}</section>'


def section_problems(p: Page) -> str:
    items = []
    for name, a in p.data.artifacts.items():
        if a.status in ("stale", "unreadable"):
            items.append(f"<li><b>{e(name)}</b> {e(a.message)}</li>")
    ident = p.data.doc(IDENTIFIED)
    if ident:
        un = [q["name"] for q in ident.get("parameters", []) if q.get("status") == "unidentifiable"]
        if un:
            items.append(f"<li>{len(un)} parameter(s) not identifiable from these poses and held at nominal: "
                         f"{e(', '.join(un))}</li>")
        weak = [q["name"] for q in ident.get("parameters", []) if q.get("flag") == "poorly determined"]
        if weak:
            items.append(f"<li>{len(weak)} poorly determined estimate(s) (standard error above 1 mm / 1 mrad): "
                         f"{e(', '.join(weak))}</li>")
        stop = (ident.get("solver") or {}).get("stopping")
        if stop and stop != "converged":
            items.append(f"<li>the solver stopped with '{e(stop)}', not 'converged'</li>")
    if not items:
        return ""
    return f'<div class="warnbox"><b>Check</b><ul>{"".join(items)}</ul></div>'


def section_cell(p: Page) -> str:
    model, ident = p.data.doc(MODEL), p.data.doc(IDENTIFIED)
    out = ['<section id="cell"><h2>1. Cell and robot</h2>']
    if not model:
        out.append(note(f"No model.yaml in this run: run `calib model {p.run} --cell CELL.yaml` first.", "warn"))
        return "".join(out) + "</section>"
    r, idf = model.get("robot", {}), model.get("identifiability", {})
    cnt = idf.get("identifiable", {})
    out.append(kv([
        ("cell", f"{(model.get('cell') or {}).get('name', '–')} ({(model.get('cell') or {}).get('path', '–')})"),
        ("robot (URDF)", f"{_robot_name(p.run, model) or '–'} ({r.get('urdf', '–')})"),
        ("chain", " → ".join([str(r.get("base_link"))] + [str(c) for c in r.get("chain", [])])),
        ("tool link", r.get("tool_link", "–")),
        ("identifiable geometric parameters",
         f"{idf.get('rank', '–')} of {idf.get('n_parameters', '–')} (base {cnt.get('base', '–')}, "
         f"robot {cnt.get('robot', '–')}, markers {cnt.get('markers', '–')}); condition number "
         f"{idf.get('condition_number', float('nan')):.3g}" if _finite(idf.get("condition_number"))
         else f"{idf.get('rank', '–')} of {idf.get('n_parameters', '–')}"),
    ]))
    rows = []
    for j in model.get("joints", []):
        unit = "m" if j.get("type") == "prismatic" else "rad"
        rows.append([j.get("name"), j.get("type"), f"{j.get('lower', float('nan')):.4f} {unit}",
                     f"{j.get('upper', float('nan')):.4f} {unit}"])
    out.append("<h3>Joints calibrated</h3>" + table(["joint", "type", "lower", "upper"], rows, "num"))
    ident_markers = (ident or {}).get("markers") or {}
    rows = []
    for m, nom in (model.get("markers") or {}).items():
        got = ident_markers.get(m)
        nom_s = "unknown (estimated)" if nom is None else ", ".join(mm(v, 2) for v in nom)
        got_s = ", ".join(mm(v, 3) for v in got) if got is not None else "–"
        delta = mm(np.linalg.norm(np.subtract(got, nom)), 3) if got is not None and nom is not None else "–"
        rows.append([m, nom_s, got_s, delta])
    out.append("<h3>Markers</h3><p>Positions in the tool link's frame.</p>"
               + table(["marker", "cell.yaml x, y, z [mm]", "identified x, y, z [mm]", "|change| [mm]"], rows, "num"))
    return "".join(out) + "</section>"


def _planning(p: Page) -> str:
    d = p.data
    out = []
    s = d.artifacts[SAMPLES]
    if s.doc is not None:
        c = s.doc.get("counts") or {}
        dropped = c.get("dropped") or {}
        dropped_s = ", ".join(f"{k} {v}" for k, v in dropped.items()) if isinstance(dropped, dict) else str(dropped)
        out.append("<h3>Samples (calib sample)</h3>" + kv([
            ("sampled", c.get("sampled", "–")), ("kept", c.get("kept", "–")), ("dropped", dropped_s or "none"),
            ("collision checked", {True: "yes", False: "no (no robot geometry)"}.get(
                (s.doc.get("collision") or {}).get("checked"), "–")),
        ]))
        if (p.run / REPORT / "samples.png").is_file():  # drawn by calib sample
            out.append(figure("samples.png", "The samples drawn by calib sample (its figure).", "samples"))
    for name, label in ((SELECTION, "calibration"), (SELECTION_VERIFICATION, "verification")):
        a = d.artifacts[name]
        if a.doc is None:
            continue
        h = a.doc
        idx = h.get("index") or {}
        travel = h.get("travel") or {}
        pairs = [("poses", h.get("count", "–")), ("method", f"{h.get('method', '–')}: {h.get('method_description') or ''}"),
                 ("criterion", f"{h.get('criterion', '–')}: {h.get('criterion_description') or ''}")]
        if _finite(idx.get("value")):
            rnd = (idx.get("random") or {}).get("value") if isinstance(idx.get("random"), dict) else None
            pairs.append(("observability index", f"{idx['value']:.4g}" + (f" (random poses: {rnd:.4g})" if _finite(rnd) else "")))
        if _finite(travel.get("unordered")) and _finite(travel.get("ordered")):
            pairs.append(("travel", f"{travel['ordered']:.3g} ordered vs {travel['unordered']:.3g} unordered "
                                    f"({travel.get('metric', '')})"))
        out.append(f"<h3>Selection, {e(label)} set ({e(name)})</h3>" + kv([(k, str(v)) for k, v in pairs]))
    if not out:
        out.append(note("No samples.csv or selection.csv: the poses were not planned by calib sample / calib select "
                        "(random draws or imported measurements)."))
    return "".join(out)


def section_measured(p: Page) -> str:
    out = ['<section id="measured"><h2>2. What was measured</h2>', _planning(p)]
    rows, found = [], False
    for s in SETS:
        name = str(measurement_path(Path(), s))
        m = _measure_summary(p.data.artifacts[name])
        if m is None:
            rows.append([s, "–", "not measured", "", "", "", ""])
            continue
        found = True
        plan = m["plan"]
        src = plan.get("source", "–")
        if src == "random":
            src = f"random draw of {plan.get('count')} (seed {plan.get('seed')})"
        other = ", ".join(f"{k} {v}" for k, v in sorted(m["statuses"].items()) if k != "ok") or "none"
        driver = str(m["driver"])
        if m.get("sim"):
            sim = m["sim"]
            driver += f" (noise {mm_u(sim.get('noise'), 3)}, outliers {sim.get('outliers')}, dropouts {sim.get('dropouts')})"
        readings = f"{m['readings']} of {m['possible']}" if m["possible"] else "0"
        rows.append([s, driver, src, f"{m['ok']} of {m['poses']}", other, readings,
                     seconds(m["span"]) if m["span"] else "not recorded"])
    out.append("<h3>Measurement campaigns</h3>")
    out.append(table(["set", "driver", "poses from", "poses ok", "poses lost", "marker readings seen",
                      "span of row times"], rows))
    if not found:
        out.append(note(f"No measurements yet: run `calib measure {p.run} --driver ...`.", "warn"))
    return "".join(out) + "</section>"


def _param_cell(q: dict | None) -> tuple[str, str]:
    """(html, css class) of one parameter in the placement grid."""
    if q is None:
        return "", "na"
    st = q.get("status")
    if st == "fixed":
        return "fixed", "fixed"
    if st == "unidentifiable":
        return "not identifiable", "unident"
    val = f"{scaled(q.get('estimate'), q.get('unit', ''), 3)} <small>± {scaled(q.get('std_error'), q.get('unit', ''), 3)}</small>"
    cls = "est"
    if q.get("flag"):
        cls += " flagged"
    if q.get("group") == "offsets":
        val += ' <span class="tag">offset</span>'
    return val, cls


def section_parameters(p: Page) -> str:
    ident, model = p.data.doc(IDENTIFIED), p.data.doc(MODEL)
    out = ['<section id="parameters"><h2>3. Identified parameters</h2>']
    if not ident:
        out.append(note(f"No identified.yaml: run `calib identify {p.run}`.", "warn"))
        return "".join(out) + "</section>"
    sol, groups = ident.get("solver") or {}, ident.get("groups") or {}
    tb = ident.get("tracker_to_base") or {}
    params = ident.get("parameters") or []
    status = Counter(q.get("status") for q in params)
    xyz = ", ".join(mm(v, 3) for v in tb.get("xyz", [])) or "–"
    rpy = ", ".join(f"{float(v):.5f}" for v in tb.get("rpy", [])) or "–"
    out.append(kv([
        ("error model", ident.get("model", "–")),
        ("solver", f"{sol.get('name', '–')}: {sol.get('iterations', '–')} iterations in {sol.get('rounds', '–')} "
                   f"rejection round(s), {sol.get('stopping', '–')}"),
        ("parameters", f"{status.get('estimated', 0)} estimated, {status.get('fixed', 0)} fixed at nominal, "
                       f"{status.get('unidentifiable', 0)} not identifiable"),
        ("groups", f"fix: {', '.join(groups.get('fix') or []) or 'none'}; free only: "
                   f"{', '.join(groups.get('free') or []) or 'all'}"),
        ("tracker → base", f"xyz {xyz} mm, rpy {rpy} rad"),
    ]))
    meta = {q["name"]: q for q in (model or {}).get("parameters", []) if "name" in q}
    # placements: element -> axis -> parameter, in the model's order
    placements: dict[str, dict[str, dict]] = {}
    terms: dict[str, dict[str, dict]] = {}
    for q in params:
        name, g = str(q.get("name")), q.get("group")
        m = meta.get(name, {})
        elem = m.get("element") or name.rsplit(".", 1)[0]
        axis = m.get("axis") or name.rsplit(".", 1)[-1]
        if g in ("base", "offsets", "translations", "rotations"):
            placements.setdefault(elem, {})[axis] = q
        elif g in ("compliance", "backlash"):
            terms.setdefault(m.get("element") or name.split(".", 1)[-1], {})[g] = q
    axes = ("tx", "ty", "tz", "rx", "ry", "rz")
    rows = []
    for elem, ax in placements.items():
        cells = [f'<th class="elem">{e(elem)}</th>']
        for a in axes:
            val, cls = _param_cell(ax.get(a))
            cells.append(f'<td class="{e(cls)}">{val}</td>')
        rows.append("<tr>" + "".join(cells) + "</tr>")
    out.append("<h3>Joint placements</h3><p>Error of each joint origin (6-dof, in the joint's frame): estimate ± "
               "standard error, translations in mm, rotations in mrad. <span class=\"fixed\">fixed</span> = held "
               "at nominal by the model or --fix; <span class=\"unident\">not identifiable</span> = absorbed by "
               "other parameters with these poses; <span class=\"flagged\">highlighted</span> = flagged (see the "
               "list). The base row's estimates are folded into the tracker → base transform above.</p>")
    out.append('<table class="grid"><thead><tr><th>placement</th>' +
               "".join(f"<th>{a} [{'mm' if a[0] == 't' else 'mrad'}]</th>" for a in axes) +
               "</tr></thead><tbody>" + "".join(rows) + "</tbody></table>")
    est_terms = {j: t for j, t in terms.items() if any(q.get("status") == "estimated" for q in t.values())}
    if est_terms:
        rows = []
        for j, t in est_terms.items():
            row = [e(j)]
            for g in ("compliance", "backlash"):
                q = t.get(g)
                if q is None or q.get("status") != "estimated":
                    row.append("fixed" if q is not None else "–")
                else:
                    u = display_unit(q.get("unit", ""))
                    row.append(f"{scaled(q['estimate'], q['unit'], 3)} ± {scaled(q.get('std_error'), q['unit'], 3)} "
                               f"{e(u)}" + (f" <small>({e(q['flag'])})</small>" if q.get("flag") else ""))
            rows.append(row)
        out.append("<h3>Joint compliance and backlash</h3>" + table(["joint", "compliance", "backlash (half play)"],
                                                                     rows, "num", raw=True))
    flagged = [q for q in params if q.get("flag")]
    if flagged:
        rows = [[q.get("name"), q.get("flag"), ", ".join(q.get("absorbed_by") or [])] for q in flagged]
        out.append("<h3>Flagged parameters</h3>" + table(["parameter", "flag", "absorbed by"], rows))
    high = ident.get("high_correlations") or []
    if high:
        rows = [[h.get("a"), h.get("b"), f"{float(h.get('rho', float('nan'))):+.4f}"] for h in high[:40]]
        out.append(f"<h3>Highly correlated estimates (|ρ| &gt; 0.95, {len(high)})</h3>" + table(["a", "b", "ρ"], rows, "num"))
    rows = []
    for q in params:
        u = q.get("unit", "")
        rows.append([q.get("name"), q.get("group"), q.get("status"), scaled(q.get("estimate"), u),
                     scaled(q.get("std_error"), u) if "std_error" in q else "", display_unit(u), q.get("flag", "")])
    out.append(f"<details><summary>All {len(params)} parameters as a list</summary>"
               + table(["name", "group", "status", "estimate", "std error", "unit", "flag"], rows, "num small")
               + "</details>")
    return "".join(out) + "</section>"


def section_residuals(p: Page) -> str:
    ident = p.data.doc(IDENTIFIED)
    out = ['<section id="residuals"><h2>4. Calibration residuals</h2>']
    if not ident:
        out.append(note("No identified.yaml: no residuals yet.", "warn"))
        return "".join(out) + "</section>"
    res = ident.get("residuals") or {}
    out.append(f"<p>On the calibration set, readings kept: RMS {e(mm_u(res.get('rms')))}, max {e(mm_u(res.get('max')))}, "
               f"noise estimate per axis {e(mm_u(res.get('sigma_per_axis'), 4))}.</p>")
    pm = res.get("per_marker") or {}
    rows = [[m, v.get("readings", "–"), v.get("rejected", 0), mm(v.get("rms")), mm(v.get("max"))] for m, v in pm.items()]
    out.append(table(["marker", "readings used", "rejected", "RMS [mm]", "max [mm]"], rows, "num"))
    if pm:
        src = p.draw("residuals.png", _plot_residuals, pm)
        if src:
            out.append(figure(src, "Residual RMS and max per marker after identification (calibration set).",
                              "bar chart of the residuals per marker"))
    return "".join(out) + "</section>"


def _plot_residuals(path: Path, pm: dict) -> Path:
    from calibcli.plots import plot_residuals

    names = list(pm)
    return plot_residuals(path, names, [pm[m].get("rms") for m in names], [pm[m].get("max") for m in names],
                          [int(pm[m].get("rejected") or 0) for m in names])


def section_verification(p: Page) -> str:
    from calibcli import plots

    ver = p.data.doc(VERIFICATION)
    out = ['<section id="verification"><h2>5. Verification: nominal vs calibrated</h2>']
    if not ver:
        out.append(note(f"No verification.yaml: measure a verification set (`calib measure {p.run} --set verification`) "
                        f"and run `calib verify {p.run}`.", "warn"))
        return "".join(out) + "</section>"
    n, c = ver.get("nominal") or {}, ver.get("calibrated") or {}
    out.append(f"<p>{e(ver.get('poses'))} poses not used for identification, {e(ver.get('readings'))} marker readings; "
               f"model: {e(ver.get('model', '–'))}. The nominal model gets its base registered on these same "
               "measurements (the best it can do).</p>")
    rows = [[k, mm(n.get(key)), mm(c.get(key)), f"{100 * (1 - c[key] / n[key]):.1f} %"
             if _finite(n.get(key)) and _finite(c.get(key)) and n[key] > 0 else "–"]
            for k, key in (("mean", "mean"), ("RMS", "rms"), ("median", "median"), ("max", "max"))]
    out.append(table(["marker position error", "nominal [mm]", "calibrated [mm]", "reduction"], rows, "num"))
    per_pose = ver.get("per_pose") or []
    markers = list(ver.get("markers") or [])
    if per_pose:
        poses = [str(q.get("pose")) for q in per_pose]
        e_nom, e_cal = _errors(per_pose, "nominal"), _errors(per_pose, "calibrated")
        src = p.draw("verification.png", plots.plot_errors, poses, e_nom, e_cal)
        if src:
            out.append(figure(src, "Mean marker error per verification pose, log scale (cf. the source paper's Fig. 6).",
                              "error per verification pose, nominal and calibrated"))
        if e_nom.shape[1] == len(markers):
            src = p.draw("errors-per-marker.png", plots.plot_marker_errors, poses, markers, e_nom, e_cal)
            if src:
                out.append(figure(src, "Error of each marker at each verification pose, shared log colour scale; "
                                       "grey = not seen (cf. Fig. 7).", "error per marker and pose"))
        src = p.draw("error-histogram.png", plots.plot_histogram, e_nom, e_cal)
        if src:
            out.append(figure(src, "All marker errors of the verification set, log-spaced bins.", "histogram of errors"))
    pm = ver.get("per_marker") or {}
    rows = []
    for m, v in pm.items():
        vn, vc = v.get("nominal") or {}, v.get("calibrated") or {}
        rows.append([m, mm(vn.get("mean")), mm(vn.get("rms")), mm(vn.get("max")),
                     mm(vc.get("mean")), mm(vc.get("rms")), mm(vc.get("max"))])
    if rows:
        out.append("<h3>Per marker</h3>" + table(["marker", "nominal mean [mm]", "nominal RMS", "nominal max",
                                                  "calibrated mean [mm]", "calibrated RMS", "calibrated max"],
                                                 rows, "num"))
    if per_pose:
        rows = []
        with np.errstate(all="ignore"):
            for q, a, b in zip(per_pose, _errors(per_pose, "nominal"), _errors(per_pose, "calibrated")):
                seen = np.isfinite(b)
                rows.append([q.get("pose"), int(seen.sum()), mm(np.nanmean(a)) if seen.any() else "–",
                             mm(np.nanmean(b)) if seen.any() else "–", mm(np.nanmax(b)) if seen.any() else "–"])
        out.append(f"<details><summary>Per pose ({len(rows)} poses)</summary>" +
                   table(["pose", "markers seen", "nominal mean [mm]", "calibrated mean [mm]", "calibrated max [mm]"],
                         rows, "num small") + "</details>")
    return "".join(out) + "</section>"


def section_outliers(p: Page) -> str:
    ident = p.data.doc(IDENTIFIED)
    out = ['<section id="outliers"><h2>6. Outliers rejected</h2>']
    if not ident:
        out.append(note("No identified.yaml: no outlier rejection yet.", "warn"))
        return "".join(out) + "</section>"
    dd = ident.get("data") or {}
    rej = sorted(ident.get("rejected_readings") or [], key=lambda r: -float(r.get("error") or 0))
    sigma = dd.get("reject_sigma")
    rule = (f"readings beyond {sigma:g} robust sigmas of the residuals are rejected, iteratively"
            if _finite(sigma) and float(sigma) > 0 else "outlier rejection was off")
    out.append(f"<p>{e(len(rej))} of {e(dd.get('readings', '–'))} calibration readings rejected ({e(rule)}). "
               "Errors are those of the final model.</p>")
    if rej:
        rows = [[r.get("pose"), r.get("marker"), mm(r.get("error"))] for r in rej]
        out.append(table(["pose", "marker", "error [mm]"], rows, "num"))
    return "".join(out) + "</section>"


def section_timing(p: Page, report_seconds: float) -> str:
    d = p.data
    rows = []

    def created(name: str) -> str:
        doc = d.doc(name)
        return str(doc.get("created", "–")) if doc else "–"

    def add(stage: str, name: str, secs: Any, detail: str = "") -> None:
        a = d.artifacts.get(name)
        if a is None or a.doc is None:
            rows.append([stage, "not run", "", name, ""])
            return
        rows.append([stage, seconds(secs) if _finite(secs) else "not recorded", created(name), name, detail])

    add("model", MODEL, None)
    for name, stage in ((SAMPLES, "sample"), (SELECTION, "select"), (SELECTION_VERIFICATION, "select (verification)")):
        a = d.artifacts[name]
        if a.doc is None and name == SELECTION_VERIFICATION:
            continue  # a verification set is rarely planned
        t = (a.doc or {}).get("timing") or {}
        total = t.get("total_s")
        if total is None and t:
            total = (t.get("setup_s") or 0) + t["sampling_s"] if "sampling_s" in t else max(t.values())
        detail = ", ".join(f"{k.removesuffix('_s')} {float(v):.2f} s" for k, v in t.items() if _finite(v))
        add(stage, name, total, detail)
    for s in SETS:
        name = str(measurement_path(Path(), s))
        m = _measure_summary(d.artifacts[name])
        detail = ""
        if m and m.get("per_pose"):
            per = m["per_pose"]
            per_s = f"{per:.3g} s" if per >= 1 else f"{1e3 * per:.3g} ms"
            detail = f"{m['rows']} rows, {per_s} per pose (from the rows' times)"
        add(f"measure ({s})", name, m.get("span") if m else None, detail)
    ident = d.doc(IDENTIFIED)
    add("identify", IDENTIFIED, ((ident or {}).get("timing") or {}).get("seconds"),
        f"{((ident or {}).get('solver') or {}).get('iterations', '–')} iterations" if ident else "")
    ver = d.doc(VERIFICATION)
    add("verify", VERIFICATION, ((ver or {}).get("timing") or {}).get("seconds"))
    rows.append(["report", seconds(report_seconds), "now", f"{REPORT}/{INDEX}", f"{len(p.images)} figures"])
    return ('<section id="timing"><h2>7. Timing</h2><p>Durations the stages recorded in their artifacts; '
            "a measurement campaign's is the span of its rows' time stamps (for imported data, the "
            "original campaign's clock).</p>"
            + table(["stage", "duration", "artifact written (UTC)", "artifact", "detail"], rows) + "</section>")


def section_files(p: Page) -> str:
    rows, classes = [], []
    for name, a in p.data.artifacts.items():
        doc = a.doc or {}
        state = {"ok": "up to date", "missing": "missing", "stale": "stale", "unreadable": "unreadable"}[a.status]
        rows.append([name, doc.get("schema", "–"), doc.get("calib_version", "–"), doc.get("created", "–"),
                     state + (f": {a.message}" if a.message else "")])
        classes.append(a.status)
    return ('<section id="files"><h2>8. Artifacts</h2>'
            + table(["file", "schema", "calib", "created", "state"], rows, "small", row_classes=classes)
            + "</section>")


CSS = """
:root { --ink:#1d2430; --muted:#5b6573; --line:#d8dde4; --bg:#f5f7fa; --nom:#c0392b; --cal:#1f6fb4; }
* { box-sizing: border-box; }
body { margin:0; background:var(--bg); color:var(--ink);
  font: 14px/1.45 system-ui, -apple-system, "Segoe UI", Roboto, "DejaVu Sans", "Liberation Sans", Arial, sans-serif; }
main { max-width: 1120px; margin: 0 auto; padding: 24px 28px 48px; background:#fff; min-height:100vh;
  box-shadow: 0 0 0 1px var(--line); }
header h1 { margin: 0 0 2px; font-size: 24px; }
header .sub { color: var(--muted); margin: 0 0 14px; }
nav { font-size: 13px; margin: 0 0 18px; color: var(--muted); }
nav a { color: var(--cal); text-decoration: none; margin-right: 12px; }
h2 { font-size: 18px; margin: 30px 0 10px; padding-bottom: 4px; border-bottom: 2px solid var(--line); }
h3 { font-size: 15px; margin: 18px 0 6px; }
p { margin: 6px 0 10px; }
.summary { border: 1px solid var(--line); border-radius: 8px; padding: 14px; background: #fbfcfe; }
.cards { display: flex; flex-wrap: wrap; gap: 10px; }
.card { flex: 1 1 180px; border: 1px solid var(--line); border-radius: 6px; padding: 8px 10px; background: #fff; }
.k { font-size: 11px; text-transform: uppercase; letter-spacing: .04em; color: var(--muted); }
.v { font-size: 17px; font-weight: 600; margin: 2px 0; overflow-wrap: anywhere; }
.s { font-size: 12px; color: var(--muted); }
.perf { display: flex; flex-wrap: wrap; gap: 18px; align-items: center; margin-top: 12px; }
.rate { flex: 0 0 260px; }
.big { font-size: 40px; font-weight: 700; color: var(--cal); line-height: 1.1; }
.errtab { flex: 1 1 360px; }
table { border-collapse: collapse; margin: 6px 0 12px; font-size: 13px; }
th, td { border: 1px solid var(--line); padding: 3px 8px; text-align: left; vertical-align: top; }
thead th { background: #eef1f5; font-weight: 600; }
tbody tr:nth-child(even) td { background: #fafbfc; }
table.num td, table.grid td, table.errs td { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
table.num td:first-child, table.errs td:first-child { text-align: left; }
table.errs { font-size: 15px; width: 100%; }
table.errs td:nth-child(2) { color: var(--nom); }
table.errs td:nth-child(4) { color: var(--cal); font-weight: 700; }
table.errs td:nth-child(3) { color: var(--muted); text-align: center; }
table.kv th { background: #f4f6f9; font-weight: 600; width: 240px; }
table.kv td { overflow-wrap: anywhere; }
table.small { font-size: 12px; }
table.grid th.elem { background: #f4f6f9; font-weight: 600; white-space: nowrap; }
td.fixed, span.fixed { color: #8a929c; background: #f1f2f4 !important; }
td.unident, span.unident { color: #8a4b00; background: #fff1dc !important; }
td.flagged, span.flagged { background: #fff6cc !important; }
td small { color: var(--muted); }
.tag { font-size: 10px; color: #fff; background: var(--cal); border-radius: 3px; padding: 0 4px; vertical-align: 1px; }
figure { margin: 12px 0 18px; }
figure img { display: block; max-width: 100%; height: auto; border: 1px solid var(--line); border-radius: 4px; }
figcaption { font-size: 12px; color: var(--muted); margin-top: 4px; }
.note { border-left: 4px solid var(--cal); background: #eef5fc; padding: 6px 10px; border-radius: 0 4px 4px 0; }
.note.warn { border-left-color: #d68910; background: #fdf5e6; }
.warnbox { border: 1px solid #e7c27d; background: #fdf7ea; border-radius: 6px; padding: 8px 12px; margin: 12px 0; }
.warnbox ul { margin: 4px 0 0 18px; padding: 0; }
tr.stale td, tr.unreadable td { background: #fdf0e6 !important; }
tr.missing td { color: #8a929c; }
details { margin: 8px 0 12px; }
summary { cursor: pointer; color: var(--cal); }
footer { margin-top: 30px; color: var(--muted); font-size: 12px; border-top: 1px solid var(--line); padding-top: 8px; }
@media print { body { background: #fff; } main { box-shadow: none; } details { display: block; } }
"""


def render(p: Page, t0: float) -> str:
    model = p.data.doc(MODEL)
    title_robot = _robot_name(p.run, model) or ((model or {}).get("cell") or {}).get("name") or p.run.name
    body = [section_summary(p), section_problems(p), section_cell(p), section_measured(p), section_parameters(p),
            section_residuals(p), section_verification(p), section_outliers(p)]
    body.append(section_timing(p, time.perf_counter() - t0))
    body.append(section_files(p))
    now = _dt.datetime.now(_dt.timezone.utc).replace(microsecond=0).isoformat()
    notes = "".join(note(n, "warn") for n in p.notes)
    nav = ('<nav><a href="#summary">Summary</a><a href="#cell">Cell and robot</a><a href="#measured">Measured</a>'
           '<a href="#parameters">Parameters</a><a href="#residuals">Residuals</a>'
           '<a href="#verification">Verification</a><a href="#outliers">Outliers</a><a href="#timing">Timing</a>'
           '<a href="#files">Artifacts</a></nav>')
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">"
            f"<title>{e(f'Calibration report: {title_robot}')}</title><style>{CSS}</style></head><body><main>"
            f"<header><h1>Calibration report: {e(title_robot)}</h1>"
            f"<p class=\"sub\">run {e(p.run.resolve())} · written {e(now)} by calib {e(__version__)}</p></header>"
            f"{nav}{notes}{''.join(body)}"
            f"<footer>Generated by <code>calib report</code>. Lengths in mm, angles in mrad unless stated. "
            f"Figures are the PNG files next to this page.</footer></main></body></html>\n")


def run_report(run: Path, plots: bool = True) -> ReportResult:
    """Write RUN/report/index.html (+ report/*.png) from whatever artifacts RUN holds."""
    t0 = time.perf_counter()
    run = Path(run)
    if not run.is_dir():
        raise CalibError("is not a run folder; start one with `calib model RUN --cell CELL.yaml`", run)
    data = load_run(run)
    if all(a.status == "missing" for a in data.artifacts.values()):
        raise CalibError("holds no calib artifact to report on; start with `calib model RUN --cell CELL.yaml`", run)
    page = Page(run, data, plots)
    text = render(page, t0)
    path = run / REPORT / INDEX
    atomic_write_text(path, text)
    missing = [f"{name} is missing" for name, a in data.artifacts.items() if a.status == "missing"]
    bad = [f"{name} is {a.status}" for name, a in data.artifacts.items() if a.status in ("stale", "unreadable")]
    return ReportResult(path, page.images, bad + page.notes + missing, time.perf_counter() - t0)
