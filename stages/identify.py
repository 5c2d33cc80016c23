"""`calib identify`: least squares over all marker positions -> identified.yaml."""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from calibcli.artifacts import write_yaml
from calibcli.errors import CalibError
from calibcli.identifiability import analyse
from calibcli.measurements import MeasurementSet, load_measurements
from calibcli.parameters import select_groups
from calibcli.plausibility import fail_if, fit_problems, record
from calibcli.registration import CHI3_MEDIAN, register
from calibcli.run import IDENTIFIED, MODEL, RunContext, load_context, measurement_path
from calibcli.runlock import writes_run
from calibcli.se3 import exp6, matrix_to_rpy
from calibcli.solvers import make_solver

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
    free: list[int] = field(default_factory=list)


def _check_data(ctx: RunContext, data: MeasurementSet, n_free: int) -> None:
    joints = data.header.get("joints")
    if joints is not None and list(joints) != list(ctx.model.joint_names):
        unknown = [j for j in joints if j not in ctx.model.joint_names]
        what = f"joint '{unknown[0]}' that the model does not know" if unknown else "other joints"
        raise CalibError(f"was measured with {what} (model: {', '.join(ctx.model.joint_names)}); "
                         "remeasure or rerun `calib model` with the right cell", data.path)
    nm = len(ctx.model.marker_names)
    need_poses = int(np.ceil(n_free / (3 * nm))) + 1
    if data.n_readings * 3 <= n_free or len(data.poses) < need_poses:
        raise CalibError(f"holds {len(data.poses)} usable poses ({data.n_readings} marker readings) for "
                         f"{n_free} parameters: at least {need_poses} poses are needed, "
                         f"{2 * n_free} recommended (twice the parameters)", data.path)


