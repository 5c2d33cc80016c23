"""HTML building blocks of the report: escaping, number formats (SI in, mm/mrad out), tables, notes, figures."""

from __future__ import annotations

import html
from typing import Any

import numpy as np


def e(x: Any) -> str:
    """Escaped text for HTML content and attribute values."""
    return html.escape(str(x), quote=True)


def finite(v: Any) -> bool:
    try:
        return v is not None and bool(np.isfinite(float(v)))
    except (TypeError, ValueError):
        return False


def mm(v: Any, digits: int = 3) -> str:
    """A length in metres as millimetres (no unit: tables carry it in the header)."""
    return f"{1e3 * float(v):.{digits}f}" if finite(v) else "–"


def mm_u(v: Any, digits: int = 3) -> str:
    return f"{mm(v, digits)} mm" if finite(v) else "–"


def seconds(v: Any) -> str:
    if not finite(v):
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
    return f"{k * float(v):.{digits}f}" if finite(v) else "–"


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

