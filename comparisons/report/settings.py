"""How much the report computes (quick or full) and the tolerances its sentences are judged by."""

from __future__ import annotations

import dataclasses

import numpy as np

from reduced import Scene

#: the ring-radius difference below which the two models count as agreeing
RING_TOLERANCE = 0.02
#: the ring-radius error the speed comparison asks of every integrator
SPEED_ACCURACY = 1e-6
#: the base scene's equilibrium angle (rad): the deposit section's theta_R runs from 0 to it
THETA_E = Scene().theta_e


def _geomspace(start: float, stop: float, num: int) -> tuple:
    return tuple(float(x) for x in np.geomspace(start, stop, num))


@dataclasses.dataclass(frozen=True, kw_only=True)
class ReportSettings:
    """How much to compute: `quick()` for the test suite, `full()` for the real report.

    The validity map runs its thin films at `map_cells` cells to V = `map_volume_end`
    (the rings laid down before then, and the profile while V >= 0.1, are what it compares).
    The work-precision runs take `wp_our_rtols` (the reduced kernel) and `wp_scipy_rtols`,
    `wp_repeats` timings each; the identifiability map fits `fit_rings` x `fit_sigmas` and
    `fit_coverage` lists (rings, sigma, level) of the coverage checks; the whole deposits
    are compared over `deposit_k_ev` x `deposit_theta_r` (rad). The validity map's films
    run through the sweep engine on every core, into `map_store` if given, and so do the
    films one level coarser that give their error (half the cells, four times rtol), into
    the store beside it (``map.nc`` -> ``map.coarser.nc``, `profile.error_store`).
    """

    n_cells: int
    fig3_theta_r: tuple
    k_ev_series: tuple
    map_k_ev: tuple
    map_theta_r: tuple
    map_cells: int
    map_volume_end: float
    wp_cells: tuple
    wp_rtols: tuple
    wp_reference_cells: int
    failure_k_ev: tuple
    failure_theta_r: tuple
    failure_timeout: float
    explicit_cells: tuple
    wp_our_rtols: tuple
    wp_scipy_rtols: tuple
    wp_repeats: int
    wp_timeout: float
    fit_rings: tuple
    fit_sigmas: tuple
    fit_coverage: tuple
    deposit_k_ev: tuple
    deposit_theta_r: tuple
    #: a sweep store of the validity map's thin films: read if finished, resumed if not, else written
    map_store: str | None = None

    @classmethod
    def quick(cls) -> ReportSettings:
        return cls(
            n_cells=50,
            fig3_theta_r=(0.0, 0.16, 0.32),
            k_ev_series=(1e-4, 1e-3, 1e-2),
            map_k_ev=tuple(float(k) for k in np.geomspace(1e-4, 1e-2, 8)),
            map_theta_r=tuple(float(t) for t in np.linspace(0.04, 0.36, 8)),
            map_cells=32,
            map_volume_end=0.05,
            wp_cells=(25, 50),
            wp_rtols=(1e-4, 1e-5),
            wp_reference_cells=100,
            failure_k_ev=tuple(float(k) for k in np.geomspace(1e-8, 1e-1, 8)),
            failure_theta_r=(0.2,),
            failure_timeout=3.0,  # a loaded machine stalls Radau and BDF at 1 s
            explicit_cells=(16, 32),
            wp_our_rtols=_geomspace(1e-4, 1e-12, 5),
            wp_scipy_rtols=_geomspace(1e-4, 1e-9, 3),
            wp_repeats=2,
            wp_timeout=5.0,
            fit_rings=(2, 3, 4, 5, 6, 7),
            fit_sigmas=(1e-3, 3e-3, 1e-2, 3e-2),
            fit_coverage=(),  # the coverage draws are checked in the full report and the tests
            # without k_ev = 1e-4, whose receding films take tens of thousands of steps with
            # the fitted angle (its coupling to the cells is not in the Jacobian)
            deposit_k_ev=(1e-3, 1e-2),
            deposit_theta_r=(0.0, 0.5 * THETA_E, THETA_E),
        )

    @classmethod
    def full(cls) -> ReportSettings:
        return cls(
            n_cells=100,
            fig3_theta_r=(0.0, 0.08, 0.16, 0.24, 0.32, 0.4),
            k_ev_series=(1e-4, 3e-4, 1e-3, 3e-3, 1e-2),
            map_k_ev=tuple(float(k) for k in np.geomspace(1e-4, 1e-2, 24)),
            map_theta_r=tuple(float(t) for t in np.linspace(0.04, 0.36, 24)),
            map_cells=50,
            map_volume_end=1e-9,
            wp_cells=(25, 50, 100, 200),
            wp_rtols=(1e-4, 1e-5, 1e-6),
            wp_reference_cells=400,
            failure_k_ev=tuple(float(k) for k in np.geomspace(1e-8, 1e-1, 8)),
            failure_theta_r=(0.1, 0.2, 0.3),
            failure_timeout=5.0,
            explicit_cells=(16, 32, 64),
            wp_our_rtols=_geomspace(1e-4, 1e-12, 9),
            wp_scipy_rtols=_geomspace(1e-4, 1e-9, 6),
            wp_repeats=5,
            wp_timeout=20.0,
            fit_rings=(2, 3, 4, 5, 6, 7),
            fit_sigmas=(1e-3, 3e-3, 1e-2, 3e-2),
            fit_coverage=((5, 3e-3, 0.68), (5, 3e-3, 0.95), (4, 1e-2, 0.68)),
            deposit_k_ev=(1e-4, 1e-3, 1e-2),
            deposit_theta_r=tuple(float(t) for t in np.linspace(0.0, THETA_E, 5)),
        )
