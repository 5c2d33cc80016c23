"""Stored-campaign regression: identify + verify must reproduce tests/data/<case>/expected.yaml."""

from __future__ import annotations

import pytest
import yaml
from regression import CASES, available, compare, expected_path, figures


@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_accuracy_and_identifiable_set_unchanged(case):
    if not available(case):
        pytest.skip(f"{case.name}: its data is absent (../shared/datasets for the real-data case)")
    expected = yaml.safe_load(expected_path(case).read_text(encoding="utf-8"))
    problems = compare(expected, figures(case))
    assert not problems, (f"{case.name} changed beyond tolerance: " + "; ".join(problems)
                          + f". If intended, update with: {expected['command']}")


def test_compare_flags_a_worse_figure_and_a_lost_parameter():
    expected = {"figures": {"mean_error_vs_truth": 2.0e-5, "identifiable": ["a", "b"], "free_parameters": 45}}
    assert compare(expected, {"mean_error_vs_truth": 2.01e-5, "identifiable": ["a", "b"], "free_parameters": 45}) == []
    problems = compare(expected, {"mean_error_vs_truth": 2.5e-5, "identifiable": ["a"], "free_parameters": 44})
    assert len(problems) == 3 and "lost ['b']" in problems[1]
