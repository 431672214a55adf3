from math import comb

import numpy as np
import pytest

from totter.ga.operators import (
    CROSSOVERS,
    MUTATIONS,
    REPLACEMENTS,
    SELECTIONS,
    CrossoverScheme,
    CutAndSplice,
    Deletion,
    DurationCreep,
    DynamicReplacement,
    Insertion,
    MutationScheme,
    RandomSelection,
    RouletteSelection,
    Swap,
    TournamentSelection,
    TwoPoint,
    UniformReplacement,
    WorstK,
    paper_tournament_size,
)
from totter.gaits import get_representation


def within(count, n, p, sigmas=5.0):
    return abs(count / n - p) <= sigmas * np.sqrt(p * (1 - p) / n) + 1e-12


def test_registries():
    # the paper's operators (registries may hold more, e.g. real-valued ones)
    assert {"tournament", "roulette", "random"} <= set(SELECTIONS)
    assert {"cut-and-splice", "two-point"} <= set(CROSSOVERS)
    assert {"replacement", "insertion", "swap", "deletion", "creep"} <= set(MUTATIONS)
    assert {"worst-k", "dynamic"} <= set(REPLACEMENTS)
    for reg in (SELECTIONS, CROSSOVERS, MUTATIONS, REPLACEMENTS):
        for name, cls in reg.items():
            assert cls.name == name


# ------------------------------------------------------------------ selection


def test_paper_tournament_size():
    assert paper_tournament_size(25) == 6
    assert paper_tournament_size(100) == 25
    assert paper_tournament_size(4) == 2
    assert TournamentSelection().size_for(25) == 6
    assert TournamentSelection(5).size_for(25) == 5
    assert TournamentSelection(50).size_for(25) == 25


@pytest.mark.parametrize("size", [2, 5, 6])
def test_tournament_rank_distribution_is_exact(size):
    # Winner has rank r (0 = best) with probability C(N-1-r, s-1) / C(N, s).
    n, draws = 25, 15000
    rng = np.random.default_rng(size)
    fitness = rng.permutation(n).astype(float)
    rank_of = np.argsort(np.argsort(-fitness))
    sel = TournamentSelection(size)
    counts = np.zeros(n, int)
    for _ in range(draws):
        counts[rank_of[sel.select(fitness, rng)]] += 1
    for r in range(n):
        p = comb(n - 1 - r, size - 1) / comb(n, size)
        assert within(counts[r], draws, p), (r, counts[r], p)
    assert counts[n - size + 1 :].sum() == 0  # the s-1 worst can never win


def test_selection_pressure_grows_with_tournament_size():
    n = 25
    fitness = np.arange(n, dtype=float)
    rng = np.random.default_rng(0)
    means = {}
    for name, sel in {
        "random": RandomSelection(),
        "t2": TournamentSelection(2),
        "t6": TournamentSelection(),
        "t12": TournamentSelection(12),
    }.items():
        means[name] = np.mean([fitness[sel.select(fitness, rng)] for _ in range(5000)])
    assert abs(means["random"] - 12) < 0.5
    assert means["random"] < means["t2"] < means["t6"] < means["t12"]
    # the larger of two distinct values of 0..n-1 has mean 2(n+1)/3 - 1
    assert abs(means["t2"] - (2 * (n + 1) / 3 - 1)) < 0.4


def test_roulette_is_fitness_proportional_after_shift():
    fitness = np.array([1.0, 2.0, 3.0, 5.0])  # shifted: 0, 1, 2, 4
    rng = np.random.default_rng(1)
    counts = np.bincount(
        [RouletteSelection().select(fitness, rng) for _ in range(20000)], minlength=4
    )
    for i, p in enumerate([0, 1 / 7, 2 / 7, 4 / 7]):
        assert within(counts[i], 20000, p)
    flat = np.ones(4)
    counts = np.bincount([RouletteSelection().select(flat, rng) for _ in range(8000)], minlength=4)
    assert all(within(c, 8000, 0.25) for c in counts)


def test_bad_tournament_size():
    for bad in (0, -1, 2.5, True):
        with pytest.raises(ValueError, match="tournament size"):
            TournamentSelection(bad)


