"""Numerical settings of the reduced model, kept apart from the physics (the scene)."""

from __future__ import annotations

import dataclasses
import math

from .contract import check_integer, check_range, dataclass_attrs


@dataclasses.dataclass(frozen=True, kw_only=True)
class Numerics:
    """How the reduced model is integrated.

    The model is integrated in s = ln V (the volume in units of V0, falling from 0) with
    state ln R and t, where it is smooth to the end of drying (V ~ 1e-25).

    Parameters
    ----------
    rtol, atol : float
        Relative and absolute tolerances of the embedded 8(5,3) Runge-Kutta pair (and, in
        stiff stick phases, of Rodas4) on (ln R, t); since ln R is integrated, atol bounds
        the relative error of R. Every run checks the model's invariants (the line never
        advances, theta never exceeds theta_e) and ends as `Outcome.INVARIANT_BROKEN` where
        the solution breaks them by more than 10 rtol even after it was integrated again
        with rtol and atol tightened tenfold, twice (`reduced.kernel.integrate_checked`:
        needed only at rtol ~ 1e-2; the result records ``rtol_used``). Where a stick phase is stiff (a
        creeping stick at small k_ev), the kernel takes the L-stable Rosenbrock pair
        Rodas4 of order 4(3) with the same tolerances. At k_ev = 1e-7, alpha = 100 the
        stuck line grazes d theta/dt = 0; the explicit pair alone, at its stability
        boundary there, broke it into spurious stick phases at loose tolerances (4359 and
        729 at rtol 1e-4 and 1e-6), while Rodas4 finds the 14 stick phases of a tight run
        at every rtol from 1e-4 to 1e-12. A scene whose freely moving line is stiff
        (`reduced.kernel.free_line_rate` above `reduced.kernel.STIFF_SCENE_RATE`: k_ev
        below ~7e-5 at the paper's angles) takes Rodas4 in long stiff slip and
        constant-friction phases too, where the line dries at a nearly constant angle;
        the result's ``integrator`` attribute names the method and ``stiff_steps``
        counts the Rodas4 steps. There a stiff line lies on its quasi-static line, within
        its own error of the stick rate's zero: a depinning by the stick rate in a Rodas4
        step counts only where the quasi-static angle rises (at small alpha the line
        otherwise switched nearly every step), and ``refused_depinnings`` counts the
        crossings refused.
    max_step : float
        Largest step in ln V; it also bounds the spacing of the stored samples from which
        the deposit profile is interpolated. The default, 100, is longer than any run (ln V
        ends above -71 for every allowed solute_tol), so the step is set by the tolerances
        alone: a cap of 1 cost 20-40 % more steps in the long final slip and bought no
        accuracy (at the default rtol the ring radii moved by < 1e-11 and the cumulative
        deposit by < 5e-9, far below its error against a tight run, 4e-7 on the default
        scene): the quintic interpolant of the samples is as accurate as the steps.
    solute_tol : float
        The run ends when all but this fraction of the solute is deposited.
    accumulation_rtol : float
        Near the innermost ring the stick-slip cycles shrink geometrically towards an
        accumulation point (infinitely many switches in finite time). Once a full cycle
        moves the line by less than accumulation_rtol * R, the limit R_S is extrapolated
        (Aitken) from the last three cycles and the run goes on in slip. A line that depins
        at theta_R within 10 accumulation_rtol * R of R_h, the radius below which a slip
        from theta_R no longer raises the angle (Eq. 20's R_S, the limit of the cycles),
        has accumulated there: R_S = R_h.
    cycle_resolution : float
        Where theta_R is within a few per mille of theta_e, each stick-slip cycle moves the
        line by Delta L = R (1 - (theta_R / theta_e)^(1/3)) (Eq. 15), and a run would need
        ~1 / (Delta L / R) cycles per e-fold of R (6e4 below R0 / e^2 at theta_R = 0.9999
        theta_e). A scene whose Eq. 15 spacing is below cycle_resolution * R (theta_R
        above 0.997 theta_e at the default 1e-3) runs its first full cycle, then goes on
        with the cycle-averaged line held at theta_R (the quasi-static receding mode, in
        closed form) down to the radius where a free slip at theta_R no longer raises the
        angle (where the rings end), and slips from there to the end. The rings inside
        that radius are not resolved; the result's ``averaged_radius`` says where the
        averaging began (NaN where it did not) and its outcome message says so. At every
        volume the held line is within one cycle's Delta L of the full staircase: against
        64 full runs (theta_e 0.4 and 0.8, theta_R 0.9975-0.9995 theta_e, k_ev 1e-4 to
        1e-10, alpha 100 and inf) the rings outside it were the same to the bit, the
        drying time agreed within 5.4e-4 and the radius at every deposited fraction within
        4.0e-3 R (the first cycle's Delta L), 3x to 3000x faster. 0 resolves
        every cycle.
    max_steps, max_events : int
        Limits on accepted steps and switching events; reaching one ends the run as a
        failure that keeps what it computed. A stick-slip run two events short of
        max_events averages the cycles beyond it instead (held at theta_R, as for
        cycle_resolution) and completes; its ``averaged_radius`` and outcome message say
        from where.
    throw : bool
        Raise `SimulationError` on failure (True) or return the partial result with its
        outcome recorded in the attributes (False).
    """

    rtol: float = 1e-10
    atol: float = 1e-12
    max_step: float = 100.0
    solute_tol: float = 1e-12
    accumulation_rtol: float = 1e-7
    cycle_resolution: float = 1e-3
    max_steps: int = 200_000
    max_events: int = 20_000
    throw: bool = True

    def __post_init__(self):
        set_ = object.__setattr__
        set_(self, "rtol", check_range("rtol", self.rtol, 1e-15, 1e-2))
        set_(self, "atol", check_range("atol", self.atol, 1e-300, 1e-2))
        set_(self, "max_step", check_range("max_step", self.max_step, 0.0, 100.0, low_open=True))
        set_(self, "solute_tol", check_range("solute_tol", self.solute_tol, 1e-15, 0.1))
        set_(
            self,
            "accumulation_rtol",
            check_range("accumulation_rtol", self.accumulation_rtol, 1e-14, 0.1),
        )
        set_(self, "cycle_resolution", check_range("cycle_resolution", self.cycle_resolution, 0.0, 0.01))
        for name in ("max_steps", "max_events"):
            set_(self, name, check_integer(name, getattr(self, name), 1, 10**9))
        if not isinstance(self.throw, bool):
            raise ValueError(f"throw={self.throw!r} must be True or False")

    @property
    def final_volume(self) -> float:
        """V/V0 at which the undeposited solute, 2 sqrt(V) - V, equals solute_tol."""
        root = self.solute_tol / (1.0 + math.sqrt(1.0 - self.solute_tol))  # 1 - sqrt(1 - tol)
        return root * root

    def as_attrs(self, prefix: str = "numerics_") -> dict:
        """The settings as netCDF-safe attributes (booleans as 0/1; a new dict each call)."""
        return dataclass_attrs(self, prefix)

    def replace(self, **changes) -> Numerics:
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)
