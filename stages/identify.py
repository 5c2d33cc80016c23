"""`calib identify`: least squares over all marker positions -> identified.yaml."""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from calibcli.artifacts import write_yaml
from calibcli.errors import CalibError
from calibcli.estimation import fit
from calibcli.gravity import cell_gravity_torques
from calibcli.identifiability import analyse, resolvable_pivot
from calibcli.kinds import Campaign
from calibcli.kinds.rows import measured_campaign, row_sigma
from calibcli.measurements import MeasurementSet, load_measurements
from calibcli.run import IDENTIFIED, MODEL, RunContext, load_context, measurement_path
from calibcli.se3 import exp6, matrix_to_rpy
from calibcli.solvers import make_solver
from calibcli.terms import joint_inputs, model_terms, select_groups

log = logging.getLogger(__name__)

WEAK = {"m": 1e-3, "rad": 1e-3}  # a geometric estimate with a larger standard error is flagged


@dataclass(frozen=True)
class IdentifyOptions:
    """How to identify: solver, error model, parameter groups, outlier rejection."""

    solver: str = "gauss-newton"
    model: str = "geometric"
    fix: tuple[str, ...] = ()
    free: tuple[str, ...] = ()
    max_iterations: int | None = None
    tol: float = 1e-8
    reject_sigma: float = 5.0  # readings beyond this many robust sigmas are rejected; 0 = keep all
    max_rounds: int = 6


@dataclass
class IdentifyResult:
    path: Path
    doc: dict
    theta: np.ndarray
    tracker_to_base: np.ndarray
    free: list[int] = field(default_factory=list)  # indices into (theta, own unknowns)
    own: np.ndarray = field(default_factory=lambda: np.zeros(0))  # the measurement kinds' own unknowns


def _check_data(ctx: RunContext, data: MeasurementSet, campaign: Campaign, n_free: int) -> None:
    joints = data.header.get("joints")
    if joints is not None and list(joints) != list(ctx.model.joint_names):
        unknown = [j for j in joints if j not in ctx.model.joint_names]
        what = f"joint '{unknown[0]}' that the model does not know" if unknown else "other joints"
        raise CalibError(f"was measured with {what} (model: {', '.join(ctx.model.joint_names)}); "
                         "remeasure or rerun `calib model` with the right cell", data.path)
    need_poses = int(np.ceil(n_free / campaign.rows_per_pose)) + 1
    if campaign.n_rows <= n_free or len(data.poses) < need_poses:
        raise CalibError(f"holds {len(data.poses)} usable poses ({campaign.n_readings} marker readings) for "
                         f"{n_free} parameters: at least {need_poses} poses are needed, "
                         f"{2 * n_free} recommended (twice the parameters)", data.path)


def tracker_campaign(ctx: RunContext, data: MeasurementSet, terms: tuple[str, ...]) -> Campaign:
    """The calibration rows as measurement kinds (tracker, fixed points), with the active joint terms' inputs."""
    return measured_campaign(ctx, data, lambda Q, d: joint_inputs(terms, Q, d, lambda q: cell_gravity_torques(ctx, q)))


def candidate_parameters(ctx: RunContext, campaign: Campaign, opts: IdentifyOptions) -> list[int]:
    """The parameters the options free, among model.yaml's identifiable set (see below)."""
    model = ctx.model
    group_mask = select_groups(list(model.parameters), opts.model, list(opts.fix), list(opts.free))
    if not campaign.observes_base:  # no kind sees the tracker -> base placement: hold it at nominal
        group_mask = [m and p.group != "base" for m, p in zip(group_mask, model.parameters)]
    ident = set(ctx.identifiable)
    # model.yaml's identifiable set holds for the full geometric model; with groups fixed or
    # restricted, parameters it left out may carry what the fixed ones did (e.g. the offset of a
    # parallel joint): then the rank analysis below decides among all selected parameters
    restricted = bool(opts.fix or opts.free)
    robot = [i for i, p in enumerate(model.parameters)
             if group_mask[i] and (i in ident or restricted if p.geometric else True)]
    return robot + [model.n_params + k for k in range(len(campaign.unknowns))]


