"""What a verification shows: a table, a JSON record and an HTML page (work-precision, observed order)."""

from __future__ import annotations

import base64
import dataclasses
import html
import io
import json
import math

import numpy as np

from reduced.plotting import pyplot

from .runner import FAIL, PASS

COLUMNS = ("case", "quantity", "value", "reference +- uncertainty", "error", "tolerance", "verdict", "digits", "cpu s")


def _short(values) -> str:
    """A value for the table: a number, or the first two of a list and how many there are."""
    if values is None:
        return "-"
    if len(values) == 1:
        return f"{values[0]:.8g}"
    more = ", ..." if len(values) > 2 else ""
    return f"[{values[0]:.6g}, {values[1]:.6g}{more}] ({len(values)})"


def _cells(row) -> list[str]:
    reference = "-" if row.reference is None else f"{_short(row.reference)} +- {row.uncertainty:.2g}"
    verdict = row.verdict if not row.reason or row.verdict == PASS else f"{row.verdict}: {row.reason}"
    number = lambda x, f: "-" if not math.isfinite(x) else format(x, f)  # noqa: E731
    case = row.case if row.resolution is None else f"{row.case} @{row.resolution:g}"
    return [case, row.quantity, _short(row.value), reference, number(row.error, ".2g"), number(row.tolerance, ".2g"),
            verdict, number(row.digits, ".1f"), number(row.cpu_time, ".2g")]  # fmt: skip


def table(rows) -> str:
    """The verdict as a plain-text table, one line per case and quantity."""
    lines = [list(COLUMNS)] + [_cells(row) for row in rows]
    widths = [max(len(line[k]) for line in lines) for k in range(len(COLUMNS) - 3)]
    out = []
    for line in lines:
        head = "  ".join(cell.ljust(width) for cell, width in zip(line, widths))
        out.append(f"{head}  {line[-2]:>6}  {line[-1]:>6}  {line[-3]}")
    return "\n".join(out)


def summary(result: dict) -> str:
    """One line: how many quantities passed, failed, were not provided."""
    rows = result["rows"]
    counts = {v: sum(r.verdict == v for r in rows) for v in {r.verdict for r in rows}}
    parts = ", ".join(f"{n} {v}" for v, n in sorted(counts.items()))
    return f"{result['model']} ({result['model_class']} class): {parts or 'no case ran'}"


def json_report(result: dict) -> str:
    """The verdict as JSON: the model, its class and every row (NaN as null)."""

    def clean(value):
        if isinstance(value, float) and not math.isfinite(value):
            return None
        return value

    rows = [{k: clean(v) for k, v in dataclasses.asdict(row).items()} for row in result["rows"]]
    return json.dumps({"model": result["model"], "model_class": result["model_class"],
                       "problem": result.get("problem", ""), "observed_orders": observed_orders(result["rows"]),
                       "rows": rows}, indent=1)  # fmt: skip


def observed_orders(rows) -> list[dict]:
    """Per case and quantity run at several resolutions: the observed order of convergence.

    The slope of log(error) against log(resolution), fitted over the resolutions whose
    error is above the reference's uncertainty (below it the error is the reference's).
    """
    groups = {}
    for row in rows:
        if row.resolution is not None and math.isfinite(row.error):
            groups.setdefault((row.case, row.quantity), []).append(row)
    out = []
    for (case, quantity), group in groups.items():
        usable = [r for r in group if r.error > max(r.uncertainty, 1e-300)]
        if len(usable) < 2:
            continue
        order = -np.polyfit(np.log([r.resolution for r in usable]), np.log([r.error for r in usable]), 1)[0]
        note = "" if order >= 0.5 else "the error does not fall with resolution: a floor other than the numerics"
        out.append({"case": case, "quantity": quantity, "order": float(order), "levels": len(usable), "note": note})
    return out


