"""Integrators of the reduced model side by side: work-precision and where each one fails.

The errors are those of the ring radii (the product's main number), relative, against a
tight-tolerance run of the reduced kernel (rtol 1e-13); that reference is itself checked in
the tests against the exact pinned solution, an independent scipy integration and Eq. 20.
"""

from __future__ import annotations

import enum
import math
import time
import warnings

import numpy as np
import xarray as xr

import reduced
from reduced import Numerics, Scene, phase, theory

from . import compiled_peer
from .benchmarks import REFERENCE_NUMERICS, median_time, ring_error
from .scipy_baseline import solve_ivp_rings

SCIPY_METHODS = ("RK45", "LSODA", "Radau", "BDF")
#: our kernel: DOP853 in ln V, Rodas4 where a stick phase is stiff
OURS = "reduced (DOP853 + Rodas4, ln V)"
#: the compiled general-purpose peer on our own transformed equations (the optional bench extra)
PEER = "numbalsoda DOP853 (compiled, ln V)"


class Verdict(enum.IntEnum):
    """How one integrator did on one scene of the failure map (against the reference)."""

    OK = 0
    WRONG = 1
    FAILED = 2
    STALLED = 3

    @property
    def message(self) -> str:
        """What the verdict means, in one sentence."""
        return {
            Verdict.OK: "the rings agree with the reference",
            Verdict.WRONG: "completed, but a ring is missing, extra or visibly misplaced",
            Verdict.FAILED: "the integrator gave up",
            Verdict.STALLED: "the run hit its time or step limit",
        }[self]


def _ours(scene, rtol):
    summary = reduced.run_summary(scene, Numerics(rtol=rtol, atol=min(1e-12, rtol * 1e-2)))
    return summary["radius_pin"], summary["outcome"].succeeded


def work_precision(
    scene: Scene | None = None,
    our_rtols=None,
    scipy_rtols=None,
    methods=SCIPY_METHODS,
    repeats: int = 5,
    timeout: float = 20.0,
    peer: bool = True,
) -> xr.Dataset:
    """Ring-radius error against wall time for our integrator, the compiled peer and scipy's
    methods, one point per rtol.

    The peer (`comparisons.compiled_peer`: numbalsoda's DOP853 on the same transformed
    equations, at `our_rtols`) is included when `peer` is set and numbalsoda is installed
    (``pip install -e '.[bench]'``); the result's ``peer`` attribute says which.
    """
    scene = Scene() if scene is None else scene
    our_rtols = np.geomspace(1e-4, 1e-12, 9) if our_rtols is None else np.asarray(our_rtols)
    scipy_rtols = np.geomspace(1e-4, 1e-10, 7) if scipy_rtols is None else np.asarray(scipy_rtols)
    reference = reduced.run_summary(scene, REFERENCE_NUMERICS)["radius_pin"]
    rows = []
    for rtol in our_rtols:
        radii, _ok = _ours(scene, rtol)
        seconds = median_time(lambda rtol=rtol: _ours(scene, rtol), repeats=max(repeats, 20))
        rows.append((OURS, rtol, ring_error(radii, reference), seconds))
    with_peer = peer and compiled_peer.available()
    if with_peer:
        points = compiled_peer.peer_work_precision(scene, our_rtols, repeats=max(repeats, 20), reference=reference)
        rows += [(PEER, rtol, error, seconds) for rtol, seconds, error in points]
    for method in methods:
        for rtol in scipy_rtols:
            start = time.perf_counter()
            result = solve_ivp_rings(scene, method=method, rtol=rtol, atol=1e-14, timeout=timeout)
            first = time.perf_counter() - start
            if result["status"] != "completed":
                rows.append((method, rtol, math.inf, first))
                continue
            seconds = (
                first
                if first > 1.0
                else median_time(
                    lambda method=method, rtol=rtol: solve_ivp_rings(scene, method=method, rtol=rtol, atol=1e-14),
                    repeats=repeats,
                    warmup=0,
                )
            )
            rows.append((method, rtol, ring_error(result["radius_pin"], reference), seconds))
    method, rtol, error, seconds = map(np.array, zip(*rows))
    point = ("point",)
    return xr.Dataset(
        {
            "error": (point, error, {"units": "1", "long_name": "largest relative error of the ring radii"}),
            "wall_time": (point, seconds, {"units": "s", "long_name": "median wall time of one run"}),
        },
        coords={"method": (point, method), "rtol": (point, rtol, {"units": "1"})},
        attrs={
            **scene.as_attrs(),
            "reference": "reduced kernel at rtol=1e-13, atol=1e-15, max_step=0.2",
            "peer": "included" if with_peer else compiled_peer.unavailable_reason() if peer else "not asked for",
        },
    )


