import math

import pytest

from totter.fitness import (
    FITNESS,
    WORST_FITNESS,
    distance_fitness,
    finish_time_fitness,
    get_fitness,
    paper_fitness,
)


def test_paper_fitness_below_ten_is_distance():
    assert paper_fitness(5.0, 30.0) == 5.0
    assert paper_fitness(9.99, 1.0) == 9.99
    assert paper_fitness(-1.3, 45.0) == -1.3
    assert paper_fitness(0.0, 0.0) == 0.0


def test_paper_fitness_at_and_above_ten_adds_metres_per_minute():
    assert paper_fitness(10.0, 30.0) == pytest.approx(10.0 + 10.0 / 0.5)
    assert paper_fitness(30.0, 45.0) == pytest.approx(30.0 + 30.0 / 0.75)
    assert paper_fitness(100.0, 60.0) == pytest.approx(200.0)
    # the jump at the threshold
    assert paper_fitness(10.0, 45.0) - paper_fitness(9.99, 45.0) > 13


def test_distance_fitness():
    assert distance_fitness(12.3, 20.0) == 12.3
    assert distance_fitness(-2.0, 3.0) == -2.0


def test_finish_time_fitness():
    assert finish_time_fitness(50.0, 45.0) == 50.0
    fast = finish_time_fitness(100.2, 50.0, finished=True)
    slow = finish_time_fitness(100.2, 90.0, finished=True)
    assert fast > slow > 100.0
    assert fast == pytest.approx(100 + 6000 / 50)
    assert finish_time_fitness(100.5, 60.0) == pytest.approx(200.0)  # inferred finish
    assert finish_time_fitness(100.5, 60.0, finished=False) == 100.0


def test_registry_and_lookup():
    assert list(FITNESS) == ["paper", "distance", "finish-time"]
    assert get_fitness("paper") is paper_fitness
    with pytest.raises(ValueError, match=r"unknown fitness 'speed'.*paper"):
        get_fitness("speed")


@pytest.mark.parametrize("fn", list(FITNESS.values()))
def test_bad_inputs(fn):
    with pytest.raises(ValueError):
        fn(math.nan, 10.0)
    with pytest.raises(ValueError):
        fn(5.0, -1.0)
    with pytest.raises(ValueError):
        fn(5.0, math.inf)


def test_zero_minutes_beyond_ten_metres_is_an_error():
    with pytest.raises(ValueError):
        paper_fitness(12.0, 0.0)


def test_worst_fitness_is_below_any_real_outcome():
    assert paper_fitness(-3.4, 45.0) > WORST_FITNESS
