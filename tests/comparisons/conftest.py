"""Fixtures of the comparison tests: the quick report, built once for every test that reads it."""

import pytest


@pytest.fixture(scope="session")
def quick_report(tmp_path_factory):
    """The report in quick mode (`comparisons.report.build_report`), built once per test session."""
    from comparisons.report import build_report

    return build_report(tmp_path_factory.mktemp("report"), quick=True, progress=False)
