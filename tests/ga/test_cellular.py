import numpy as np
import pytest

from totter.ga import CellularGA, GAConfig, GAConfigError, grid_neighbours


def test_von_neumann_5x5_with_wrap_around():
    nb = grid_neighbours(5, 5)
    assert nb[12] == [7, 17, 11, 13]  # centre: N, S, W, E
    assert nb[0] == [20, 5, 4, 1]  # top-left corner wraps up and left
    assert nb[24] == [19, 4, 23, 20]  # bottom-right wraps down and right
    assert nb[4] == [24, 9, 3, 0]
    assert nb[20] == [15, 0, 24, 21]
    # symmetric: j is my neighbour iff I am j's
    for i, ns in enumerate(nb):
        assert len(ns) == 4
        for j in ns:
            assert i in nb[j]


def test_moore_5x5_with_wrap_around():
    nb = grid_neighbours(5, 5, "moore")
    assert nb[0] == [24, 20, 21, 4, 1, 9, 5, 6]
    assert sorted(nb[12]) == [6, 7, 8, 11, 13, 16, 17, 18]
    assert all(len(ns) == 8 for ns in nb)


def test_small_and_thin_grids_dedupe_and_exclude_self():
    assert grid_neighbours(2, 2)[0] == [2, 1]
    assert grid_neighbours(1, 4)[0] == [3, 1]
    assert grid_neighbours(1, 2) == [[1], [0]]
    assert grid_neighbours(3, 3, "moore")[4] == [0, 1, 2, 3, 5, 6, 7, 8]
    with pytest.raises(ValueError, match="neighbourhood"):
        grid_neighbours(3, 3, "hex")


@pytest.mark.parametrize(
    "population, shape, match",
    [
        (24, None, "cannot form a square grid"),
        (26, None, "cannot form a square grid"),
        (24, (4, 5), "holds 20 cells"),
        (24, (0, 24), "positive"),
        (24, (4, 6.0), "positive"),
    ],
)
def test_population_that_cannot_form_the_grid(population, shape, match):
    with pytest.raises(GAConfigError, match=match):
        GAConfig(algorithm="cellular", population=population, grid_shape=shape)


def test_rectangular_grid_accepted():
    ga = CellularGA(
        GAConfig(algorithm="cellular", population=24, grid_shape=(4, 6)),
        np.random.default_rng(0),
        budget=100,
    )
    assert (ga.rows, ga.cols) == (4, 6)
    assert ga.neighbours[0] == [18, 6, 5, 1]


def _started(rng=0, **kw):
    cfg = GAConfig(algorithm="cellular", population=25, **kw)
    ga = CellularGA(cfg, np.random.default_rng(rng), budget=500)
    genomes = ga.ask()
    ga.tell(genomes, [float(i) for i in range(25)])  # cell i has fitness i
    return ga


def test_fittest_mate_is_the_best_neighbour():
    ga = _started()
    for cell in range(25):
        assert ga.choose_mate(cell) == max(ga.neighbours[cell], key=lambda j: ga.fitness[j])
    assert ga.choose_mate(0) == 20  # neighbours 20, 5, 4, 1
    assert ga.choose_mate(24) == 23  # neighbours 19, 4, 23, 20


def test_random_and_tournament_mates_are_neighbours():
    for rule in ("random", "tournament"):
        ga = _started(mate_choice=rule)
        seen = set()
        for _ in range(400):
            m = ga.choose_mate(12)
            assert m in ga.neighbours[12]
            seen.add(m)
        assert seen == set(ga.neighbours[12]) or rule == "tournament"


def test_synchronous_generation_and_replacement_rules():
    ga = _started()
    children = ga.ask()
    assert len(children) == 25
    cells = [c for c, _ in ga._pending_cells]
    assert cells == list(range(25))
    ga.tell(children, [-5.0] * 25)  # "always": every cell replaced, even by worse children
    assert ga.population == children and np.all(ga.fitness == -5.0)
    assert ga.generation == 1

    ga = _started(cell_replacement="better-than-both")
    before = list(ga.population)
    children = ga.ask()
    pend = list(ga._pending_cells)
    old = ga.fitness.copy()
    fit = [float(old[c]) + 0.5 for c, _ in pend]  # better than the cell, maybe not the mate
    ga.tell(children, fit)
    for (c, m), child, f in zip(pend, children, fit, strict=True):
        if f > max(old[c], old[m]):
            assert ga.population[c] is child
        else:
            assert ga.population[c] is before[c]

    ga = _started(cell_replacement="better-than-current")
    children = ga.ask()
    ga.tell(children, [float(i) + (1 if i % 2 else -1) for i in range(25)])
    for i in range(25):
        assert (ga.population[i] is children[i]) == bool(i % 2)


def test_asynchronous_sweeps_row_by_row_in_place():
    ga = _started(cell_update="asynchronous")
    order = []
    for step in range(30):
        assert ga.next_cell == step % 25
        batch = ga.ask()
        assert len(batch) == 1
        order.append(ga._pending_cells[0][0])
        ga.tell(batch, [100.0 + step])
    assert order == list(range(25)) + list(range(5))
    assert ga.generation == 1
    # in place: cell 0 was replaced at step 0 and again at step 25
    assert ga.fitness[0] == 125.0


def test_partial_final_generation_updates_the_first_cells():
    cfg = GAConfig(algorithm="cellular", population=9)
    ga = CellularGA(cfg, np.random.default_rng(0), budget=9 + 9 + 4)
    ga.tell(ga.ask(), [0.0] * 9)
    ga.tell(ga.ask(), [1.0] * 9)
    last = ga.ask()
    assert len(last) == 4 and [c for c, _ in ga._pending_cells] == [0, 1, 2, 3]
    ga.tell(last, [2.0] * 4)
    assert ga.fitness.tolist() == [2.0] * 4 + [1.0] * 5
    assert ga.done and ga.ask() == []