def analytic_points(scene: Scene | None = None) -> list[dict]:
    """The analytic results as zero-cost points: their error against the simulation, and cost.

    Eq. 15: ring radii from r_(n+1) = r_n (theta_R/theta_e)^(1/3) starting at R0;
    Eq. 17: the critical k_ev against the simulated one (bisection on the ring count);
    Eq. 20 / 21: R_S against the simulated innermost ring (and Eq. 20 on the Fig. 6b scene,
    k_ev = 0.01, theta_R = 0.3, where it applies).
    """
    scene = Scene() if scene is None else scene
    points = []
    reference = reduced.run_summary(scene, REFERENCE_NUMERICS)
    radii = reference["radius_pin"]
    n = min(radii.size, 4)
    predicted = (scene.theta_r / scene.theta_e) ** (np.arange(n) / 3.0)
    seconds = median_time(lambda: theory.ring_spacing(scene, 1.0), repeats=200)
    points.append(
        {
            "formula": "Eq. 15 ring radii",
            "error": float(np.max(np.abs(predicted / radii[:n] - 1))),
            "wall_time": seconds,
        }
    )
    k_sim = phase.simulated_critical_k_ev(scene)
    seconds = median_time(lambda: theory.critical_k_ev(scene), repeats=200)
    points.append(
        {"formula": "Eq. 17 critical k_ev", "error": abs(theory.critical_k_ev(scene) / k_sim - 1), "wall_time": seconds}
    )
    # R_S: Eq. 20 or 21 for this scene, and Eq. 20 on the paper's Fig. 6b scene as well
    for r_s_scene in dict.fromkeys([scene, Scene(k_ev=0.01, theta_r=0.3)]):
        eq = "Eq. 20" if r_s_scene.theta_r > r_s_scene.theta_c else "Eq. 21"
        simulated = reduced.run_summary(r_s_scene, REFERENCE_NUMERICS)["innermost_ring_radius"]
        seconds = median_time(lambda s=r_s_scene: theory.innermost_ring_radius(s), repeats=200)
        points.append(
            {
                "formula": f"{eq} R_S (theta_R={r_s_scene.theta_r:g}, k_ev={r_s_scene.k_ev:g})",
                "error": abs(theory.innermost_ring_radius(r_s_scene) / simulated - 1),
                "wall_time": seconds,
            }
        )
    return points


def distinct_rings(radii: np.ndarray, rtol: float = 1e-3) -> np.ndarray:
    """Pinning radii with the micro-rings of an accumulation merged into their predecessor.

    Near R_S the cycles shrink geometrically and how many of them a run resolves depends
    on its tolerance; rings within rtol (relative) of the previous one are not counted.
    """
    keep = []
    for r in radii:
        if not keep or keep[-1] - r > rtol * keep[-1]:
            keep.append(r)
    return np.asarray(keep)


def failure_map(
    k_evs=None,
    theta_rs=(0.1, 0.2, 0.3),
    methods=(OURS,) + SCIPY_METHODS,
    rtol: float = 1e-8,
    timeout: float = 5.0,
    r_cut: float = 0.01,
    wrong_above: float = 1e-3,
    alpha: float = math.inf,
    progress=None,
) -> xr.Dataset:
    """Where each integrator fails, stalls or goes wrong, over k_ev and theta_R.

    Every method runs at the same rtol. Rings inside `r_cut` are ignored (the time-based
    baselines stop at V = 1e-8), and so are the micro-rings of an accumulation
    (`distinct_rings`). A run is "wrong" if its count of distinct rings outside r_cut
    differs from the reference or a radius errs by more than `wrong_above` (a visible
    error); "stalled" if it hit the timeout or its step limit; "failed" if the integrator
    gave up.

    The default is a pinned line (alpha = inf): with finite alpha and small k_ev the stuck
    line creeps along dtheta/dt ~ 0 (see `alpha_threshold_study`) and the switching becomes
    a grazing problem whose outcome depends on the tolerance for every integrator; that is a
    limit of the model, mapped separately.
    """
    k_evs = np.geomspace(1e-8, 1e-1, 8) if k_evs is None else np.asarray(k_evs)
    outcome = np.full((len(methods), k_evs.size, len(theta_rs)), Verdict.OK, dtype=np.int8)
    seconds = np.zeros(outcome.shape)
    for j, k_ev in enumerate(k_evs):
        for k, theta_r in enumerate(theta_rs):
            scene = Scene(k_ev=k_ev, theta_r=theta_r, alpha=alpha)
            ref = reduced.run_summary(scene, REFERENCE_NUMERICS.replace(max_steps=10**7))["radius_pin"]
            ref = distinct_rings(ref[ref > r_cut])
            for i, method in enumerate(methods):
                start = time.perf_counter()
                if method == OURS:
                    summary = reduced.run_summary(scene, Numerics(rtol=rtol, max_steps=10**6))
                    radii, status = summary["radius_pin"], ("completed" if summary["outcome"].succeeded else "stalled")
                else:
                    result = solve_ivp_rings(scene, method=method, rtol=rtol, atol=1e-14, timeout=timeout)
                    radii, status = result["radius_pin"], result["status"]
                seconds[i, j, k] = time.perf_counter() - start
                if status == "timeout" or "max_events" in status:
                    outcome[i, j, k] = Verdict.STALLED
                elif status != "completed":
                    outcome[i, j, k] = Verdict.FAILED
                elif ring_error(distinct_rings(radii[radii > r_cut]), ref) > wrong_above:
                    outcome[i, j, k] = Verdict.WRONG
                if progress is not None:
                    progress.update()
    dims = ("method", "k_ev", "theta_r")
    return xr.Dataset(
        {
            "outcome": (
                dims,
                outcome,
                {
                    "long_name": "verdict on the run (Verdict)",
                    "flag_values": np.array([int(v) for v in Verdict], dtype=np.int8),
                    "flag_meanings": " ".join(v.name.lower() for v in Verdict),
                },
            ),
            "wall_time": (dims, seconds, {"units": "s", "long_name": "wall time of the run"}),
        },
        coords={"method": list(methods), "k_ev": k_evs, "theta_r": list(theta_rs)},
        attrs={"rtol": rtol, "timeout_s": timeout, "r_cut": r_cut, "wrong_above": wrong_above, "alpha": alpha},
    )


