"""`--driver rosbag --bag PATH`: measurements from a recorded ROS 1 or ROS 2 bag (sqlite3 or mcap).

The robot's joint states and the tracker's markers are read from the topics named in cell.yaml
(`measure.rosbag`, see docs/measure.md). The static plateaus where the robot stood still give one
row each: joints and markers averaged over the plateau minus its edges, each marker's spread.
The tracker's clock offset is estimated from the motion itself (unless given), and plateaus are
matched to the planned poses of the run's selection when there is one.
"""

from __future__ import annotations

import logging
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import CalibError
from ..measurements import Reading
from .base import Driver, PlannedPose

log = logging.getLogger(__name__)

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
POINT_TYPES = ("geometry_msgs/msg/PointStamped", "geometry_msgs/msg/PoseStamped",
               "geometry_msgs/msg/TransformStamped", "geometry_msgs/msg/Vector3Stamped")
BODY_TYPES = ("geometry_msgs/msg/PoseStamped", "geometry_msgs/msg/TransformStamped", "tf2_msgs/msg/TFMessage",
              "geometry_msgs/msg/PoseWithCovarianceStamped")
OFFSET_STEP = 0.05  # [s] grid of the clock-offset correlation


@dataclass
class Plateau:
    """A time window (robot clock) where every joint stood still, and what it gave."""

    start: float
    end: float
    q: np.ndarray
    markers: np.ndarray  # (M, 3), NaN = not seen
    std: np.ndarray  # (M,)
    samples: np.ndarray  # (M,) tracker samples used per marker
    dropped: int = 0  # tracker samples rejected as glitches
    pose: str = ""
    kind: str = "measure"


@dataclass
class BagData:
    """Time series read from a bag: joints on the robot's clock, markers on the tracker's."""

    tj: np.ndarray  # (N,)
    Q: np.ndarray  # (N, nj)
    marker_t: list[np.ndarray] = field(default_factory=list)  # per model marker (K_m,)
    marker_p: list[np.ndarray] = field(default_factory=list)  # per model marker (K_m, 3)
    topics: dict[str, str] = field(default_factory=dict)  # every topic of the bag -> type
    fmt: str = ""


def _stamp(msg: Any, t_bag: int, use_header: bool) -> float:
    """Message time [s]: its header stamp, else (zero stamp or stamps: bag) its record time."""
    if use_header:
        header = getattr(msg, "header", None)
        st = getattr(header, "stamp", None)
        if st is not None:
            sec = getattr(st, "sec", None)
            sec = getattr(st, "secs", 0) if sec is None else sec
            ns = getattr(st, "nanosec", None)
            ns = getattr(st, "nsecs", 0) if ns is None else ns
            if sec or ns:
                return float(sec) + float(ns) * 1e-9
    return t_bag * 1e-9


def _quat_matrix(x: float, y: float, z: float, w: float) -> np.ndarray:
    """Rotation matrix of a (not necessarily unit) quaternion."""
    n = np.sqrt(x * x + y * y + z * z + w * w)
    if not n > 0:
        return np.full((3, 3), np.nan)
    x, y, z, w = x / n, y / n, z / n, w / n
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def _xyz(v: Any) -> list[float]:
    return [float(v.x), float(v.y), float(v.z)]


def _point_of(msg: Any, msgtype: str) -> list[float]:
    """The point carried by a PointStamped / PoseStamped / TransformStamped / Vector3Stamped."""
    if msgtype.endswith("PointStamped"):
        return _xyz(msg.point)
    if msgtype.endswith("PoseStamped"):
        return _xyz(msg.pose.position)
    if msgtype.endswith("TransformStamped"):
        return _xyz(msg.transform.translation)
    return _xyz(msg.vector)


