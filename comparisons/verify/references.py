"""The reference values of the cases: the data file, and the command that makes it again.

``references.json`` (in this package, versioned with it) holds, for every case, model
class and quantity, the reference ``value`` (a list: one entry per component), its
``uncertainty`` (one number, the largest component's), its ``source`` and the ``method``
by which the uncertainty was estimated. A reference comes from one of three places:

- a closed form where the paper's result is exact for the model (``closed form``): the
  pinned drop (R = R0, so V = 1 - t by Eq. 3 and theta = theta_0 V by Eq. 2); theta_R =
  theta_e (Eq. 10 never selects the stick state: no ring); R_S = g(theta_R) for theta_R >
  theta_c (Eq. 20). Eq. 15 (Delta L) and Eq. 21 (R_S for theta_R < theta_c) are
  asymptotic and are stored only as ``asymptotic`` notes beside the converged values;
- a converged reduced run (``converged reduced run``): `models.reduced_model` at
  resolution 2 (rtol 3.9e-13); the uncertainty is its difference to resolution 1 (rtol
  1e-10), whose error is far larger than the finer run's. theta(V) and t(V) are read
  between the samples by cubic Hermite interpolation with the derivatives the run holds
  (`hermite_angle`, `hermite_time`), not linearly as the protocol reads a model's;
- a converged thin-film run (``converged thin-film run``): the film refined from 100 cells
  and rtol 1e-5 by cells x 2 and rtol / 4 over three levels (`models.thinfilm_model` at
  resolutions 1, 2, 4), Richardson's extrapolation with the observed order p where the
  sequence converges monotonically (`richardson`): the value is the extrapolation, the
  uncertainty its difference to the finest run; where it does not, the finest run with
  the largest difference of successive runs. The ``method`` of each entry says which.
  Where the thin film has `thinfilm.converge`, the quantities it knows (ring radii,
  theta(V), F(r)) come from it (`converge_references`, method ``thinfilm.converge: ...``)
  and only the others from the refinement run here.

`regenerate` makes the references again and `changes` lists every one that moved by more
than its stated uncertainty (old and new together).
"""

from __future__ import annotations

import datetime
import json
import math
from importlib import resources

import numpy as np

import thinfilm
from reduced import package_version, theory

from .cases import CASES
from .models import reduced_model, thinfilm_model
from .protocol import END_VOLUME, read_quantity

FORMAT = 1
#: the data file inside the package
DATA_FILE = "references.json"
#: resolutions of the film refinement (refinement factor 2)
FILM_LEVELS = (1.0, 2.0, 4.0)


def default_path():
    """Where the package keeps its references."""
    return resources.files(__package__) / DATA_FILE


def load_references(path=None) -> dict:
    """The references of the data file (the package's by default)."""
    source = default_path() if path is None else path
    with open(source, encoding="utf-8") as handle:
        data = json.load(handle)
    if data.get("format") != FORMAT:
        raise ValueError(f"{source}: format={data.get('format')!r}, this version reads format {FORMAT}")
    return data


def write_references(data: dict, path=None) -> None:
    """Write the references as the data file (indented, one reference per few lines)."""
    target = default_path() if path is None else path
    with open(target, "w", encoding="utf-8") as handle:
        json.dump(data, handle, indent=1, sort_keys=False)
        handle.write("\n")


def closed_forms(case_name: str, model_class: str) -> dict:
    """The exact closed forms of a case: quantity -> (value list, source)."""
    case = CASES[case_name]
    scene = case.scene
    out = {}
    if case_name == "pinned":
        volume = case.check(model_class, "angle_at_volume").params["volume"]
        out["end_time"] = ([1.0 - END_VOLUME], "closed form: V = 1 - t at R = R0 (Eq. 3)")
        if model_class == "cap":  # a film's angle is read from its profile, not from Eq. 2
            out["angle_at_volume"] = ([scene.theta_0 * volume], "closed form: theta = theta_0 V/V0 at R = R0 (Eq. 2)")
            out["ring_radii"] = ([1.0], "closed form: the line never moves (alpha = inf, theta_R = 0; Eq. 10)")
            out["cumulative_deposit"] = (
                [0.0, 0.0],
                "closed form: all solute reaches the pinned line (Eqs. 11-12), F(r < R0) = 0",
            )
    if case_name == "mountain" and model_class == "cap":
        out["ring_count"] = ([0.0], "closed form: theta <= theta_e = theta_R throughout, never stick (Eq. 10)")
    if model_class == "cap" and 0.0 < scene.theta_r and scene.theta_r > scene.theta_c and scene.theta_r < scene.theta_e:
        out["innermost_ring_radius"] = (
            [float(theory.g(scene, scene.theta_r))],
            "closed form: R_S = g(theta_R) for theta_R > theta_c (Eqs. 19, 20)",
        )
    return {q: v for q, v in out.items() if any(c.quantity == q for c in case.checks[model_class])}


