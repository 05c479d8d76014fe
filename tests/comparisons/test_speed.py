"""Speed against the solve_ivp baseline, measured side by side in this process."""

import pytest

from comparisons.benchmarks import benchmark_reduced


@pytest.mark.slow
def test_reduced_is_30_times_faster_than_lsoda_at_equal_accuracy():
    result = benchmark_reduced(repeats=100, baseline_repeats=3)
    assert result["reduced_error"] <= 1e-6
    assert result["baseline_error"] <= 1e-6
    assert result["speedup_full_run"] >= 30
    # the 1 ms budget, with room for a loaded CI machine
    assert result["reduced_full_run_s"] < 3e-3
