import json

import numpy as np
import pytest

from totter.gaits import (
    BITMASK_TABLE,
    KEY_BITS,
    REPRESENTATIONS,
    BitmaskDuration,
    KeySchedule,
    Keystroke,
    get_representation,
)

# The paper's letter representations (the real-valued controllers are tested in
# tests/gaits/test_controller_policy.py and tests/ga/test_controller_ga.py).
NAMES = [n for n, c in REPRESENTATIONS.items() if not getattr(c, "real_valued", False)]


def binom_ok(count, n, p, sigmas=5.0):
    return abs(count / n - p) <= sigmas * np.sqrt(p * (1 - p) / n) + 1e-12


# ------------------------------------------------------------------ registry


def test_registry_names():
    assert NAMES[:4] == ["keystroke", "keyup-keydown", "bitmask", "bitmask-duration"]
    for name, cls in REPRESENTATIONS.items():
        assert cls.name == name
        assert get_representation(name).name == name


def test_unknown_representation_lists_valid_names():
    with pytest.raises(ValueError, match=r"unknown representation 'bogus'.*keystroke.*bitmask"):
        get_representation("bogus")
    with pytest.raises(ValueError, match="unknown representation"):
        get_representation(None)


def test_alphabets():
    assert get_representation("keystroke").alphabet == ("Q", "W", "O", "P")
    assert set(get_representation("keyup-keydown").alphabet) == set("QWOPqwop+")
    assert get_representation("bitmask").alphabet == tuple("ABCDEFGHIJKLMNOP")
    assert get_representation("bitmask-duration").alphabet == tuple("ABCDEFGHIJKLMNOP")


# ------------------------------------------------------------ random genomes


@pytest.mark.parametrize("name", NAMES)
def test_random_genomes_lengths_and_alphabet(name):
    rep = get_representation(name)
    rng = np.random.default_rng(3)
    lengths = []
    letters = []
    for _ in range(2000):
        g = rep.random(rng)
        rep.validate(g)
        assert isinstance(g, list)
        lengths.append(len(g))
        letters += [rep.letter(x) for x in g]
    assert min(lengths) == 20 and max(lengths) == 40  # k uniform in [20, 40], both ends hit
    counts = np.bincount(np.array(lengths) - 20, minlength=21)
    for c in counts:
        assert binom_ok(c, 2000, 1 / 21)
    assert set(letters) == set(rep.alphabet)
    for a in rep.alphabet:
        assert binom_ok(letters.count(a), len(letters), 1 / len(rep.alphabet))


def test_random_durations_normal_150_25_never_below_50():
    rep = BitmaskDuration()
    rng = np.random.default_rng(5)
    ms = np.array([rep.random_gene(rng)[1] for _ in range(20000)])
    assert ms.dtype.kind == "i"
    assert ms.min() >= 50
    assert abs(ms.mean() - 150) < 1.0
    assert abs(ms.std() - 25) < 1.0
    # clipping: a draw far below 50 ms still gives 50
    assert rep.with_duration(("A", 10), -500.0) == ("A", 50)


def test_random_uses_only_the_given_generator():
    rep = get_representation("bitmask")
    a = rep.random(np.random.default_rng(9))
    np.random.seed(0)
    b = rep.random(np.random.default_rng(9))
    assert a == b


# ------------------------------------------------------------ decode: Table I


def test_table_one_exactly():
    # Rows of the paper's Table I: Q W O P bits.
    rows = {
        "A": "1111", "B": "1110", "C": "1101", "D": "1100",
        "E": "1011", "F": "1010", "G": "1001", "H": "1000",
        "I": "0111", "J": "0110", "K": "0101", "L": "0100",
        "M": "0011", "N": "0010", "O": "0001", "P": "0000",
    }  # fmt: skip
    for letter, bits in rows.items():
        q, w, o, p = (int(b) for b in bits)
        assert BITMASK_TABLE[letter] == 8 * q + 4 * w + 2 * o + p


# --------------------------------------------------------- decode: hand-made