def asymptotic_notes(case_name: str) -> dict:
    """The paper's asymptotic estimates of a case (not checked): quantity -> note."""
    scene = CASES[case_name].scene
    spacing = "Eq. 15 at r = R0 (asymptotic: slow evaporation, jump at fixed volume)"
    notes = {"ring_spacing": {"value": [float(theory.ring_spacing(scene, 1.0))], "source": spacing}}
    if 0.0 < scene.theta_r <= scene.theta_c:
        notes["innermost_ring_radius"] = {
            "value": [theory.innermost_ring_radius(scene)],
            "source": "Eq. 21, the minimum of g (asymptotic estimate of R_S for theta_R <= theta_c)",
        }
    return notes


def _bracket(ds, volume: float) -> int:
    """The index k of the samples k-1, k of a time series whose volumes bracket `volume`."""
    v = ds["volume"].values
    return max(int(np.argmax(v <= volume)), 1)


def hermite_angle(ds, volume: float) -> float:
    """theta at V from a reduced run, exact to O(h^4): ln R cubic Hermite in ln V (with dlnR/dlnV),
    then theta = theta_0 (V/V0) (R0/R)^3 (Eq. 2)."""
    k = _bracket(ds, volume)
    s0, s1 = np.log(ds["volume"].values[[k - 1, k]])
    y0, y1 = np.log(ds["contact_radius"].values[[k - 1, k]])
    d0, d1 = ds["dlnR_dlnV"].values[[k - 1, k]] * (s1 - s0)
    u = (math.log(volume) - s0) / (s1 - s0)
    y = (2 * u**3 - 3 * u**2 + 1) * y0 + (u**3 - 2 * u**2 + u) * d0 + (-2 * u**3 + 3 * u**2) * y1 + (u**3 - u**2) * d1
    return float(ds.attrs["scene_theta_0"] * volume * math.exp(-3.0 * y))


def hermite_time(ds, volume: float) -> float:
    """t at V from a reduced run, exact to O(h^4): t cubic Hermite in V with dt/dV = -R0/R (Eq. 3)."""
    k = _bracket(ds, volume)
    v0, v1 = ds["volume"].values[[k - 1, k]]
    t0, t1 = ds["time"].values[[k - 1, k]]
    d0, d1 = -(v1 - v0) / ds["contact_radius"].values[[k - 1, k]]
    u = (volume - v0) / (v1 - v0)
    return float((2 * u**3 - 3 * u**2 + 1) * t0 + (u**3 - 2 * u**2 + u) * d0 + (-2 * u**3 + 3 * u**2) * t1
                 + (u**3 - u**2) * d1)  # fmt: skip


def _measure(model, case_name: str, model_class: str, resolution: float) -> dict:
    ds = model(CASES[case_name].scene, resolution=resolution)
    out = {}
    for check in CASES[case_name].checks[model_class]:
        if model_class == "cap" and check.quantity == "angle_at_volume":
            out[check.quantity] = (np.array([hermite_angle(ds, check.params["volume"])]), "")
        elif model_class == "cap" and check.quantity == "end_time":
            out[check.quantity] = (np.array([hermite_time(ds, END_VOLUME)]), "")
        else:
            out[check.quantity] = read_quantity(ds, check.quantity, check.params)
    return out


def _entry(value, uncertainty, source, method) -> dict:
    value = [float(v) for v in np.atleast_1d(value)]
    return {"value": value, "uncertainty": float(uncertainty), "source": source, "method": method}


def reduced_reference(case_name: str) -> dict:
    """The cap-class references of a case: closed forms where exact, else the converged reduced run."""
    fine = _measure(reduced_model, case_name, "cap", 2.0)
    coarse = _measure(reduced_model, case_name, "cap", 1.0)
    exact = closed_forms(case_name, "cap")
    notes = asymptotic_notes(case_name)
    out = {}
    for quantity, (value, problem) in fine.items():
        if value is None:
            raise RuntimeError(f"{case_name}/{quantity}: the reference run does not give it: {problem}")
        difference = float(np.max(np.abs(value - coarse[quantity][0])))
        if quantity in exact:
            exact_value, source = exact[quantity]
            entry = _entry(exact_value, 0.0, source, "exact")
            entry["converged_reduced"] = [float(v) for v in value]
        else:
            entry = _entry(
                value, difference, "converged reduced run (rtol 3.9e-13)",
                "difference to the run at rtol 1e-10",
            )  # fmt: skip
        if quantity in notes:
            entry["asymptotic"] = notes[quantity]
        out[quantity] = entry
    return out


