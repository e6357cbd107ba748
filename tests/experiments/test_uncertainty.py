"""Uncertainty sets: the members they give and the errors they raise."""

import itertools

import numpy as np
import pytest

from slipmj.core.plant import Plant
from slipmj.experiments.uncertainty import MAX_MEMBERS, UncertaintyError, parse


def test_full_product_first_key_slowest_around_the_nominal_plant():
    nominal = Plant(v0=2.0, tau=0.0)
    s = parse({"plant.mu": {"min": 0.5, "max": 0.9, "num": 3}, "plant.mass": [0.8, 1.2]}, nominal)
    expected = list(itertools.product([0.5, 0.7, 0.9], [0.8, 1.2]))
    got = [(m.plant.mu, m.plant.mass) for m in s.members]
    # pytest 9's approx takes no nested sequences: compare member by member
    assert len(got) == len(expected)
    assert all(g == pytest.approx(e, abs=1e-15) for g, e in zip(got, expected)), got
    assert all(m.plant.v0 == 2.0 for m in s.members)  # the other fields are the nominal's
    assert s.keys == ("mu", "mass")
    assert s.members[1].label == "mu = 0.5, mass = 1.2 kg"
    assert len(s.corners()) == 4  # (0.5 | 0.9) x (0.8 | 1.2)


def test_sample_draws_seeded_points_inside_the_ranges():
    raw = {"plant.mu": {"min": 0.5, "max": 0.9}, "plant.v0": [1.0, 3.0], "sample": 200, "seed": 7}
    a, b = parse(raw), parse(raw)
    mu = np.array([m.plant.mu for m in a.members])
    v0 = np.array([m.plant.v0 for m in a.members])
    assert len(a) == 200
    assert [m.values for m in a.members] == [m.values for m in b.members]  # same seed
    assert mu.min() >= 0.5 and mu.max() <= 0.9 and mu.std() > 0.09  # uniform: std 0.115
    assert set(v0) == {1.0, 3.0}
    other = parse({**raw, "seed": 8})
    assert [m.values for m in other.members] != [m.values for m in a.members]


@pytest.mark.parametrize(
    "raw, lines",
    [
        ({"plant.mux": [1.0]}, ["uncertainty.plant.mux: unknown key (expected one of: plant.mu, "]),
        (
            {"plant.mu": {"min": 0.5, "max": 0.3, "num": 3}},
            ["uncertainty.plant.mu.max: expected a number >= min = 0.5, got 0.3"],
        ),
        (
            {"plant.mu": {"min": 0.5, "max": 0.9, "nm": 3}},
            ["uncertainty.plant.mu.nm: unknown key (expected one of: min, max, num)"],
        ),
        (
            {"plant.mu": {"min": 0.5, "max": 0.9}},
            ["uncertainty.plant.mu.num: missing (needed for the full product; or give sample)"],
        ),
        (
            {"plant.mu": "low"},
            ["uncertainty.plant.mu: expected a list of numbers or {min, max, num}"],
        ),
        ({"plant.mu": [0.5, "x"]}, ["uncertainty.plant.mu[1]: expected a number, got 'x'"]),
        ({"plant.mu": [0.5], "sample": 0}, ["uncertainty.sample: expected an integer >= 1, got 0"]),
        (
            {"plant.mass": [-1.0, 1.0], "plant.v0": {"min": -2.0, "max": 1.0, "num": 2}},
            [
                "uncertainty.plant.mass[0]: expected a value > 0 kg, got -1.0",
                "uncertainty.plant.v0.min: expected a value >= 0 m/s, got -2.0",
            ],
        ),
        (
            {"plant.mu": [0.5, 1.2, 1.3]},
            [
                "uncertainty: member 1 (plant.mu = 1.2): plant.mu_static: expected a value >= mu",
                "uncertainty: member 2 (plant.mu = 1.3): plant.mu_static: expected a value >= mu",
            ],
        ),
        ({"sample": 3}, ["uncertainty: expected at least one of plant.mu"]),
        (
            {
                "plant.mu": {"min": 0.1, "max": 0.9, "num": 101},
                "plant.mass": {"min": 0.5, "max": 2.0, "num": 101},
            },
            [f"uncertainty: the full product has 10,201 members, expected at most {MAX_MEMBERS:,}"],
        ),
    ],
)
def test_each_bad_entry_gets_its_own_line(raw, lines):
    with pytest.raises(UncertaintyError) as err:
        parse(raw)
    got = str(err.value).splitlines()
    assert len(got) == len(lines), got
    for line, want in zip(got, lines):
        assert line.startswith(want), (line, want)
