"""The calibration parameter vector: structured ids (element, axis) and groups, one fixed layout.

Layout: 6 per placement (tracker->base first, then every URDF joint on the chain, fixed ones
included; tx ty tz rx ry rz of M' = M exp(delta) in that joint's frame), 3 per marker (its
position in tool_link), then one compliance and one backlash term per calibrated joint.
"""

from __future__ import annotations

from dataclasses import dataclass

AXES6 = ("tx", "ty", "tz", "rx", "ry", "rz")
GROUPS = ("base", "markers", "offsets", "translations", "rotations", "compliance", "backlash")
GEOMETRIC = ("base", "markers", "offsets", "translations", "rotations")


@dataclass(frozen=True)
class Parameter:
    """One scalar parameter: what it belongs to (element), which component (axis), its group."""

    name: str
    group: str
    element: str
    axis: str
    unit: str

    @property
    def geometric(self) -> bool:
        return self.group in GEOMETRIC


def placement_parameters(name: str, motion: str | None, axis_index: int | None) -> list[Parameter]:
    """The 6 parameters of one placement; the one along a moving joint's axis is its offset."""
    out = []
    for i, ax in enumerate(AXES6):
        if name == "base":
            group = "base"
        elif motion == "revolute" and i == 3 + (axis_index or 0):
            group = "offsets"
        elif motion == "prismatic" and i == (axis_index or 0):
            group = "offsets"
        else:
            group = "translations" if i < 3 else "rotations"
        out.append(Parameter(f"{name}.{ax}", group, name, ax, "m" if i < 3 else "rad"))
    return out


def marker_parameters(marker: str) -> list[Parameter]:
    return [Parameter(f"marker.{marker}.{c}", "markers", marker, c, "m") for c in "xyz"]


def joint_term_parameters(joints: list[str], types: list[str]) -> list[Parameter]:
    """Compliance (rad/(N m) or m/N) and backlash (half play, rad or m) per calibrated joint."""
    out = []
    for j, t in zip(joints, types):
        out.append(Parameter(f"compliance.{j}", "compliance", j, "c",
                             "rad/(N m)" if t == "revolute" else "m/N"))
    for j, t in zip(joints, types):
        out.append(Parameter(f"backlash.{j}", "backlash", j, "b", "rad" if t == "revolute" else "m"))
    return out


def select_groups(params: list[Parameter], model: str, fix: list[str], free: list[str]) -> list[bool]:
    """Which parameters to estimate, from the error model name and --fix/--free group lists.

    `model` is "geometric" optionally followed by "+compliance" and/or "+backlash". `free`
    restricts the robot's geometric groups to those listed (base and markers stay free);
    `fix` removes groups.
    """
    for g in list(fix) + list(free):
        if g not in GROUPS:
            raise ValueError(f"unknown parameter group '{g}'; groups are: {', '.join(GROUPS)}")
    terms = model.split("+")
    if terms[0] != "geometric" or any(t not in ("compliance", "backlash") for t in terms[1:]):
        raise ValueError(f"unknown model '{model}'; use geometric, geometric+compliance, "
                         "geometric+backlash or geometric+compliance+backlash")
    robot = set(free) if free else set(GEOMETRIC)
    wanted = ({"base", "markers"} | robot | set(terms[1:])) - set(fix)
    return [p.group in wanted for p in params]
