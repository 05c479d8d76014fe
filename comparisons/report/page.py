"""The report's page around its sections: the conclusions, the contents and the provenance."""

from __future__ import annotations

import os
import platform
from importlib import metadata

from reduced import Scene

from . import html

STYLE = """body{font-family:sans-serif;max-width:1150px;margin:2em auto;padding:0 1em;color:#222}
table{border-collapse:collapse;margin:1em 0;font-size:0.85em}td,th{border:1px solid #bbb;padding:3px 7px}
.scroll{overflow-x:auto;max-width:100%}
figure{margin:1.5em 0}img{max-width:100%;height:auto}figcaption{font-size:0.9em;color:#444}code{background:#f2f2f2}
.summary{background:#f4f8fb;border-left:4px solid #4a90c2;padding:0.5em 1.2em}.summary li{margin:0.4em 0}
.conclusion{border-left:4px solid #6a9f58;padding-left:0.8em}.note{background:#fbf6ee;padding:0.5em 0.8em}
nav ul{columns:2;list-style:none;padding-left:0}nav li{margin:0.2em 0}"""
PROVENANCE = ("provenance", "Provenance: how this report was made")


def versions() -> dict:
    """Python's and every package's version the report was made with."""
    names = ("multiring", "numpy", "scipy", "xarray", "py-pde", "numba", "matplotlib", "h5netcdf")
    out = {"python": platform.python_version()}
    for name in names:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


def head(findings: list[str], quick: bool) -> str:
    """The title, the base scene and the conclusions the page opens with."""
    return (
        f"<h1>multiring validation report{' (quick mode)' if quick else ''}</h1>"
        f"<p>Wu, Man &amp; Doi's reduced model of a drying drop against a thin-film (lubrication) solution of the "
        f"same scene. Base scene: {html.escape(str(Scene()))}; C = 10 is an assumed value (the paper gives none). "
        "Units: lengths R0, volumes V0, times tau_ev.</p>"
        '<section class="summary"><h2 id="summary">Conclusions</h2><ul>'
        + "".join(f"<li>{html.escape(f)}</li>" for f in findings)
        + "</ul></section>"
    )


def contents(toc: list[tuple[str, str]]) -> str:
    """The table of contents: a link to each (anchor, title)."""
    return (
        '<nav><h2 id="contents">Contents</h2><ul>'
        + "".join(f'<li><a href="#{a}">{html.escape(t)}</a></li>' for a, t in toc)
        + "</ul></nav>"
    )


def provenance(seconds: float, quick: bool, cpu_seconds: float) -> str:
    """How long the report took (wall and CPU time), on what, and the versions of every package."""
    return (
        f'<h2 id="{PROVENANCE[0]}">{PROVENANCE[1]}</h2>'
        f"<p>Built in {seconds:.0f} s ({cpu_seconds:.0f} s of CPU){' in quick mode (coarse grids)' if quick else ''}"
        f" on {platform.platform()} with {os.cpu_count()} cores"
        "; every number above is computed in this run and also written to "
        "<code>numbers.json</code>, and each figure's data beside it as <code>&lt;section&gt;.nc</code>.</p>"
        + html.table(["package", "version"], sorted(versions().items()))
    )


def page(
    findings: list[str], toc: list[tuple[str, str]], bodies: list[str], seconds: float, quick: bool, cpu_seconds: float
) -> str:
    """The whole page: conclusions, contents, the sections' bodies, provenance."""
    return (
        f"<!doctype html><html lang='en'><head><meta charset='utf-8'>"
        f"<meta name='viewport' content='width=device-width, initial-scale=1'><title>multiring report</title>"
        f"<style>{STYLE}</style></head><body>{head(findings, quick)}{contents([*toc, PROVENANCE])}"
        f"{''.join(bodies)}{provenance(seconds, quick, cpu_seconds)}</body></html>"
    )
