import pytest

from safeland.evaluation.stats import wilson_interval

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