# ------------------------------------------------------------------ crossover


def tagged(prefix, n):
    return [(prefix, i) for i in range(n)]


@pytest.mark.parametrize("op", [CutAndSplice(), TwoPoint()])
def test_crossover_never_empty_and_keeps_genes(op):
    rng = np.random.default_rng(0)
    for _ in range(3000):
        a = tagged("a", int(rng.integers(1, 41)))
        b = tagged("b", int(rng.integers(1, 41)))
        a0, b0 = list(a), list(b)
        c1, c2 = op.cross(a, b, rng)
        assert a == a0 and b == b0  # parents untouched
        assert c1 and c2
        assert sorted(c1 + c2) == sorted(a + b)
        # order within each parent's material is preserved
        for c in (c1, c2):
            for p in ("a", "b"):
                idx = [i for t, i in c if t == p]
                assert idx == sorted(idx)


def test_cut_and_splice_structure_and_length_change():
    rng = np.random.default_rng(1)
    lengths = set()
    for _ in range(2000):
        a, b = tagged("a", 30), tagged("b", 20)
        c1, c2 = CutAndSplice().cross(a, b, rng)
        # c1 = a[:i] + b[j:] with 1 <= i < 30 and 1 <= j < 20
        i = sum(1 for t, _ in c1 if t == "a")
        j = 20 - (len(c1) - i)
        assert 1 <= i < 30 and 1 <= j < 20
        assert c1 == a[:i] + b[j:] and c2 == b[:j] + a[i:]
        lengths.add(len(c1))
    assert len(lengths) > 30  # cut points differ between parents: lengths vary


def test_two_point_structure_keeps_lengths():
    rng = np.random.default_rng(2)
    for _ in range(2000):
        a, b = tagged("a", 25), tagged("b", 12)
        c1, c2 = TwoPoint().cross(a, b, rng)
        assert len(c1) == 25 and len(c2) == 12
        swapped = [k for k, g in enumerate(c1) if g[0] == "b"]
        assert swapped and swapped == list(range(swapped[0], swapped[-1] + 1))
        assert swapped[-1] < 12
        i, j = swapped[0], swapped[-1] + 1
        assert c1 == a[:i] + b[i:j] + a[j:] and c2 == b[:i] + a[i:j] + b[j:]


@pytest.mark.parametrize("op", [CutAndSplice(), TwoPoint()])
def test_crossover_one_gene_parents(op):
    rng = np.random.default_rng(3)
    for _ in range(200):
        c1, c2 = op.cross([("A", 100)], [("B", 200)], rng)
        assert c1 and c2 and sorted(c1 + c2) == [("A", 100), ("B", 200)]
        c1, c2 = op.cross(["A"], ["B", "C", "D"], rng)
        assert c1 and c2 and sorted(c1 + c2) == ["A", "B", "C", "D"]


def test_crossover_keeps_duration_pairs_whole():
    rep = get_representation("bitmask-duration")
    rng = np.random.default_rng(4)
    for _ in range(300):
        a, b = rep.random(rng), rep.random(rng)
        for c in CrossoverScheme(probability=1.0)(a, b, rng):
            rep.validate(c)
            assert all(g in a or g in b for g in c)


def test_crossover_probability_and_equal_operator_choice():
    scheme = CrossoverScheme(probability=0.9)
    calls = {"cut-and-splice": 0, "two-point": 0}
    for op in scheme.operators:
        orig = op.cross

        def counted(a, b, rng, _orig=orig, _name=op.name):
            calls[_name] += 1
            return _orig(a, b, rng)

        op.cross = counted
    rng = np.random.default_rng(5)
    a, b = tagged("a", 20), tagged("b", 20)
    n, passed = 20000, 0
    for _ in range(n):
        c1, c2 = scheme(a, b, rng)
        if c1 == a and c2 == b:
            passed += 1
    assert within(passed, n, 0.1)
    crossed = calls["cut-and-splice"] + calls["two-point"]
    assert crossed == n - passed
    assert within(calls["two-point"], crossed, 0.5)


