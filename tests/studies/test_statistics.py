"""The comparison's statistics: intervals that cover, paired tests, Holm, ties."""

import math

import numpy as np
import pytest

from drake_qmpc.studies.statistics import holm, mean_ci, paired, verdict


def test_the_interval_is_students_t_and_covers_the_mean_about_95_percent_of_the_time():
    ci = mean_ci([1.0, 2.0, 3.0])
    assert ci["mean"] == 2.0 and ci["lo"] == pytest.approx(2.0 - 4.302653 / math.sqrt(3))
    rng = np.random.default_rng(0)
    covered = sum(c["lo"] <= 5.0 <= c["hi"] for c in
                  (mean_ci(rng.normal(5.0, 2.0, 20)) for _ in range(2000)))
    assert 0.93 < covered / 2000 < 0.97
    assert mean_ci([])["n"] == 0 and math.isnan(mean_ci([1.0])["lo"])
    assert mean_ci([1.0, float("nan"), 3.0])["n"] == 2


def test_a_paired_difference_inside_the_noise_is_a_tie_and_a_consistent_one_is_not():
    rng = np.random.default_rng(1)
    base = rng.normal(1.0, 0.5, 20)  # the seed's effect, shared by both variants
    better = paired(base - 0.1 + rng.normal(0, 0.01, 20), base)
    assert better["diff_hi"] < 0 and better["p_t"] < 1e-6
    assert verdict(better, significant=True) == "better"
    assert verdict(better, significant=False) == "tie"
    noise = paired(base + rng.normal(0, 0.2, 20), base)
    assert verdict(noise, significant=noise["p_t"] < 0.05) == "tie"
    worse = paired(base + 0.1, base)
    assert verdict(worse, True) == "worse" and worse["relative"] == pytest.approx(0.1 / base.mean())
    # Pairs with a missing value are dropped.
    assert paired([1.0, None, 2.0], [1.5, 2.0, float("nan")])["n"] == 1


def test_holm_controls_the_family_and_ignores_nan():
    assert holm([0.01, 0.04, 0.03]) == [True, False, False]
    assert holm([0.001, 0.01, 0.02]) == [True, True, True]
    assert holm([float("nan"), 0.001]) == [False, True]