def richardson(levels, ratio: float = 2.0, formal_order: float = 2.0) -> tuple[np.ndarray, float, str, list]:
    """(value, uncertainty, method, orders) from three refinement levels, coarsest first.

    Component by component, as `thinfilm.converge` estimates: the observed order p =
    log(|f2 - f1| / |f3 - f2|) / log(ratio) is trusted where it is finite, at least half
    the formal order and the two differences have the same sign (a monotone sequence);
    then the value is Richardson's extrapolation f3 + (f3 - f2) / (ratio^p - 1) (p capped
    at the formal order) and the uncertainty its difference to f3. Where it is not, the
    value is f3 and the uncertainty the larger of the two differences. The uncertainty
    returned is the largest component's.
    """
    f1, f2, f3 = (np.asarray(f, float) for f in levels)
    d12, d23 = f2 - f1, f3 - f2
    with np.errstate(divide="ignore", invalid="ignore"):
        orders = np.log(np.abs(d12) / np.abs(d23)) / math.log(ratio)
    orders = np.where((d12 == 0.0) & (d23 == 0.0), formal_order, orders)
    trusted = np.isfinite(orders) & (orders >= 0.5 * formal_order) & (np.sign(d12) * np.sign(d23) >= 0.0)
    used = np.where(trusted, np.minimum(orders, formal_order), formal_order)
    correction = np.where(trusted, d23 / (ratio**used - 1.0), 0.0)
    value = f3 + correction
    error = np.where(trusted, np.abs(correction), np.maximum(np.abs(d12), np.abs(d23)))
    shown = ", ".join("-" if not np.isfinite(p) else f"{p:.2f}" for p in orders)
    if np.all(trusted):
        method = f"richardson, observed order {shown}"
    elif not np.any(trusted):
        method = f"finest run: the sequence is not monotone or not converging (orders {shown}); the largest difference"
    else:
        method = f"richardson where trusted (orders {shown}), else the finest run and the largest difference"
    return value, float(np.max(error)), method, [None if not np.isfinite(p) else float(p) for p in orders]


#: the quantities `thinfilm.converge` knows, by ours: (its name, the keyword that sets the parameter)
CONVERGE_NAMES = {
    "ring_radii": "ring_radius",
    "angle_at_volume": "contact_angle",
    "cumulative_deposit": "cumulative_deposit",
}


def converge_references(converge, case_name: str, levels=FILM_LEVELS) -> dict:
    """The film references `thinfilm.converge` gives for a case: quantity -> entry (the others are left out).

    The refinement is the one of `models.thinfilm_model` (cells x 2, rtol / 4 from 100
    cells and rtol 1e-5, output every 0.005 tau_ev), over as many levels. A quantity whose
    finest value `converge` reads differently from the protocol (its ring radii count every
    stick phase, the protocol's visible rings only) is left to `film_reference`'s own
    refinement.
    """
    checks = {c.quantity: c for c in CASES[case_name].checks["film"] if c.quantity in CONVERGE_NAMES}
    if not checks:
        return {}
    options = {"rings": 1, "volumes": (0.5,), "radii": (0.5, 0.9)}
    for quantity, check in checks.items():
        if quantity == "ring_radii":
            options["rings"] = check.params["count"]
        elif quantity == "angle_at_volume":
            options["volumes"] = (check.params["volume"],)
        else:
            options["radii"] = tuple(check.params["radii"])
    result = converge(
        CASES[case_name].scene, quantities=[CONVERGE_NAMES[q] for q in checks], target=1e-12, budget=math.inf,
        refine="both", max_levels=len(levels), n_cells=int(round(100 * levels[0])), rtol=1e-5 / levels[0] ** 2,
        output_interval=0.005, **options,
    )  # fmt: skip
    cells = ", ".join(str(n) for n in result.n_cells)
    out = {}
    for quantity, check in checks.items():
        estimate = result.quantities[CONVERGE_NAMES[quantity]]
        ours, _ = read_quantity(result.dataset, quantity, check.params)
        if ours is None or ours.shape != estimate.finest.shape or not np.allclose(ours, estimate.finest, rtol=1e-12):
            continue
        orders = [None if not np.isfinite(p) else float(p) for p in estimate.order]
        how = richardson(estimate.values)[2]  # the same estimate, said in the same words
        entry = _entry(estimate.extrapolated, float(np.max(estimate.error)), f"converged thin-film run ({cells} cells)",
                       f"thinfilm.converge: {how}")  # fmt: skip
        entry["levels"] = [[float(x) for x in row] for row in estimate.values]
        entry["observed_order"] = orders
        out[quantity] = entry
    return out