def identify(ctx: RunContext, data: MeasurementSet, opts: IdentifyOptions) -> IdentifyResult:
    """Estimate the free parameters from a calibration set; returns the document it writes."""
    t0 = time.time()
    try:
        terms = model_terms(opts.model)
        solver = make_solver(opts.solver, opts.max_iterations, opts.tol)
    except ValueError as exc:
        raise CalibError(str(exc)) from None
    campaign = tracker_campaign(ctx, data, terms)
    try:
        candidates = candidate_parameters(ctx, campaign, opts)
    except ValueError as exc:
        raise CalibError(str(exc)) from None
    _check_data(ctx, data, campaign, len(candidates))

    # initial guess: registered base, nominal robot, unknown markers estimated
    nominal = ctx.nominal_markers()
    model, theta, own = campaign.start(ctx.model, ctx.model.zero_theta(np.nan_to_num(nominal)))
    T0 = model.placements[0].origin
    params = list(model.parameters) + campaign.unknowns
    _, J0 = campaign.residuals(model, theta, own, campaign.all_readings())
    rank = analyse(J0, params, candidates, min_pivot=resolvable_pivot(row_sigma(ctx, campaign)))
    free = list(rank.kept)
    unidentifiable = [i for i in candidates if i not in rank.kept]

    f = fit(model, campaign, theta, own, free, solver, opts.reject_sigma, opts.max_rounds, source=data.path)
    theta, own = f.theta, f.own
    std = np.sqrt(np.clip(np.diag(f.cov), 0, None))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = f.cov / np.outer(std, std)

    # fold the base correction into the tracker -> base transform
    T_final = T0 @ exp6(theta[:6])
    theta[:6] = 0.0
    final = model.with_base(T_final)
    errors = campaign.errors(final, theta, own)
    active, rejected = f.active, f.rejected
    values = np.concatenate([theta, own])

    entries = []
    for i, p in enumerate(params):
        if i in free:
            status = "estimated"
        elif i in unidentifiable:
            status = "unidentifiable"
        else:
            status = "fixed"
        entry = {"name": p.name, "group": p.group, "unit": p.unit, "estimate": float(values[i]), "status": status}
        if i in free:
            k = free.index(i)
            entry["std_error"] = float(std[k])
            if p.unit in WEAK and std[k] > WEAK[p.unit]:
                entry["flag"] = "poorly determined"
            elif not p.geometric and abs(values[i]) < 2 * std[k]:
                entry["flag"] = "not significant"
        if status == "unidentifiable":
            entry["flag"] = "not identifiable from these poses"
            entry["absorbed_by"] = [params[k].name for k, _ in rank.dropped.get(i, [])]
        entries.append(entry)
    high = []
    for a in range(len(free)):
        for b in range(a + 1, len(free)):
            if abs(corr[a, b]) > 0.95:
                high.append({"a": params[free[a]].name, "b": params[free[b]].name,
                             "rho": round(float(corr[a, b]), 4)})
    used = np.concatenate([e[a] for e, a in zip(errors, active)])
    summary: dict = {}
    for kind, e, a, rj in zip(campaign.kinds, errors, active, rejected):
        summary |= kind.summary(e, a, rj)
    rejected_list = [kind.label(int(i)) | {"error": float(e[i])}
                     for kind, e, rj in zip(campaign.kinds, errors, rejected) for i in np.flatnonzero(rj)]
    n_rejected = int(sum(rj.sum() for rj in rejected))
    doc = {
        "model": opts.model,
        "solver": {"name": solver.name, "iterations": f.iterations, "stopping": f.last.reason,
                   "tolerance": opts.tol, "iteration_cap": solver.max_iterations, "rounds": f.rounds,
                   "final_cost": float(f.last.cost), "per_round": f.per_round},
        "groups": {"fix": list(opts.fix), "free": list(opts.free)},
        "data": {"set": "calibration", "poses": len(data.poses), "readings": campaign.n_readings,
                 "used": int(sum(a.sum() for a in active)), "rejected": n_rejected,
                 "reject_sigma": opts.reject_sigma},
        "tracker_to_base": {"xyz": T_final[:3, 3], "rpy": matrix_to_rpy(T_final[:3, :3]), "matrix": T_final},
        "markers": {m: model.marker_points(theta)[j] for j, m in enumerate(model.marker_names)},
        "residuals": {"rms": float(np.sqrt(np.mean(used ** 2))), "max": float(used.max()),
                      "sigma_per_axis": float(np.sqrt(f.s2))} | summary,
        "counts": {"free": len(free), "unidentifiable": len(unidentifiable)},
        "parameters": entries,
        "correlation": {"parameters": [params[i].name for i in free],
                        "matrix": np.round(np.nan_to_num(corr), 4)},
        "high_correlations": high,
        "rejected_readings": rejected_list,
        "timing": {"seconds": round(time.time() - t0, 4)},
        "theta": theta,
    }
    if len(own):
        doc["unknowns"] = {p.name: float(v) for p, v in zip(campaign.unknowns, own)}
    return IdentifyResult(ctx.run / IDENTIFIED, doc, theta, T_final, free, own)


def run_identify(run: Path, opts: IdentifyOptions = IdentifyOptions()) -> IdentifyResult:
    """Read RUN's model and calibration measurements, identify, write RUN/identified.yaml."""
    ctx = load_context(run)
    mpath = measurement_path(run, "calibration")
    data = load_measurements(mpath, list(ctx.model.joint_names), list(ctx.model.marker_names),
                             rerun=f"calib measure {run}")
    result = identify(ctx, data, opts)
    write_yaml(result.path, "calib/identified", result.doc, {"model": run / MODEL, "measurements": mpath})
    return result
