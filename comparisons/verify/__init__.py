"""A verification suite any model of a drying drop can run: benchmark cases, references, verdicts.

>>> from comparisons import verify
>>> result = verify.verify("reduced", ["fig2", "pinned"])     # or "package.module:function"
>>> print(verify.table(result["rows"]))

- `protocol`: what a model is (``scene -> xarray.Dataset`` in the project's result
  schema) and what each checked quantity reads;
- `cases`: the named benchmark cases (`CASES`), their quantities and tolerances per model
  class;
- `references`: the reference values with their uncertainties and sources (the data file
  ``references.json``) and `regenerate`;
- `runner`: a model run on the cases in a worker process with a time limit, scored
  (`verify`, `score`, `assert_case`);
- `report`: the table, the JSON and the HTML page (work-precision, observed order);
- `models`: the project's models under the protocol; `examples`: an independent scipy
  model and a deliberately wrong one.
"""

from .cases import CASES, Case, Check, case
from .models import NAMED_MODELS, reduced_model, thinfilm_model
from .protocol import MODEL_CLASSES, QUANTITIES, schema_problems
from .references import load_references, regenerate
from .report import html_page, json_report, observed_orders, table
from .runner import FAIL, PASS, Row, Runner, assert_case, score, verify

__all__ = [
    "CASES",
    "FAIL",
    "MODEL_CLASSES",
    "NAMED_MODELS",
    "PASS",
    "QUANTITIES",
    "Case",
    "Check",
    "Row",
    "Runner",
    "assert_case",
    "case",
    "html_page",
    "json_report",
    "load_references",
    "observed_orders",
    "reduced_model",
    "regenerate",
    "schema_problems",
    "score",
    "table",
    "thinfilm_model",
    "verify",
]
