"""The minimum of chi2: a bounded least-squares fit, and a scan that finds the valley first."""

from __future__ import annotations

import numpy as np
from scipy.optimize import least_squares

from .problem import Problem, bounds

#: the scan of `global_fit` when alpha is fitted: C k_ev points, and log10 alpha values
SCAN_POINTS_WITH_ALPHA = 13
SCAN_LOG10_ALPHA = (0.5, 2.5, 6.0)


def local_fit(problem: Problem, x0, fixed: dict | None = None, max_nfev: int = 200, tol: float = 1e-8) -> np.ndarray:
    """Least squares from x0; parameters in `fixed` (index: value) are held; `tol` the relative tolerances."""
    fixed = fixed or {}
    free = [i for i in range(len(problem.parameters)) if i not in fixed]
    low, high = bounds(problem.parameters)
    x = np.asarray(x0, dtype=float).copy()
    for i, v in fixed.items():
        x[i] = v
    if not free:
        return x

    def residuals(y):
        full = x.copy()
        full[free] = y
        return problem.residuals(full)

    # start strictly inside the bounds (a relative margin: a range can be narrow)
    margin = 1e-9 * (high[free] - low[free])
    y0 = np.clip(x[free], low[free] + margin, high[free] - margin)
    # the trust-region step of scipy may overflow in a near-singular direction (alpha far in the pinned
    # plateau) and rejects that step itself; the residuals it sees are ours and finite
    with np.errstate(over="ignore", under="ignore"):
        result = _least_squares(residuals, y0, low[free], high[free], problem, free, max_nfev, tol)
    x[free] = result.x
    return x


def _least_squares(residuals, y0, low, high, problem, free, max_nfev, tol):
    return least_squares(
        residuals,
        y0,
        bounds=(low, high),
        method="trf",
        # finite-difference steps well above the kernel's noise (radii reproducible to ~1e-12)
        x_scale=np.array([problem.parameters[i].step for i in free]),
        diff_step=1e-6,
        # chi2 to ~1e-8 relative by default: far below the 1e-3 that moves an interval's end visibly
        xtol=tol,
        ftol=tol,
        gtol=tol,
        max_nfev=max_nfev,
    )


def global_fit(problem: Problem) -> np.ndarray:
    """Least squares from the best of a scan along C k_ev (theta_R fitted at each point).

    The chi2 valley is long, curved and narrow (theta_R and C k_ev trade off), so a grid
    over both misses it; fitting theta_R on a scan of C k_ev (and alpha) follows its floor.
    theta_R starts from Eq. 15 with the outermost spacing: r_2 / r_1 = (theta_R/theta_e)^(1/3).
    """
    pars = problem.parameters
    ratio = problem.radii[1] / problem.radii[0]
    theta_r = problem.base.theta_e * min(max(ratio, 0.05), 0.99) ** 3
    theta_r = min(max(theta_r, pars[0].low), pars[0].high)
    scans = [np.linspace(pars[1].low, pars[1].high, 17 if len(pars) == 2 else SCAN_POINTS_WITH_ALPHA)]
    if len(pars) > 2:
        # creeping, sticking and pinned: the valley's floor in alpha is broad (alpha is fitted after)
        scans.append(np.array(SCAN_LOG10_ALPHA))
    grid = np.stack(np.meshgrid(*scans, indexing="ij"), axis=-1).reshape(-1, len(scans))
    candidates = []
    for point in grid:
        x = np.concatenate([[theta_r], point])
        fixed = {j + 1: v for j, v in enumerate(point)}
        candidates.append(local_fit(problem, x, fixed, max_nfev=30 if len(pars) == 2 else 12, tol=1e-6))
        theta_r = candidates[-1][0]  # the valley's floor moves smoothly along the scan
    candidates.sort(key=problem.chi2)
    fits = [local_fit(problem, x) for x in candidates[:3]]
    return min(fits, key=problem.chi2)