def _pose_of(msg: Any, msgtype: str) -> tuple[np.ndarray, np.ndarray]:
    """(R, t) of a PoseStamped / PoseWithCovarianceStamped / TransformStamped."""
    if msgtype.endswith("TransformStamped"):
        t, q = msg.transform.translation, msg.transform.rotation
    elif msgtype.endswith("PoseWithCovarianceStamped"):
        t, q = msg.pose.pose.position, msg.pose.pose.orientation
    else:
        t, q = msg.pose.position, msg.pose.orientation
    return _quat_matrix(q.x, q.y, q.z, q.w), np.array(_xyz(t))


def _band_end(Q: np.ndarray, i: int, tol: float, chunk: int = 4096) -> int:
    """The first index j > i at which some joint leaves the band of width `tol` started at i."""
    n = len(Q)
    lo, hi = Q[i].copy(), Q[i].copy()
    start = i + 1
    while start < n:
        block = Q[start:start + chunk]
        run_lo = np.minimum(np.minimum.accumulate(block, axis=0), lo)
        run_hi = np.maximum(np.maximum.accumulate(block, axis=0), hi)
        out = np.flatnonzero(((run_hi - run_lo) > tol).any(axis=1))
        if len(out):
            return start + int(out[0])
        lo, hi = run_lo[-1], run_hi[-1]
        start += chunk
    return n


def find_plateaus(t: np.ndarray, Q: np.ndarray, tol: float, min_duration: float) -> list[tuple[int, int]]:
    """Index ranges [i, j) where every joint stays within a band of `tol` for at least min_duration.

    Scans left to right: a plateau starts at the first sample from which the band holds for
    min_duration, and runs until a joint leaves the band. Samples that cannot start a plateau are
    found in one vectorised pass (forward rolling max - min), so long bags stay fast.
    """
    import pandas as pd

    n = len(t)
    if n == 0:
        return []
    Q = np.asarray(Q, float)
    # forward windows [t_i, t_i + min_duration]: roll backwards over the time-reversed series
    rev_t = pd.to_datetime((t[-1] - t[::-1]) * 1e9, unit="ns")
    frame = pd.DataFrame(Q[::-1], index=rev_t)
    window = pd.Timedelta(seconds=float(min_duration)) + pd.Timedelta(nanoseconds=1)
    spread = (frame.rolling(window).max() - frame.rolling(window).min()).to_numpy()[::-1]
    # a start candidate: the band holds over its whole forward window and the window is long enough
    reach = np.searchsorted(t, t + min_duration, side="left")  # first sample at or past t_i + min_duration
    candidate = (spread <= tol).all(axis=1) & (reach < n)  # a superset of the true starts
    out: list[tuple[int, int]] = []
    starts = np.flatnonzero(candidate)
    k = 0
    while k < len(starts):
        i = int(starts[k])
        j = _band_end(Q, i, tol)
        if t[j - 1] - t[i] >= min_duration:
            out.append((i, j))
            k = int(np.searchsorted(starts, j))
        else:
            k += 1
    return out


def _binned(t: np.ndarray, X: np.ndarray, origin: float, step: float, robust: bool) -> tuple[int, np.ndarray]:
    """Values of X averaged (median when robust) in bins of `step` from `origin`: (first bin, (B, k))."""
    import pandas as pd

    b = np.floor((t - origin) / step).astype(np.int64)
    frame = pd.DataFrame(X).groupby(b)
    agg = frame.median() if robust else frame.mean()
    first = int(agg.index.min())
    out = np.full((int(agg.index.max()) - first + 1, X.shape[1]), np.nan)
    out[agg.index.to_numpy() - first] = agg.to_numpy(float)
    return first, out


def _speed(values: np.ndarray, step: float) -> np.ndarray:
    """Speed magnitude between consecutive bins (NaN where a bin is empty)."""
    d = np.diff(values, axis=0) / step
    return np.sqrt(np.sum(d * d, axis=1))