def test_crossover_scheme_bad_input():
    with pytest.raises(ValueError, match="unknown crossover 'uniform'"):
        CrossoverScheme(["uniform"])
    with pytest.raises(ValueError, match="non-empty"):
        CrossoverScheme([])
    for bad in (1.5, -0.1, True, "0.9", None):
        with pytest.raises(ValueError, match="crossover probability"):
            CrossoverScheme(probability=bad)


# ------------------------------------------------------------------- mutation

REP_NAMES = ["keystroke", "keyup-keydown", "bitmask", "bitmask-duration"]


def _mutants(mutation, name, seed, count=500):
    """``count`` random genomes of representation ``name``, each with its mutant."""
    rep = get_representation(name)
    rng = np.random.default_rng(seed)
    for _ in range(count):
        g = rep.random(rng)
        yield rep, g, mutation.mutate(g, rep, rng)


def _changed(g, m):
    """The positions where a mutant of the same length differs from its genome."""
    return [i for i in range(len(g)) if g[i] != m[i]]


@pytest.mark.parametrize("name", REP_NAMES)
def test_uniform_replacement(name):
    for rep, g, m in _mutants(UniformReplacement(), name, seed=0):
        rep.validate(m)
        assert len(m) == len(g)
        diff = _changed(g, m)
        assert len(diff) == 1
        i = diff[0]
        assert rep.letter(m[i]) != rep.letter(g[i]) and rep.letter(m[i]) in rep.alphabet
        if rep.has_durations:
            assert m[i][1] == g[i][1]


@pytest.mark.parametrize("name", REP_NAMES)
def test_insertion(name):
    rep = get_representation(name)
    rng = np.random.default_rng(1)
    positions = []
    for _ in range(2000):
        g = rep.random(rng)[:10]
        m = Insertion().mutate(g, rep, rng)
        rep.validate(m)
        assert len(m) == len(g) + 1
        pos = next((i for i in range(len(g)) if g[i] != m[i]), len(g))
        assert m[:pos] + m[pos + 1 :] == g or any(m[:k] + m[k + 1 :] == g for k in range(len(m)))
        positions.append(pos)
    assert max(positions) == 10  # appending at the end is possible


@pytest.mark.parametrize("name", REP_NAMES)
def test_swap(name):
    for _, g, m in _mutants(Swap(), name, seed=2):
        assert len(m) == len(g) and sorted(map(str, m)) == sorted(map(str, g))
        diff = _changed(g, m)
        assert len(diff) in (0, 2)
        if diff:
            i, j = diff
            assert m[i] == g[j] and m[j] == g[i]
    rng = np.random.default_rng(2)
    assert Swap().mutate(["A"], get_representation("bitmask"), rng) == ["A"]


@pytest.mark.parametrize("name", REP_NAMES)
def test_deletion_never_empties(name):
    rep = get_representation(name)
    rng = np.random.default_rng(3)
    g = rep.random(rng)
    for _ in range(100):
        n = len(g)
        g2 = Deletion().mutate(g, rep, rng)
        assert len(g2) == max(1, n - 1)
        assert any(g2 == g[:k] + g[k + 1 :] for k in range(n)) or n == 1
        g = g2
    assert len(g) == 1


def test_duration_creep():
    rep = get_representation("bitmask-duration")
    rng = np.random.default_rng(4)
    deltas = []
    for _ in range(5000):
        g = [("A", 1000), ("B", 1000), ("C", 1000)]
        m = DurationCreep(25.0).mutate(g, rep, rng)
        diff = _changed(g, m)
        assert len(diff) <= 1
        for i in diff:
            assert m[i][0] == g[i][0]
            deltas.append(m[i][1] - 1000)
    deltas = np.array(deltas)
    assert abs(deltas.mean()) < 1.5 and abs(deltas.std() - 25) < 1.5
    # stays >= 50 ms at the bound
    for _ in range(2000):
        assert DurationCreep(100.0).mutate([("A", 50)], rep, rng)[0][1] >= 50
    with pytest.raises(ValueError, match="duration"):
        DurationCreep().mutate(["A"], get_representation("bitmask"), rng)
    with pytest.raises(ValueError):
        DurationCreep(0)