def test_keystroke_decode_hand_computed():
    rep = get_representation("keystroke")
    s = rep.decode(["Q", "W"])
    # 150 ms press = updates 0..4 (0, 33.3, ..., 133.3 ms), 50 ms gap = update 5 (166.7 ms)
    assert s.masks.tolist() == [8] * 5 + [0] + [4] * 5 + [0]
    assert s.intro.size == 0 and s.passes == 1
    # two presses of the same key stay distinct presses
    assert rep.decode(["W", "W"]).masks.tolist() == [4] * 5 + [0] + [4] * 5 + [0]
    assert rep.decode(["P"]).masks.tolist() == [1] * 5 + [0]


def test_keystroke_longer_release_gap():
    rep = Keystroke(release_ms=100)  # 250 ms per letter = 7.5 updates: two passes
    s = rep.decode(["Q"])
    assert s.masks.tolist() == [8] * 5 + [0] * 3 + [8] * 4 + [0] * 3
    assert s.passes == 2
    with pytest.raises(ValueError, match="at least 50"):
        Keystroke(release_ms=40)


def test_bitmask_decode_hand_computed():
    rep = get_representation("bitmask")
    assert rep.decode(["A", "P"]).masks.tolist() == [15] * 5 + [0] * 4
    s = rep.decode(["A", "B", "P"])  # odd length: 13.5 updates per pass, two passes stored
    assert s.masks.tolist() == ([15] * 5 + [14] * 4 + [0] * 5 + [15] * 4 + [14] * 5 + [0] * 4)
    assert s.passes == 2 and len(s) == 27


