"""Fixtures of the comparison tests: the quick report, built once for every test that reads it."""

import warnings

import pytest

from reduced.theory import CreepWarning


@pytest.fixture(scope="session")
def quick_report(tmp_path_factory):
    """The report in quick mode (`comparisons.report.build_report`), built once per test session.

    It takes about 1.5 minutes on two cores, so every test that asks for it is marked slow.
    """
    from comparisons.report import build_report

    with warnings.catch_warnings():  # the report's k_ev series creeps at alpha = 100 on purpose
        warnings.simplefilter("ignore", CreepWarning)
        return build_report(tmp_path_factory.mktemp("report"), quick=True, progress=False)


#: the fixtures that take minutes: a test that asks for one runs only with --runslow
SLOW_FIXTURES = ("quick_report", "paper_run")


def pytest_collection_modifyitems(config, items):
    """Refuse a test that asks for a slow fixture without the slow marker (the quick tier stays quick).

    The tests of one slow fixture share a group, which pytest-xdist (``--dist loadgroup``) runs
    in one worker: the fixture is built once, not once per worker.
    """
    for item in items:
        for name in set(SLOW_FIXTURES) & set(getattr(item, "fixturenames", ())):
            item.add_marker(pytest.mark.xdist_group(name=name))
    unmarked = [
        item.nodeid
        for item in items
        if set(SLOW_FIXTURES) & set(getattr(item, "fixturenames", ())) and "slow" not in item.keywords
    ]
    if unmarked:
        raise pytest.UsageError(f"mark these @pytest.mark.slow, they use {' or '.join(SLOW_FIXTURES)}: {unmarked}")