def film_reference(case_name: str, levels=FILM_LEVELS) -> dict:
    """The film-class references of a case: closed forms where exact, else the refined thin film.

    `thinfilm.converge` gives the quantities it knows where the film has it; the others
    (and all of them without it) come from the same refinement run here.
    """
    converge = getattr(thinfilm, "converge", None)
    from_converge = {} if converge is None else converge_references(converge, case_name, levels)
    exact = closed_forms(case_name, "film")
    wanted = [c.quantity for c in CASES[case_name].checks["film"]]
    own = [q for q in wanted if q not in from_converge or q in exact]
    runs = [_measure(thinfilm_model, case_name, "film", r) for r in levels] if own else []
    cells = ", ".join(str(int(round(100 * r))) for r in levels)
    out = {}
    for quantity in wanted:
        if quantity in from_converge and quantity not in exact:
            out[quantity] = from_converge[quantity]
            continue
        sequence = [run[quantity][0] for run in runs]
        if any(v is None for v in sequence) or len({v.size for v in sequence}) > 1:
            continue  # a quantity the refinement does not give on every level has no film reference
        value, uncertainty, method, orders = richardson(sequence)
        if quantity in exact:
            exact_value, source = exact[quantity]
            entry = _entry(exact_value, 0.0, source, "exact")
            entry["converged_film"] = [float(v) for v in value]
            entry["converged_film_uncertainty"] = uncertainty
        else:
            entry = _entry(value, uncertainty, f"converged thin-film run ({cells} cells)", method)
            entry["levels"] = [[float(x) for x in v] for v in sequence]
            entry["observed_order"] = orders
        out[quantity] = entry
    return out


def regenerate(cases=None, classes=("cap", "film"), progress=None) -> dict:
    """The references made again, for the cases and classes asked (all by default)."""
    data = {
        "format": FORMAT,
        "generated": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "multiring_version": package_version("multiring"),
        "cases": {},
    }
    for name in CASES if cases is None else cases:
        entry = {}
        for model_class in CASES[name].classes:
            if model_class not in classes:
                continue
            if progress is not None:
                progress(name, model_class)
            entry[model_class] = reduced_reference(name) if model_class == "cap" else film_reference(name)
        data["cases"][name] = entry
    return data


def merge(old: dict, new: dict) -> dict:
    """`old` with the cases and classes of `new` replaced (the rest kept)."""
    merged = {**old, **{k: v for k, v in new.items() if k != "cases"}, "cases": dict(old.get("cases", {}))}
    for name, classes in new["cases"].items():
        merged["cases"][name] = {**merged["cases"].get(name, {}), **classes}
    return merged


def changes(old: dict, new: dict) -> list[str]:
    """Every reference of `new` that differs from `old` by more than their two uncertainties together."""
    out = []
    for name, classes in new["cases"].items():
        for model_class, quantities in classes.items():
            before = old.get("cases", {}).get(name, {}).get(model_class, {})
            for quantity, entry in quantities.items():
                if quantity not in before:
                    out.append(f"{name}/{model_class}/{quantity}: new reference {entry['value']}")
                    continue
                a, b = np.asarray(before[quantity]["value"]), np.asarray(entry["value"])
                allowed = before[quantity]["uncertainty"] + entry["uncertainty"]
                if a.shape != b.shape or float(np.max(np.abs(a - b))) > allowed:
                    moved = float(np.max(np.abs(a - b))) if a.shape == b.shape else math.inf
                    out.append(
                        f"{name}/{model_class}/{quantity}: {before[quantity]['value']} -> {entry['value']}"
                        f" (moved {moved:.3g}, more than the uncertainties {allowed:.3g})"
                    )
    return out


def tolerance_problems(data: dict) -> list[str]:
    """References whose uncertainty is more than half the case's tolerance (a correct model could fail)."""
    out = []
    for name, classes in data["cases"].items():
        for model_class, quantities in classes.items():
            for quantity, entry in quantities.items():
                tolerance = CASES[name].check(model_class, quantity).tolerance(entry["value"])
                if entry["uncertainty"] > 0.5 * tolerance:
                    out.append(
                        f"{name}/{model_class}/{quantity}: uncertainty {entry['uncertainty']:.3g} is more than"
                        f" half the tolerance {tolerance:.3g}"
                    )
    return out