@pytest.mark.parametrize("length", [1, 2, 3, 20, 21, 39, 40])
def test_bitmask_matches_reference_formula(length):
    # The reference data: update k uses letter floor(2k/9) mod L.
    rep = get_representation("bitmask")
    rng = np.random.default_rng(length)
    genome = [rep.alphabet[i] for i in rng.integers(0, 16, length)]
    k = np.arange(1350)
    expected = np.array([BITMASK_TABLE[genome[j]] for j in (2 * k // 9) % length])
    s = rep.decode(genome)
    assert np.array_equal(s.unrolled(1350), expected)
    assert len(s) == (9 * length if length % 2 else 9 * length // 2)


def test_keyup_keydown_plus_holds_and_no_intro_when_periodic():
    rep = get_representation("keyup-keydown")
    s = rep.decode(["Q", "+", "q"])
    assert s.intro.size == 0
    assert s.masks.tolist() == [8] * 9 + [0] * 5 + [8] * 9 + [0] * 4


def _passes(first: list[int], steady: list[int], n: int) -> np.ndarray:
    """The first ``n`` masks of a loop of symbols held 4.5 updates each (150 ms): the
    first pass's states ``first``, every later pass's ``steady``."""
    sym = 2 * np.arange(n) // 9
    size = len(first)
    return np.where(sym < size, np.array(first)[sym % size], np.array(steady)[sym % size])


def test_keyup_keydown_state_carries_over_between_passes():
    rep = get_representation("keyup-keydown")
    s = rep.decode(["P", "p", "Q"])
    # pass 1 from all keys up: P -> 1, p -> 0, Q -> 8; later passes start from 8:
    # P -> 9, p -> 8, Q -> 8.
    expected = [1] * 5 + [0] * 4 + [8] * 5 + [9] * 4 + [8] * 5 + [8] * 4 + [9] * 5 + [8] * 4
    assert s.unrolled(len(expected)).tolist() == expected
    assert s.intro.tolist() == [1] * 5 + [0] * 4 + [8] * 5
    # formula check over 45 s
    assert np.array_equal(s.unrolled(1350), _passes([1, 0, 8], [9, 8, 8], 1350))


def test_keyup_keydown_idempotent_press_and_release():
    rep = get_representation("keyup-keydown")
    s = rep.decode(["Q", "Q", "w", "q", "q", "P"])
    # states: 8, 8, 8, 0, 0, 1; later passes start from 1: 9, 9, 9, 1, 1, 1
    assert np.array_equal(s.unrolled(300), _passes([8, 8, 8, 0, 0, 1], [9, 9, 9, 1, 1, 1], 300))


def test_bitmask_duration_decode_hand_computed():
    rep = get_representation("bitmask-duration")
    # A for [0, 100) ms -> updates 0, 1, 2 (0, 33.3, 66.7); P for [100, 150) -> 3, 4;
    # the loop is 4.5 updates, so two passes are stored.
    s = rep.decode([("A", 100), ("P", 50)])
    assert s.masks.tolist() == [15, 15, 15, 0, 0, 15, 15, 15, 0]
    assert s.passes == 2
    assert rep.decode([("A", 200), ("P", 100)]).masks.tolist() == [15] * 6 + [0] * 3
    assert rep.decode([("H", 50)]).masks.tolist() == [8, 8, 8]
    # 1000 ms = 30 updates exactly
    assert rep.decode([("L", 1000)]).masks.tolist() == [4] * 30


def test_bitmask_duration_with_150ms_equals_bitmask():
    bd, bm = get_representation("bitmask-duration"), get_representation("bitmask")
    rng = np.random.default_rng(2)
    for _ in range(20):
        g = bm.random(rng)
        assert bd.decode([(c, 150) for c in g]) == bm.decode(g)


def test_bitmask_duration_arbitrary_durations_match_continuous_time():
    rep = get_representation("bitmask-duration")
    rng = np.random.default_rng(11)
    for _ in range(10):
        g = rep.random(rng)
        s = rep.decode(g)
        ends = np.cumsum([d for _, d in g])
        total = ends[-1]
        for k in range(0, 1350, 7):
            t = (k * 1000 / 30) % total
            i = int(np.searchsorted(ends, t + 1e-9, side="right"))
            # exact arithmetic avoids float edge cases; skip times on a boundary
            if np.any(np.abs((k * 100) % (3 * total) - 3 * ends) == 0):
                continue
            assert s.unrolled(k + 1)[k] == BITMASK_TABLE[g[i][0]]


@pytest.mark.parametrize("name", NAMES)
def test_decode_random_genomes(name):
    rep = get_representation(name)
    rng = np.random.default_rng(1)
    for _ in range(50):
        s = rep.decode(rep.random(rng))
        assert s.masks.dtype == np.uint8 and s.masks.ndim == 1 and len(s) > 0
        assert s.masks.max() <= 15
        assert not s.masks.flags.writeable


# ------------------------------------------------------------ validation / JSON


@pytest.mark.parametrize("name", NAMES)
def test_json_round_trip(name):
    rep = get_representation(name)
    g = rep.random(np.random.default_rng(4))
    text = json.dumps(rep.to_json(g))
    back = rep.from_json(json.loads(text))
    assert back == g
    assert rep.decode(back) == rep.decode(g)


@pytest.mark.parametrize(
    "name, bad",
    [
        ("keystroke", []),
        ("keystroke", ["Q", "X"]),
        ("keystroke", ["q"]),
        ("keystroke", "QWOP"),
        ("keyup-keydown", ["Q", "x"]),
        ("keyup-keydown", [1, 2]),
        ("bitmask", ["A", "Z"]),
        ("bitmask", ["a"]),
        ("bitmask", {"A": 1}),
        ("bitmask-duration", [["A", 49]]),
        ("bitmask-duration", [["A", 150.5]]),
        ("bitmask-duration", [["A", True]]),
        ("bitmask-duration", [["Z", 150]]),
        ("bitmask-duration", [["A"]]),
        ("bitmask-duration", ["A"]),
        ("bitmask-duration", []),
        ("bitmask-duration", [["A", 10**9]]),
    ],
)
def test_malformed_genome_json_is_a_clear_error(name, bad):
    rep = get_representation(name)
    with pytest.raises(ValueError, match=name.split("-")[0]):
        rep.from_json(bad)
    with pytest.raises(ValueError):
        rep.decode(bad)


def test_validate_messages_name_the_gene():
    with pytest.raises(ValueError, match=r"gene 1 .* 'X'"):
        get_representation("keystroke").validate(["Q", "X"])
    with pytest.raises(ValueError, match=r"gene 0 .* 20 ms"):
        get_representation("bitmask-duration").validate([("A", 20)])
    with pytest.raises(ValueError, match="must not be empty"):
        get_representation("bitmask").validate([])


# --------------------------------------------------------------- KeySchedule


def test_keyschedule_basics():
    s = KeySchedule(np.array([1, 2, 3]), intro=np.array([8, 8]))
    assert s.unrolled(8).tolist() == [8, 8, 1, 2, 3, 1, 2, 3]
    assert s.unrolled(1).tolist() == [8]
    assert s.unrolled(0).tolist() == []
    assert s.for_rollout(5).tolist() == [8, 8, 1, 2, 3]
    plain = KeySchedule([4, 5])
    assert plain.for_rollout(10) is plain.masks
    assert KeySchedule([4, 5]) == plain and hash(KeySchedule([4, 5])) == hash(plain)
    assert KeySchedule([4, 6]) != plain
    with pytest.raises(ValueError):
        plain.masks[0] = 1
    assert KeySchedule.from_json(s.to_json()) == s
    assert KeySchedule.from_json([4, 5]) == plain


def test_a_run_schedule_plays_once_then_no_keys():
    run = KeySchedule([8, 8, 2], intro=[4], loop=False)
    assert run.unrolled(7).tolist() == [4, 8, 8, 2, 0, 0, 0]
    assert run.unrolled(2).tolist() == [4, 8]
    assert run.for_rollout(6).tolist() == [4, 8, 8, 2, 0, 0]  # loops nothing back in
    assert run != KeySchedule([8, 8, 2], intro=[4])
    assert KeySchedule.from_json(run.to_json()) == run
    assert "loop" not in KeySchedule([1]).to_json()
    with pytest.raises(ValueError, match="loop must be true or false"):
        KeySchedule([1], loop="no")


@pytest.mark.parametrize("bad", [[], [16], [-1], [[1, 2]], [0.5]])
def test_keyschedule_rejects_bad_masks(bad):
    with pytest.raises(ValueError):
        KeySchedule(np.array(bad))


# ------------------------------------------------------- the 50 ms press rule


def _runs(masks):
    values, lengths = [], []
    for m in masks.tolist():
        if values and values[-1] == m:
            lengths[-1] += 1
        else:
            values.append(m)
            lengths.append(1)
    return values, lengths


def test_keystroke_presses_are_separated_by_a_release():
    rep = get_representation("keystroke")
    rng = np.random.default_rng(12)
    for _ in range(50):
        g = rep.random(rng)
        values, lengths = _runs(rep.decode(g).masks)
        # press runs of 5 updates, each followed by a 1-update release: never two
        # presses back to back, so presses are at least 200 ms (6 updates) apart
        assert values == [v for c in g for v in (KEY_BITS[c], 0)]
        assert lengths == [5, 1] * len(g)


def test_every_short_duration_gene_is_played():
    # A 50 ms gene spans 1.5 updates, so it always covers at least one update.
    rep = get_representation("bitmask-duration")
    rng = np.random.default_rng(13)
    for _ in range(30):
        n = int(rng.integers(2, 30))
        letters = [rep.alphabet[i] for i in rng.integers(0, 16, n)]
        ms = [int(x) for x in rng.choice([50, 51, 67, 99, 150], size=n)]
        g = list(zip(letters, ms, strict=True))
        s = rep.decode(g)
        k = np.arange(len(s))
        pos3 = (100 * k) % (3 * sum(ms))
        idx = np.searchsorted(3 * np.cumsum(ms), pos3, side="right")
        assert set(idx.tolist()) == set(range(n))
        assert np.array_equal(s.masks, np.array([BITMASK_TABLE[letters[i]] for i in idx]))