def work_precision_figure(rows):
    """Work-precision per case: significant correct digits against CPU time, one line per quantity."""
    plt = pyplot()
    cases = list(dict.fromkeys(row.case for row in rows))
    columns = min(3, max(len(cases), 1))
    lines = math.ceil(len(cases) / columns) if cases else 1
    fig, axes = plt.subplots(lines, columns, figsize=(4.2 * columns, 3.2 * lines), squeeze=False,
                             constrained_layout=True)  # fmt: skip
    for ax, case in zip(axes.flat, cases):
        group = [r for r in rows if r.case == case and math.isfinite(r.digits) and math.isfinite(r.cpu_time)]
        for k, quantity in enumerate(dict.fromkeys(r.quantity for r in group)):
            # joined in the order of resolution (CPU time of fast runs is noisy, not monotone)
            points = sorted((r.resolution or 1.0, r.cpu_time, r.digits) for r in group if r.quantity == quantity)
            ax.plot([p[1] for p in points], [p[2] for p in points], "o-", ms=4, color=f"C{k}", label=quantity)
        resolutions = sorted({(r.resolution, r.cpu_time) for r in group if r.resolution is not None})
        for resolution, cpu in resolutions:
            ax.annotate(f"{resolution:g}", (cpu, 0.97), xycoords=("data", "axes fraction"), fontsize=7, color="0.4",
                        ha="center", va="top")  # fmt: skip
        ax.set(title=case, xlabel="CPU time (s)", ylabel="significant correct digits")
        if group:
            ax.set_xscale("log")
            ax.legend(fontsize=7)
    for ax in list(axes.flat)[len(cases) :]:
        ax.set_visible(False)
    return fig


def html_page(result: dict) -> str:
    """An HTML page: the summary, the work-precision figure, the observed orders and the table."""
    fig = work_precision_figure(result["rows"])
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=90)
    pyplot().close(fig)
    image = base64.b64encode(buffer.getvalue()).decode("ascii")
    head = "".join(f"<th>{html.escape(c)}</th>" for c in COLUMNS)
    body = ""
    for row in result["rows"]:
        style = ' style="background:#fdd"' if row.verdict == FAIL else ""
        body += f"<tr{style}>" + "".join(f"<td>{html.escape(c)}</td>" for c in _cells(row)) + "</tr>\n"
    orders = observed_orders(result["rows"])
    order_rows = "".join(
        f"<tr><td>{html.escape(o['case'])}</td><td>{html.escape(o['quantity'])}</td><td>{o['order']:.2f}</td>"
        f"<td>{o['levels']}</td><td>{html.escape(o['note'])}</td></tr>"
        for o in orders
    )
    order_table = (
        "<h2>Observed order of convergence</h2><p>The slope of log(error) against log(resolution), over the"
        " resolutions whose error is above the reference's uncertainty; the grey numbers in the figure are the"
        f" resolutions.</p><table><tr><th>case</th><th>quantity</th><th>order</th><th>levels</th><th>note</th></tr>"
        f"{order_rows}</table>"
        if orders
        else "<p>Run with <code>--resolutions</code> for the observed order of convergence.</p>"
    )
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>multiring verify: {html.escape(result["model"])}</title>
<style>body{{font-family:sans-serif;margin:2em}} table{{border-collapse:collapse;font-size:90%}}
td,th{{border:1px solid #ccc;padding:2px 6px;text-align:left}}</style></head><body>
<h1>Verification of {html.escape(result["model"])}</h1>
<p>{html.escape(summary(result))}. Lengths in R0, volumes in V0, times in tau_ev. A case passes a quantity when
|value - reference| &lt;= tolerance; significant correct digits are -log10 of the largest relative error.</p>
<h2>Work-precision per case</h2><img alt="significant correct digits against CPU time per case"
src="data:image/png;base64,{image}">
{order_table}
<h2>Every check</h2><table><tr>{head}</tr>
{body}</table></body></html>
"""
