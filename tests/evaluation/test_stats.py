import numpy as np
import pytest

from safeland.evaluation.stats import (
    difference_interval,
    mcnemar_exact_p,
    paired_difference_interval,
    wilson_interval,
)

# Newcombe (1998), "Two-sided confidence intervals for the single proportion", Stat. Med. 17,
# Table II, method 3 (Wilson score, no continuity correction), and the closed forms
# 0/n -> [0, z^2 / (n + z^2)], n/n -> [n / (n + z^2), 1].
REFERENCE = [
    ((81, 263), (0.2553, 0.3662)),
    ((15, 148), (0.0624, 0.1605)),
    ((0, 20), (0.0000, 0.1611)),
    ((1, 29), (0.0061, 0.1718)),
    ((29, 29), (0.8830, 1.0000)),
    ((0, 10), (0.0000, 0.2775)),
    ((5, 10), (0.2366, 0.7634)),
    ((50, 50), (0.9287, 1.0000)),
]


@pytest.mark.parametrize(("counts", "interval"), REFERENCE)
def test_against_published_values(counts, interval):
    lo, hi = wilson_interval(*counts)
    assert lo == pytest.approx(interval[0], abs=5e-5)
    assert hi == pytest.approx(interval[1], abs=5e-5)


def test_closed_forms_and_symmetry():
    z2 = 1.959963984540054**2
    assert wilson_interval(0, 10)[1] == pytest.approx(z2 / (10 + z2), rel=1e-12)
    assert wilson_interval(50, 50)[0] == pytest.approx(50 / (50 + z2), rel=1e-12)
    lo, hi = wilson_interval(13, 50)
    lo2, hi2 = wilson_interval(37, 50)
    assert lo == pytest.approx(1 - hi2) and hi == pytest.approx(1 - lo2)
    assert wilson_interval(5, 10, 0.99)[0] < wilson_interval(5, 10)[0]


@pytest.mark.parametrize(
    ("k", "n", "msg"),
    [
        (1, 0, "n must"),
        (11, 10, "successes must"),
        (-1, 10, "successes must"),
        (1.5, 10, "successes"),
    ],
)
def test_rejects_bad_counts(k, n, msg):
    with pytest.raises(ValueError, match=msg):
        wilson_interval(k, n)


def test_paired_interval_against_a_published_table():
    # Fagerland, Lydersen & Laake, "Statistical Analysis of Contingency Tables" (2017),
    # chapter 8: complete response before and after consolidation therapy (Cavo et al.
    # 2012), 59 / 6 / 16 / 80: Newcombe's square-and-add interval -0.0621 (-0.1186 to
    # -0.0046); the exact conditional McNemar test P = 0.052.
    d, lo, hi = paired_difference_interval(59, 6, 16, 80)
    assert d == pytest.approx(-10 / 161)
    assert lo == pytest.approx(-0.1186, abs=5e-5) and hi == pytest.approx(-0.0046, abs=5e-5)
    assert mcnemar_exact_p(6, 16) == pytest.approx(0.0525, abs=5e-5)


def test_paired_interval_is_the_unpaired_one_without_correlation_and_narrower_with_it():
    # both x neither - first x second = 0: phi = 0, Newcombe's unpaired square and add.
    k1, k2, n = 5 + 5, 5 + 5, 20
    paired = paired_difference_interval(5, 5, 5, 5)
    assert paired == pytest.approx(difference_interval(k1, n, k2, n))
    agreeing = paired_difference_interval(40, 3, 1, 6)  # most episodes agree
    unpaired = difference_interval(43, 50, 41, 50)
    assert agreeing[0] == pytest.approx(unpaired[0])
    assert agreeing[2] - agreeing[1] < 0.8 * (unpaired[2] - unpaired[1])
    # swapping the two agents mirrors the interval
    d, lo, hi = paired_difference_interval(40, 1, 3, 6)
    assert (d, lo, hi) == pytest.approx((-agreeing[0], -agreeing[2], -agreeing[1]))


def test_paired_interval_covers_the_true_difference_about_95_percent_of_the_time():
    rng = np.random.default_rng(0)
    cells = (0.75, 0.08, 0.05, 0.12)  # both, only first, only second, neither
    truth = cells[1] - cells[2]
    covered = 0
    for counts in rng.multinomial(300, cells, size=2000):
        _, lo, hi = paired_difference_interval(*(int(c) for c in counts))
        covered += lo <= truth <= hi
    assert 0.935 <= covered / 2000 <= 0.97


def test_mcnemar_exact_p_edges_and_bad_counts():
    assert mcnemar_exact_p(0, 0) == 1.0
    assert mcnemar_exact_p(5, 5) == 1.0
    assert mcnemar_exact_p(0, 6) == pytest.approx(2 / 64)
    assert mcnemar_exact_p(3, 11) == mcnemar_exact_p(11, 3)
    with pytest.raises(ValueError, match="discordant counts"):
        mcnemar_exact_p(-1, 2)
    with pytest.raises(ValueError, match="counts must be integers"):
        paired_difference_interval(1, 2, 3, 1.5)
    with pytest.raises(ValueError, match="no episode"):
        paired_difference_interval(0, 0, 0, 0)


def test_rate_text_gives_the_count_rate_and_wilson_interval_in_percent():
    from safeland.evaluation.stats import rate_text

    lo, hi = wilson_interval(273, 300)
    assert (round(lo, 2), round(hi, 2)) == (0.87, 0.94)
    assert rate_text(273, 300) == "273/300 = 91% [87%, 94%]"
    assert rate_text(0, 5) == "0/5 = 0% [0%, 43%]"