def estimate_clock_offset(data: BagData, step: float = OFFSET_STEP) -> tuple[float, float]:
    """Offset d (tracker stamp + d = robot stamp) that best lines up the tracker's motion with the robot's.

    Cross-correlates the robot's joint speed with the markers' speed (glitch-robust medians in bins of
    `step`) over every lag that overlaps; returns (d, correlation coefficient at the peak).
    """
    origin_r = float(data.tj[0])
    first_r, qb = _binned(data.tj, data.Q, origin_r, step, robust=False)
    qb = _fill(qb)
    r = np.sum(np.abs(np.diff(qb, axis=0)), axis=1) / step
    speeds = []
    ts = [t for t in data.marker_t if len(t)]
    if not ts:
        return 0.0, float("nan")
    origin_s = float(min(t[0] for t in ts))
    span = int(np.floor((max(t[-1] for t in ts) - origin_s) / step)) + 1
    for t, p in zip(data.marker_t, data.marker_p):
        if len(t) < 3:
            continue
        first, pb = _binned(t, p, origin_s, step, robust=True)
        sp = np.full(span, np.nan)
        v = _speed(pb, step)
        sp[first: first + len(v)] = v
        speeds.append(sp)
    if not speeds:
        return 0.0, float("nan")
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # bins where no marker was seen
        s = np.nanmedian(np.stack(speeds), axis=0) if len(speeds) > 1 else speeds[0]
    valid = np.isfinite(s)
    if valid.sum() < 10 or len(r) < 10:
        return 0.0, float("nan")
    cap = np.nanpercentile(s, 98)
    s = np.where(valid, np.minimum(s, cap), np.nanmedian(s))
    r = np.minimum(r, np.percentile(r, 98))
    r = (r - r.mean()) / (r.std() or 1.0)
    s = (s - s.mean()) / (s.std() or 1.0)
    n = len(r) + len(s) - 1
    size = 1 << int(np.ceil(np.log2(n)))
    # c[L] = sum_k r[k + L] s[k]: the tracker's bin k lines up with the robot's bin k + L
    c = np.fft.irfft(np.fft.rfft(r, size) * np.conj(np.fft.rfft(s, size)), size)
    lags = np.arange(-(len(s) - 1), len(r))
    c = np.concatenate([c[size - (len(s) - 1):], c[:len(r)]]) if len(s) > 1 else c[:len(r)]
    overlap = np.minimum(len(r), lags + len(s)) - np.maximum(0, lags)
    c = np.where(overlap >= 0.3 * min(len(r), len(s)), c, -np.inf)
    k = int(np.argmax(c))
    frac = 0.0
    if 0 < k < len(c) - 1 and np.isfinite(c[k - 1]) and np.isfinite(c[k + 1]):
        den = c[k - 1] - 2 * c[k] + c[k + 1]
        frac = float(np.clip(0.5 * (c[k - 1] - c[k + 1]) / den, -0.5, 0.5)) if den < 0 else 0.0
    L = int(lags[k])
    a, b = max(0, L), min(len(r), L + len(s))  # robot bins a..b line up with tracker bins a-L..b-L
    coef = float(np.corrcoef(r[a:b], s[a - L:b - L])[0, 1]) if b - a > 2 else float("nan")
    lag = L + frac
    # robot bin (first_r + k + L) starts at origin_r + ...; tracker bin k at origin_s + ...
    d = (origin_r + first_r * step + lag * step) - origin_s
    return float(d), coef


def _fill(X: np.ndarray) -> np.ndarray:
    """Fill empty bins by carrying the last value forward (then backward)."""
    import pandas as pd

    return pd.DataFrame(X).ffill().bfill().to_numpy(float)