def _count_ops(scheme):
    calls = {}
    for op in scheme.operators + ([scheme.extra] if scheme.extra else []):
        calls[op.name] = 0
        orig = op.mutate

        def counted(g, rep, rng, _orig=orig, _name=op.name):
            calls[_name] += 1
            return _orig(g, rep, rng)

        op.mutate = counted
    return calls


@pytest.mark.parametrize("name", REP_NAMES)
def test_mutation_probability_and_equal_choice(name):
    rep = get_representation(name)
    scheme = MutationScheme(rep)
    calls = _count_ops(scheme)
    expected_ops = {"replacement", "insertion", "swap", "deletion"} | (
        {"creep"} if rep.has_durations else set()
    )
    assert set(calls) == expected_ops
    rng = np.random.default_rng(5)
    g = rep.random(rng)
    n = 20000
    for _ in range(n):
        out = scheme(g, 0.15, rng)
        assert out and isinstance(out, list)
    total = sum(calls.values())
    assert within(total, n, 0.15)
    for c in calls.values():
        assert within(c, total, 1 / len(calls))


def test_mutation_probability_extremes():
    rep = get_representation("bitmask")
    scheme = MutationScheme(rep)
    calls = _count_ops(scheme)
    rng = np.random.default_rng(6)
    g = rep.random(rng)
    for _ in range(300):
        assert scheme(g, 0.0, rng) == g
    assert sum(calls.values()) == 0
    for _ in range(300):
        scheme(g, 1.0, rng)
    assert sum(calls.values()) == 300
    with pytest.raises(ValueError, match="mutation probability"):
        scheme(g, 1.2, rng)


def test_creep_modes():
    rep = get_representation("bitmask-duration")
    extra = MutationScheme(rep, creep="extra")
    assert [op.name for op in extra.operators] == ["replacement", "insertion", "swap", "deletion"]
    assert extra.extra is not None
    calls = _count_ops(extra)
    rng = np.random.default_rng(7)
    g = rep.random(rng)
    for _ in range(200):
        extra(g, 1.0, rng)
    assert calls["creep"] == 200
    off = MutationScheme(rep, creep="off")
    assert "creep" not in [op.name for op in off.operators] and off.extra is None
    with pytest.raises(ValueError, match="creep mode"):
        MutationScheme(rep, creep="sometimes")
    with pytest.raises(ValueError, match="needs"):
        MutationScheme(get_representation("bitmask"), ["creep"])
    with pytest.raises(ValueError, match="unknown mutation 'flip'"):
        MutationScheme(rep, ["flip"])


@pytest.mark.parametrize("name", REP_NAMES)
def test_long_mutation_chains_stay_valid_and_non_empty(name):
    rep = get_representation(name)
    scheme = MutationScheme(rep, ["deletion", "deletion", "deletion", "swap", "replacement"])
    rng = np.random.default_rng(8)
    g = rep.random(rng)
    for _ in range(3000):
        g = scheme(g, 1.0, rng)
        rep.validate(g)
    assert len(g) >= 1


# ----------------------------------------------------------------- replacement


def test_worst_k_picks_uniformly_among_the_five_worst():
    rng = np.random.default_rng(0)
    fitness = rng.permutation(25).astype(float)
    worst5 = set(np.argsort(fitness)[:5].tolist())
    counts = {}
    n = 10000
    for _ in range(n):
        i = WorstK(5).choose(fitness, rng, 0, 1000)
        assert i in worst5
        counts[i] = counts.get(i, 0) + 1
    assert set(counts) == worst5
    assert all(within(c, n, 0.2) for c in counts.values())
    assert WorstK(1).choose(fitness, rng, 0, 1) == int(np.argmin(fitness))
    with pytest.raises(ValueError):
        WorstK(0)


def test_dynamic_replacement_frequencies_follow_pr():
    fitness = np.array([1.0, 2.0, 3.0, 4.0])
    rng = np.random.default_rng(1)
    rule = DynamicReplacement()
    n = 20000
    for t, alpha in ((0, 0.5), (500, 1.25), (1000, 2.0)):
        counts = np.bincount([rule.choose(fitness, rng, t, 1000) for _ in range(n)], minlength=4)
        w = (1 - fitness / 10.0) ** alpha
        for i in range(4):
            assert within(counts[i], n, w[i] / w.sum())