def identify(ctx: RunContext, data: MeasurementSet, opts: IdentifyOptions) -> IdentifyResult:
    """Estimate the free parameters from a calibration set; returns the document it writes."""
    t0 = time.time()
    model = ctx.model
    terms = opts.model.split("+")
    try:
        group_mask = select_groups(list(model.parameters), opts.model, list(opts.fix), list(opts.free))
        solver = make_solver(opts.solver, opts.max_iterations, opts.tol)
    except ValueError as exc:
        raise CalibError(str(exc)) from None
    ident = set(ctx.identifiable)
    # model.yaml's identifiable set holds for the full geometric model; with groups fixed or
    # restricted, parameters it left out may carry what the fixed ones did (e.g. the offset of a
    # parallel joint): then the rank analysis below decides among all selected parameters
    restricted = bool(opts.fix or opts.free)
    candidates = [i for i, p in enumerate(model.parameters)
                  if group_mask[i] and (i in ident or restricted if p.geometric else True)]
    _check_data(ctx, data, len(candidates))
    Q, P = data.Q, data.P
    tau = None
    if "compliance" in terms:
        from calibcli.simulation import cell_gravity_torques

        tau = cell_gravity_torques(ctx, Q)
    direction = data.direction if "backlash" in terms else None

    # initial guess: registered base, nominal robot, unknown markers estimated
    nominal = ctx.nominal_markers()
    known = np.isfinite(nominal[:, 0])
    theta = model.zero_theta(np.nan_to_num(nominal))
    T0, markers = register(model.tool_frames(theta, Q), P, np.nan_to_num(nominal), known)
    model = model.with_base(T0)
    theta[model.marker_slice] = markers.ravel()

    observed = np.isfinite(P[..., 0])
    J0 = model.jacobian(theta, Q, tau, direction)
    rank = analyse(J0[observed], model, candidates)
    free = list(rank.kept)
    unidentifiable = [i for i in candidates if i not in rank.kept]

    def residuals(active: np.ndarray):
        """x -> (residuals, Jacobian) over the readings in `active`, for the free parameters."""
        def evaluate(xv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            th = theta.copy()
            th[free] = xv
            pred = model.markers(th, Q, tau, direction)
            J = model.jacobian(th, Q, tau, direction)
            return (P - pred)[active].ravel(), J[active][..., free].reshape(-1, len(free))
        return evaluate

    rejected = np.zeros_like(observed)
    total_iterations = 0
    per_round: list[dict] = []  # each solve of the outlier-rejection loop
    rounds = 0
    x = theta[free].copy()
    for rounds in range(1, opts.max_rounds + 1):  # noqa: B007 - `rounds` is reported
        active = observed & ~rejected
        res = solver.solve(residuals(active), x)
        x = res.x
        total_iterations += res.iterations
        per_round.append({"iterations": res.iterations, "stopping": res.reason,
                          "readings": int(active.sum()), "cost": float(res.cost)})
        theta[free] = x
        err = np.linalg.norm(P - model.markers(theta, Q, tau, direction), axis=2)
        if opts.reject_sigma <= 0 or rounds == opts.max_rounds:  # every rejection is followed by a solve
            break
        sigma = np.median(err[active]) / CHI3_MEDIAN
        new = active & (err > opts.reject_sigma * sigma)
        if not new.any():
            break
        rejected |= new
        if (observed & ~rejected).sum() * 3 <= len(free):
            raise CalibError("too many readings rejected as outliers to identify the model", data.path)

    active = observed & ~rejected
    r, J = residuals(active)(x)
    dof = max(len(r) - len(free), 1)
    s2 = float(r @ r) / dof
    JtJ = J.T @ J
    cov = s2 * np.linalg.pinv(JtJ)
    std = np.sqrt(np.clip(np.diag(cov), 0, None))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(std, std)

    # fold the base correction into the tracker -> base transform
    T_final = T0 @ exp6(theta[:6])
    theta[:6] = 0.0
    err = np.linalg.norm(P - model.with_base(T_final).markers(theta, Q, tau, direction), axis=2)

    std_full = np.full(model.n_params, np.nan)
    std_full[free] = std
    params = []
    for i, p in enumerate(model.parameters):
        if i in free:
            status = "estimated"
        elif i in unidentifiable:
            status = "unidentifiable"
        else:
            status = "fixed"
        entry = {"name": p.name, "group": p.group, "unit": p.unit, "estimate": float(theta[i]), "status": status}
        if i in free:
            k = free.index(i)
            entry["std_error"] = float(std[k])
            if p.unit in WEAK and std[k] > WEAK[p.unit]:
                entry["flag"] = "poorly determined"
            elif p.group in ("compliance", "backlash") and abs(theta[i]) < 2 * std[k]:
                entry["flag"] = "not significant"
        if status == "unidentifiable":
            entry["flag"] = "not identifiable from these poses"
            entry["absorbed_by"] = [model.parameters[k].name for k, _ in rank.dropped.get(i, [])]
        params.append(entry)
    high = []
    for a in range(len(free)):
        for b in range(a + 1, len(free)):
            if abs(corr[a, b]) > 0.95:
                high.append({"a": model.parameters[free[a]].name, "b": model.parameters[free[b]].name,
                             "rho": round(float(corr[a, b]), 4)})
    per_marker = {}
    for j, name in enumerate(model.marker_names):
        e = err[active[:, j], j]
        per_marker[name] = {"rms": float(np.sqrt(np.mean(e**2))) if len(e) else None,
                            "max": float(e.max()) if len(e) else None, "readings": int(len(e)),
                            "rejected": int(rejected[:, j].sum())}
    rejected_list = [{"pose": data.poses[i], "marker": model.marker_names[j], "error": float(err[i, j])}
                     for i, j in np.argwhere(rejected)]
    doc = {
        "model": opts.model,
        "solver": {"name": solver.name, "iterations": total_iterations, "stopping": res.reason,
                   "tolerance": opts.tol, "iteration_cap": solver.max_iterations, "rounds": rounds,
                   "final_cost": float(res.cost), "per_round": per_round},
        "groups": {"fix": list(opts.fix), "free": list(opts.free)},
        "data": {"set": "calibration", "poses": len(data.poses), "readings": int(observed.sum()),
                 "used": int(active.sum()), "rejected": int(rejected.sum()),
                 "reject_sigma": opts.reject_sigma},
        "tracker_to_base": {"xyz": T_final[:3, 3], "rpy": matrix_to_rpy(T_final[:3, :3]), "matrix": T_final},
        "markers": {m: model.marker_points(theta)[j] for j, m in enumerate(model.marker_names)},
        "residuals": {"rms": float(np.sqrt(np.mean(err[active] ** 2))), "max": float(err[active].max()),
                      "sigma_per_axis": float(np.sqrt(s2)), "per_marker": per_marker},
        "counts": {"free": len(free), "unidentifiable": len(unidentifiable)},
        "parameters": params,
        "correlation": {"parameters": [model.parameters[i].name for i in free],
                        "matrix": np.round(np.nan_to_num(corr), 4)},
        "high_correlations": high,
        "rejected_readings": rejected_list,
        "timing": {"seconds": round(time.time() - t0, 4)},
        "theta": theta,
    }
    return IdentifyResult(ctx.run / IDENTIFIED, doc, theta, T_final, free)


@writes_run("identify")
def run_identify(run: Path, opts: IdentifyOptions = IdentifyOptions()) -> IdentifyResult:
    """Read RUN's model and calibration measurements, identify, write RUN/identified.yaml."""
    ctx = load_context(run)
    mpath = measurement_path(run, "calibration")
    data = load_measurements(mpath, list(ctx.model.joint_names), list(ctx.model.marker_names),
                             rerun=f"calib measure {run}")
    result = identify(ctx, data, opts)
    problems = fit_problems(result.doc, ctx.cell.tracker_noise)
    result.doc["plausibility"] = record(problems)
    write_yaml(result.path, "calib/identified", result.doc, {"model": run / MODEL, "measurements": mpath})
    fail_if(problems, result.path, "the fit")  # written (to look at), then exit 1
    return result