def robust_mean(P: np.ndarray, min_samples: int) -> tuple[np.ndarray, float, int, int]:
    """Mean of a marker's samples without glitches: (mean, spread [m], samples kept, dropped)."""
    P = P[np.isfinite(P).all(axis=1)]
    if len(P) < min_samples:
        return np.full(3, np.nan), float("nan"), 0, 0
    med = np.median(P, axis=0)
    d = np.linalg.norm(P - med, axis=1)
    keep = d <= max(3.5 * float(np.median(d)), 1e-6)
    X = P[keep]
    if len(X) < min_samples:
        return np.full(3, np.nan), float("nan"), 0, len(P)
    spread = float(np.sqrt(np.mean(np.var(X, axis=0)))) if len(X) > 1 else float("nan")
    return X.mean(axis=0), spread, len(X), int((~keep).sum())


class RosbagDriver(Driver):
    """Reads a whole bag: one row per static plateau, matched to the plan when the run has one."""

    name = "rosbag"
    follows_plan = False

    def __init__(self, ctx, set_name, options: dict[str, Any]):
        super().__init__(ctx, set_name, options)
        if not options.get("bag"):
            raise CalibError("--driver rosbag needs --bag PATH (a ROS 1 .bag file or a ROS 2 bag folder)")
        self.path = Path(options["bag"])
        raw = ((ctx.cell.raw.get("measure") or {}).get("rosbag")) or {}
        if not isinstance(raw, dict):
            raise CalibError("measure.rosbag must be a mapping of settings", ctx.cell.path, "field measure.rosbag")
        self.where = "field measure.rosbag"
        self.cfg = DEFAULTS | raw
        if not any(k in raw for k in ("markers", "marker_array", "rigid_body")):
            raise CalibError("measure.rosbag names no tracker topic: give markers: {marker: topic}, "
                             "marker_array: TOPIC, or rigid_body: {topic: TOPIC, points: {marker: [x, y, z]}}",
                             ctx.cell.path, self.where)
        for key in ("still_tolerance", "min_duration", "edge", "match_tolerance", "scale"):
            try:
                self.cfg[key] = float(self.cfg[key])
            except (TypeError, ValueError):
                raise CalibError(f"{key} must be a number, got {self.cfg[key]!r}", ctx.cell.path,
                                 f"{self.where}.{key}") from None
        self._plateaus: list[Plateau] | None = None
        self._info: dict[str, Any] = {}

    # -- reading the bag ------------------------------------------------------------------------

    def _bag_paths(self) -> list[Path]:
        """What AnyReader opens: the .bag file, or the ROS 2 bag folder (also given as its .db3/.mcap)."""
        p = self.path
        if not p.exists():
            raise CalibError("bag not found", p)
        if p.is_file() and p.suffix in (".db3", ".mcap") and (p.parent / "metadata.yaml").is_file():
            p = p.parent
        if p.is_file() and p.suffix != ".bag":
            raise CalibError("is neither a ROS 1 .bag file nor a ROS 2 bag folder (with metadata.yaml)", p)
        return [p]

    def _tracker_topics(self) -> dict[str, str]:
        """Topic -> role (marker name, 'marker_array' or 'rigid_body') from the settings."""
        cfg, cell = self.cfg, self.ctx.cell.path
        names = list(self.ctx.model.marker_names)
        roles: dict[str, str] = {}
        if cfg.get("markers"):
            if not isinstance(cfg["markers"], dict):
                raise CalibError("markers must map each marker to its PointStamped topic", cell, f"{self.where}.markers")
            for m, topic in cfg["markers"].items():
                if m not in names:
                    raise CalibError(f"names marker '{m}', which the cell does not define; markers are: "
                                     + ", ".join(names), cell, f"{self.where}.markers")
                roles[str(topic)] = str(m)
        if cfg.get("marker_array"):
            ma = cfg["marker_array"]
            topic = ma.get("topic") if isinstance(ma, dict) else ma
            if not topic:
                raise CalibError("marker_array needs a topic", cell, f"{self.where}.marker_array")
            roles[str(topic)] = "marker_array"
        if cfg.get("rigid_body"):
            rb = cfg["rigid_body"]
            if not isinstance(rb, dict) or not rb.get("topic") or not isinstance(rb.get("points"), dict):
                raise CalibError("rigid_body needs topic: TOPIC and points: {marker: [x, y, z]} (the markers "
                                 "in the tracked body's frame)", cell, f"{self.where}.rigid_body")
            for m, v in rb["points"].items():
                if m not in names:
                    raise CalibError(f"names marker '{m}', which the cell does not define; markers are: "
                                     + ", ".join(names), cell, f"{self.where}.rigid_body.points")
                if not (isinstance(v, (list, tuple)) and len(v) == 3):
                    raise CalibError(f"point of marker {m} must be [x, y, z], got {v!r}", cell,
                                     f"{self.where}.rigid_body.points")
            roles[str(rb["topic"])] = "rigid_body"
        return roles

    def _marker_ids(self) -> dict[str, str]:
        """MarkerArray key ('<id>', '<ns>' or '<ns>/<id>') -> model marker (default: i-th id = i-th marker)."""
        ma = self.cfg["marker_array"]
        names = list(self.ctx.model.marker_names)
        ids = ma.get("ids") if isinstance(ma, dict) else None
        if not ids:
            return {str(i): m for i, m in enumerate(names)}
        for key, m in ids.items():
            if m not in names:
                raise CalibError(f"maps id {key} to marker '{m}', which the cell does not define; markers are: "
                                 + ", ".join(names), self.ctx.cell.path, f"{self.where}.marker_array.ids")
        return {str(k): str(v) for k, v in ids.items()}

    def _read(self) -> BagData:
        """One pass over the bag: joint samples (all calibrated joints known) and marker samples."""
        from rosbags.highlevel import AnyReader, AnyReaderError
        from rosbags.typesys import Stores, get_typestore

        from ..progress import task

        paths = self._bag_paths()
        is1 = paths[0].suffix == ".bag"
        store = get_typestore(Stores.ROS1_NOETIC if is1 else Stores.ROS2_HUMBLE)
        joints = list(self.ctx.model.joint_names)
        index = {j: k for k, j in enumerate(joints)}
        roles = self._tracker_topics()
        js_topic = str(self.cfg["joint_states"])
        use_header = str(self.cfg["stamps"]) != "bag"
        names = list(self.ctx.model.marker_names)
        mindex = {m: k for k, m in enumerate(names)}
        mt: list[list[float]] = [[] for _ in names]
        mp: list[list[list[float]]] = [[] for _ in names]
        tj: list[float] = []
        qs: list[list[float]] = []
        current = [float("nan")] * len(joints)
        known = 0
        seen_names: set[str] = set()
        ids = self._marker_ids() if "marker_array" in roles.values() else {}
        rb = self.cfg.get("rigid_body") or {}
        body_points = {mindex[m]: np.asarray(v, float) for m, v in (rb.get("points") or {}).items()}
        frame = str(rb.get("frame") or rb.get("child_frame") or "")
        scale = self.cfg["scale"]
        try:
            reader = AnyReader(paths, default_typestore=store)
            reader.open()
        except (AnyReaderError, OSError, ValueError, KeyError) as exc:
            raise CalibError(f"cannot be read as a rosbag ({exc})", self.path) from None
        try:
            topics = {name: (info.msgtype or "?") for name, info in reader.topics.items()}
            listing = ", ".join(f"{n} ({t})" for n, t in sorted(topics.items())) or "none"
            for topic, role in [(js_topic, "joint states")] + list(roles.items()):
                if topic not in topics:
                    raise CalibError(f"has no topic {topic} ({role}, from measure.rosbag in the cell); "
                                     f"its topics are: {listing}", self.path)
            if topics[js_topic] != "sensor_msgs/msg/JointState":
                raise CalibError(f"topic {js_topic} carries {topics[js_topic]}, not sensor_msgs/JointState",
                                 self.path)
            for topic, role in roles.items():
                want = {"marker_array": ("visualization_msgs/msg/MarkerArray",),
                        "rigid_body": BODY_TYPES}.get(role, POINT_TYPES)
                if topics[topic] not in want:
                    raise CalibError(f"topic {topic} ({role}) carries {topics[topic]}; expected "
                                     + " or ".join(w.replace('/msg/', '/') for w in want), self.path)
                if role == "rigid_body" and topics[topic].endswith("TFMessage") and not frame:
                    raise CalibError(f"topic {topic} is tf: give rigid_body.frame, the child frame of the "
                                     "tracked body", self.ctx.cell.path, f"{self.where}.rigid_body")
            conns = [c for c in reader.connections if c.topic == js_topic or c.topic in roles]
            total = sum(c.msgcount for c in conns)
            with task(f"read {self.path.name}", total) as advance:
                for n, (con, t_bag, rawdata) in enumerate(reader.messages(connections=conns)):
                    if n % 2000 == 1999:
                        advance(2000)
                    try:
                        msg = reader.deserialize(rawdata, con.msgtype)
                    except Exception as exc:  # noqa: BLE001 - a damaged message: say which
                        raise CalibError(f"message {n} on {con.topic} cannot be decoded ({exc})", self.path) from None
                    if con.topic == js_topic:
                        pos = np.asarray(msg.position, float)
                        if len(pos) < len(msg.name):
                            continue
                        for name, v in zip(msg.name, pos):
                            seen_names.add(name)
                            k = index.get(name)
                            if k is not None:
                                if current[k] != current[k]:
                                    known += 1
                                current[k] = float(v)
                        if known == len(joints):
                            tj.append(_stamp(msg, t_bag, use_header))
                            qs.append(list(current))
                        continue
                    role = roles[con.topic]
                    if role == "marker_array":
                        for mk in msg.markers:
                            if int(mk.action) != 0:
                                continue
                            m = ids.get(str(mk.id)) or ids.get(f"{mk.ns}/{mk.id}") or ids.get(str(mk.ns))
                            if m is None:
                                continue
                            mt[mindex[m]].append(_stamp(mk, t_bag, use_header))
                            mp[mindex[m]].append(_xyz(mk.pose.position))
                    elif role == "rigid_body":
                        ts = t_bag
                        if con.msgtype.endswith("TFMessage"):
                            items = [(tr, "geometry_msgs/msg/TransformStamped") for tr in msg.transforms
                                     if tr.child_frame_id.lstrip("/") == frame.lstrip("/")]
                        else:
                            items = [(msg, con.msgtype)]
                        for item, typ in items:
                            R, p = _pose_of(item, typ)
                            ts = _stamp(item, t_bag, use_header)
                            for k, b in body_points.items():
                                mt[k].append(ts)
                                mp[k].append(list(R @ b + p))
                    else:
                        k = mindex[role]
                        mt[k].append(_stamp(msg, t_bag, use_header))
                        mp[k].append(_point_of(msg, con.msgtype))
        finally:
            reader.close()
        if not tj:
            missing = [j for j in joints if j not in seen_names]
            if missing:
                raise CalibError(f"topic {js_topic} has no joint {', '.join(missing)} (a calibrated joint); "
                                 f"it has: {', '.join(sorted(seen_names)) or 'no joints at all'}", self.path)
            raise CalibError(f"topic {js_topic} has no message", self.path)
        tj_a = np.asarray(tj)
        order = np.argsort(tj_a, kind="stable")
        data = BagData(tj_a[order], np.asarray(qs)[order], topics=topics, fmt="ros1" if is1 else "ros2")
        for k in range(len(names)):
            t = np.asarray(mt[k], float)
            p = np.asarray(mp[k], float).reshape(-1, 3) * scale
            o = np.argsort(t, kind="stable")
            data.marker_t.append(t[o])
            data.marker_p.append(p[o])
        biggest = max((float(np.nanmax(np.abs(p))) for p in data.marker_p if len(p)), default=0.0)
        if biggest > 50.0:
            raise CalibError(f"tracker coordinates up to {biggest:.4g}: give metres (or set measure.rosbag.scale, "
                             "e.g. 0.001 for millimetres)", self.path)
        return data

    # -- plateaus, clock offset, plan ----------------------------------------------------------

    def _analyse(self) -> list[Plateau]:
        """Read the bag once and turn it into matched plateaus; fills the header's summary."""
        if self._plateaus is not None:
            return self._plateaus
        cfg = self.cfg
        data = self._read()
        names = list(self.ctx.model.marker_names)
        given = cfg["clock_offset"]
        if given in (None, "auto"):
            offset, corr = estimate_clock_offset(data)
            off_info = {"seconds": round(offset, 4), "source": "estimated from the motion",
                        "correlation": None if not np.isfinite(corr) else round(corr, 3)}
            if np.isfinite(corr) and corr < 0.3:
                log.warning("clock offset %.3f s between robot and tracker is uncertain (correlation %.2f); "
                            "set measure.rosbag.clock_offset if you know it", offset, corr)
        else:
            try:
                offset = float(given)
            except (TypeError, ValueError):
                raise CalibError(f"clock_offset must be 'auto' or seconds, got {given!r}", self.ctx.cell.path,
                                 f"{self.where}.clock_offset") from None
            off_info = {"seconds": offset, "source": "given"}
        spans = find_plateaus(data.tj, data.Q, cfg["still_tolerance"], cfg["min_duration"])
        if not spans:
            steps = np.abs(np.diff(data.Q, axis=0)).max(axis=1) if len(data.Q) > 1 else np.zeros(1)
            raise CalibError(f"the robot never stood still for {cfg['min_duration']} s within "
                             f"{cfg['still_tolerance']:g} (joint samples move by a median "
                             f"{float(np.median(steps)):.3g} per message); raise measure.rosbag.still_tolerance "
                             "or lower min_duration", self.path)
        plateaus: list[Plateau] = []
        edge = cfg["edge"]
        min_samples = int(cfg["min_samples"])
        for i, j in spans:
            t0, t1 = float(data.tj[i]), float(data.tj[j - 1])
            a, b = t0 + edge, t1 - edge
            if b - a < 0.25 * (t1 - t0):  # edges longer than the plateau: keep its middle half
                a, b = t0 + 0.25 * (t1 - t0), t1 - 0.25 * (t1 - t0)
            sel = (data.tj >= a) & (data.tj <= b)
            q = data.Q[sel].mean(axis=0) if sel.any() else data.Q[i:j].mean(axis=0)
            P = np.full((len(names), 3), np.nan)
            S = np.full(len(names), np.nan)
            N = np.zeros(len(names), int)
            dropped = 0
            for k in range(len(names)):
                tt = data.marker_t[k] + offset
                lo, hi = np.searchsorted(tt, a), np.searchsorted(tt, b, side="right")
                P[k], S[k], N[k], dr = robust_mean(data.marker_p[k][lo:hi], min_samples)
                dropped += dr
            plateaus.append(Plateau(t0, t1, q, P, S, N, dropped))
        info: dict[str, Any] = {"bag": self.path.name, "format": data.fmt, "clock_offset": off_info,
                                "plateaus": len(plateaus),
                                "settings": {k: cfg[k] for k in DEFAULTS},
                                "glitches_dropped": int(sum(p.dropped for p in plateaus))}
        never = [m for k, m in enumerate(names) if not any(np.isfinite(p.markers[k, 0]) for p in plateaus)]
        if never:
            info["markers_never_seen"] = never
            log.warning("marker %s was never seen on a plateau of %s", ", ".join(never), self.path)
        self._match(plateaus, info)
        self._plateaus, self._info = plateaus, info
        return plateaus

    def _match(self, plateaus: list[Plateau], info: dict[str, Any]) -> None:
        """Give plateaus the pose ids of the plan they reached; report unreached plans, unmatched plateaus."""
        from stages.measure import load_plan, selection_path

        plan: list[PlannedPose] = []
        if selection_path(self.ctx.run, self.set_name).exists():
            plan, plan_info = load_plan(self.ctx, self.set_name, None, 0)
            info["plan"] = plan_info
        tol = self.cfg["match_tolerance"]
        unmatched: list[dict[str, Any]] = []
        if plan:
            Qp = np.stack([p.q for p in plan])
            owner: dict[int, int] = {}
            for i, pl in enumerate(plateaus):
                d = np.abs(Qp - pl.q).max(axis=1)
                k = int(np.argmin(d))
                if d[k] <= tol:
                    other = owner.get(k)
                    if other is None or (pl.end - pl.start) > (plateaus[other].end - plateaus[other].start):
                        if other is not None:
                            unmatched.append(self._unmatched(other, plateaus[other], plan[k].pose, float(d[k])))
                        owner[k] = i
                    else:
                        unmatched.append(self._unmatched(i, pl, plan[k].pose, float(d[k])))
                else:
                    unmatched.append(self._unmatched(i, pl, plan[k].pose, float(d[k])))
            for k, i in owner.items():
                plateaus[i].pose, plateaus[i].kind = plan[k].pose, plan[k].kind
            reached = set(owner)
            unreached = [p.pose for k, p in enumerate(plan) if k not in reached and p.kind == "measure"]
            info["matched"] = sum(1 for k in owner if plan[k].kind == "measure")
            info["unreached"] = unreached
            if unreached:
                log.warning("%d planned pose(s) never reached in %s: %s", len(unreached), self.path.name,
                            ", ".join(unreached[:20]) + (" ..." if len(unreached) > 20 else ""))
            if unmatched:
                log.warning("%d plateau(s) match no planned pose within %g (%s)", len(unmatched), tol,
                            "kept as p<N>" if self.cfg["unmatched"] == "keep" else "dropped")
        info["unmatched"] = unmatched
        for i, pl in enumerate(plateaus):
            if not pl.pose:
                pl.pose = f"p{i + 1:04d}"
                pl.kind = "measure" if (not plan or self.cfg["unmatched"] == "keep") else "drop"

    @staticmethod
    def _unmatched(i: int, pl: Plateau, nearest: str, dist: float) -> dict[str, Any]:
        return {"plateau": f"p{i + 1:04d}", "time": round(pl.start, 3), "nearest": nearest,
                "distance": round(dist, 6)}

    # -- Driver interface ----------------------------------------------------------------------

    def meta(self) -> dict[str, Any]:
        """The bag, settings, clock offset and plan matching, for the measurement header."""
        self._analyse()
        return {"source": self.path.name, "rosbag": self._info}

    def readings(self, plan: list[PlannedPose]) -> Iterator[Reading]:
        """One Reading per plateau in time order (approach poses as approach rows)."""
        max_std = self.cfg.get("max_std")
        max_std = float(max_std) if max_std is not None else None
        nm = len(self.ctx.model.marker_names)
        for pl in self._analyse():
            mid = 0.5 * (pl.start + pl.end)
            if pl.kind == "drop":
                continue
            if pl.kind != "measure":
                yield Reading(pl.pose, pl.q, np.full((nm, 3), np.nan), "approach", mid, kind=pl.kind)
                continue
            seen = np.isfinite(pl.markers[:, 0])
            status, message = "ok", ""
            if not seen.any():
                status, message = "tracker_lost", "no marker seen on this plateau"
            elif max_std is not None and np.nanmax(pl.std[seen]) > max_std:
                status = "too_noisy"
                message = f"marker spread {np.nanmax(pl.std[seen]):.3g} m > max_std {max_std:g}"
            yield Reading(pl.pose, pl.q, pl.markers, status, mid, pl.std, message=message)