def alpha_threshold_study(scene: Scene | None = None, alphas=None) -> xr.Dataset:
    """How far the "stuck" line creeps during its first stick phase, against alpha.

    With finite alpha the line moves in stick too, dR/dt = (...)/(1 + alpha). Eq. 16 says
    the angle falls in stick only while 1 + 4 alpha > R0 / g(theta): below the threshold
    alpha* = (R0/g(theta) - 1)/4 (theta_c or theta_R, whichever the stick passes) the line
    creeps at nearly constant angle instead of pinning and the first ring smears across the
    drop. Integrating Eq. 9 over a stick phase at R ~ R0 (B X = R / 12 g(theta)) gives the
    creep for alpha >> alpha*:

        ln(R_pin / R_depin) ~ (alpha* / (3 (1 + alpha))) (1 - (theta_R/theta_e)^2)^2

    (for theta_R < theta_c). Returns, per alpha, the creep ln(R_pin/R_depin) of the first
    stick phase, this estimate, and the ring count.
    """
    scene = Scene(k_ev=1e-5, theta_r=0.2) if scene is None else scene
    threshold = theory.alpha_pinning_threshold(scene)
    alphas = np.geomspace(threshold / 30, threshold * 100, 31) if alphas is None else np.asarray(alphas)
    creep = np.full(alphas.size, np.nan)
    count = np.zeros(alphas.size, dtype=int)
    for i, alpha in enumerate(alphas):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", theory.CreepWarning)  # creeping is what this study measures
            summary_ds = reduced.simulate(scene.replace(alpha=alpha), max_steps=10**6)
        rings = reduced.ring_table(summary_ds)
        count[i] = int(rings.ring_count)
        if count[i]:
            creep[i] = float(np.log(rings.radius_pin[0] / rings.radius_depin[0]))
    x = scene.theta_r / scene.theta_e
    estimate = threshold / (3.0 * (1.0 + alphas)) * (1.0 - x * x) ** 2
    return xr.Dataset(
        {
            "first_ring_creep": ("alpha", creep, {"units": "1", "long_name": "ln(R_pin/R_depin) of the first stick"}),
            "creep_estimate": ("alpha", estimate, {"units": "1", "long_name": "small-creep estimate from Eq. 16"}),
            "ring_count": ("alpha", count, {"units": "1", "long_name": "number of stick phases"}),
        },
        coords={"alpha": ("alpha", alphas, {"units": "1", "long_name": "stick friction k_cl"})},
        attrs={
            **scene.as_attrs(),
            "alpha_threshold_eq16": threshold,
            "ring_spacing_eq15": float(theory.ring_spacing(scene, 1.0)),
        },
    )


def simulated_alpha_threshold(study: xr.Dataset) -> float:
    """The alpha below which the first stick phase creeps further than a ring spacing.

    "Further than a ring spacing": R_pin - R_depin > Delta L of Eq. 15 at R0, i.e. the first
    ring overlaps the next. Interpolated in log alpha; NaN if not bracketed.
    """
    spacing = study.attrs["ring_spacing_eq15"]
    creep = 1.0 - np.exp(-study.first_ring_creep.values)  # (R_pin - R_depin) / R_pin
    log_alpha = np.log(study.alpha.values)
    above = creep > spacing
    crossings = np.flatnonzero(above[:-1] & ~above[1:])
    if crossings.size == 0:
        return math.nan
    i = crossings[0]
    frac = (creep[i] - spacing) / (creep[i] - creep[i + 1])
    return float(np.exp(log_alpha[i] + frac * (log_alpha[i + 1] - log_alpha[i])))
