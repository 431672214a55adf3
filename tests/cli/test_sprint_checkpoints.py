"""Crafted ``sprint`` checkpoints: each is refused with one ``error:`` line naming what is
wrong, and left as it is; sizes are checked before anything is allocated."""

from __future__ import annotations

import json
import struct
import zipfile
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from totter.cli import app
from totter.search.npzfile import ArchiveError, read_arrays

ARGS = ["--method", "beam", "--updates", "3000", "--param", "width=3", "--no-progress"]
runner = CliRunner()


@pytest.fixture(scope="module")
def saved(tmp_path_factory) -> Path:
    """A real checkpoint (and its run) of a small search."""
    return _sprinted(tmp_path_factory.mktemp("sprint"), ARGS)


def _sprinted(parent: Path, args: list[str]) -> Path:
    """The folder (below ``parent``) of a real sprint with ``args``."""
    d = parent / "d"
    result = runner.invoke(app, ["sprint", "--dir", str(d), *args])
    assert result.exit_code == 0, result.output
    return d


def _arrays(saved: Path) -> dict[str, np.ndarray]:
    with np.load(saved / "checkpoint.npz") as data:
        return {k: data[k] for k in data.files}


def _text(obj: object) -> np.ndarray:
    return np.frombuffer(json.dumps(obj).encode(), np.uint8).copy()


def _refused(
    tmp_path: Path, saved: Path, data: bytes, *needles: str, args: list[str] = ARGS
) -> None:
    """A sprint with ``args`` resuming checkpoint ``data`` is refused, naming ``needles``."""
    d = tmp_path / f"d{len(list(tmp_path.iterdir()))}"
    d.mkdir()
    (d / "checkpoint.npz").write_bytes(data)
    result = runner.invoke(app, ["sprint", "--dir", str(d), *args])
    lines = [line for line in result.output.splitlines() if line.strip()]
    assert result.exit_code == 2 and len(lines) == 1, result.output
    assert lines[0].startswith("error:"), lines
    for needle in needles:
        assert needle in lines[0], lines[0]
    assert (d / "checkpoint.npz").read_bytes() == data
    assert not (d / "run.json").exists()


def _npz(arrays: dict[str, np.ndarray], path: Path) -> bytes:
    np.savez(path, **arrays)
    return path.read_bytes()


def _counters(saved: Path, tmp_path: Path, text: str) -> bytes:
    arrays = _arrays(saved)
    arrays["counters"] = np.array(text)
    return _npz(arrays, tmp_path / "c.npz")


@pytest.mark.parametrize(
    ("text", "needles"),
    [
        ('{"wall_seconds": 1.0}', ["counters must be engine_updates, wall_seconds"]),
        (
            '{"engine_updates": 5, "wall_seconds": 1, "improvements": [{"steps": 1}]}',
            ["an improvement must have finish_seconds"],
        ),
        (
            '{"engine_updates": 5, "wall_seconds": 1, "improvements": {}}',
            ["improvements must be a list"],
        ),
        ("[1, 2]", ["counters must be"]),
        ('{"engine_updates": 1e400, "wall_seconds": 1}', ["engine_updates", "whole number"]),
        ('{"engine_updates": 5, "wall_seconds": NaN}', ["counters are not JSON", "NaN"]),
        ('{"engine_updates": 5, "wall_seconds": 1e400}', ["wall_seconds", "finite"]),
        ('{"engine_updates": true, "wall_seconds": 1}', ["engine_updates"]),
        ('{"engine_updates": -3, "wall_seconds": 1}', ["engine_updates"]),
        ('{"engine_updates": ' + "9" * 5000 + ', "wall_seconds": 1}', ["counters are not JSON"]),
        ("[" * 100_000, ["counters are not JSON"]),
    ],
)
def test_bad_counters_are_named(tmp_path, saved, text, needles):
    _refused(tmp_path, saved, _counters(saved, tmp_path, text), "corrupt", *needles)


def test_a_best_run_is_replayed_before_it_is_trusted(tmp_path, saved):
    arrays = _arrays(saved)
    info = json.loads(arrays["best_info"].tobytes())
    assert info["status"] != "finished"
    forged = dict(info, status="finished", updates=len(arrays["best_keys"]))
    arrays["best_info"] = _text(forged)
    _refused(tmp_path, saved, _npz(arrays, tmp_path / "c.npz"), "best run", "replays as")


@pytest.mark.parametrize(
    ("meta", "needles"),
    [
        ({"steps": -1}, ["steps must be a whole number"]),
        ({"steps": 2.5}, ["steps must be a whole number"]),
        ({"done": "yes"}, ["done must be true or false"]),
        ({"rng": {"bit_generator": "nope"}}, ["unreadable"]),
    ],
)
def test_bad_search_fields_are_named(tmp_path, saved, meta, needles):
    arrays = _arrays(saved)
    arrays["meta"] = _text(dict(json.loads(arrays["meta"].tobytes()), **meta))
    _refused(tmp_path, saved, _npz(arrays, tmp_path / "c.npz"), *needles)


def test_a_crafted_game_state_is_refused(tmp_path, saved):
    arrays = _arrays(saved)
    (name,) = [n for n in arrays if n.endswith("beam_games")]  # the anytime search's beam
    games = arrays[name].copy()
    games[40:48] = 0xFF  # inside the first game's payload; its checksum now fails
    arrays[name] = games
    _refused(tmp_path, saved, _npz(arrays, tmp_path / "c.npz"), "game state")


def test_not_a_checkpoint_gets_our_own_message(tmp_path, saved):
    rng = np.random.default_rng(3)
    _refused(tmp_path, saved, rng.bytes(4000), "not a Totter search checkpoint", "zip")


def test_sizes_are_bounded_before_allocation(tmp_path, saved):
    data = bytearray((saved / "checkpoint.npz").read_bytes())
    # Claim a 3.9 GB member in the central directory (what a deflated bomb declares).
    at = data.rfind(b"PK\x01\x02")
    struct.pack_into("<I", data, at + 24, 0xE8000000)
    _refused(tmp_path, saved, bytes(data), "over the limit")
    # A header that declares more data than its member holds.
    arrays = _arrays(saved)
    path = tmp_path / "h.npz"
    _npz(arrays, path)
    with zipfile.ZipFile(path) as z:
        raw = {n: z.read(n) for n in z.namelist()}
    raw["meta.npy"] = raw["meta.npy"].replace(b"'shape': (", b"'shape': (99999999999, ", 1)
    with zipfile.ZipFile(path, "w") as z:
        for name, blob in raw.items():
            z.writestr(name, blob)
    _refused(tmp_path, saved, path.read_bytes(), "declares", "meta")


def test_the_reader_bounds_a_deflated_member(tmp_path):
    path = tmp_path / "bomb.npz"
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z, z.open("x.npy", "w") as f:
        np.lib.format.write_array(f, np.zeros(1_000_000, np.uint8))
    assert path.stat().st_size < 10_000
    with pytest.raises(ArchiveError, match="over the limit"):
        read_arrays(path, max_bytes=100_000)
    assert read_arrays(path)["x"].shape == (1_000_000,)
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("x.npy", b"\x93NUMPY\x01\x00" + b"x" * 50)
    with pytest.raises(ArchiveError, match="damaged header"):
        read_arrays(path)
    with zipfile.ZipFile(path, "w") as z, z.open("o.npy", "w") as f:
        np.lib.format.write_array(f, np.array([{"a": 1}], object), allow_pickle=True)
    with pytest.raises(ArchiveError, match="objects"):
        read_arrays(path)


# --------------------------------------------------------------------- a polish's own fields

FINISHING_RUN = Path(__file__).parents[1] / "data" / "finishing-run.json"
POLISH = ["--method", "polish", "--start-from", str(FINISHING_RUN), "--param", "batch=24",
          "--updates", "20000", "--no-progress"]  # fmt: skip


@pytest.fixture(scope="module")
def polished(tmp_path_factory) -> Path:
    """A real checkpoint of a short polish."""
    return _sprinted(tmp_path_factory.mktemp("polish"), POLISH)


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("cursor", -5),
        ("cursor", 1.5),
        ("cursor", 1e30),
        ("cursor", 10**9),
        ("cursor", True),
        ("attempt", 1e30),
        ("attempt", -1),
        ("attempt", 10**9),
        ("kept", {"edit": 1e30, "research": 0}),
    ],
)
def test_a_crafted_polish_checkpoint_names_its_field(tmp_path, polished, field, value):
    arrays = _arrays(polished)
    meta = json.loads(arrays["polish_meta"].tobytes())
    assert meta["cursor"] is not None  # (the sweep of local edits is under way)
    arrays["polish_meta"] = _text(dict(meta, **{field: value}))
    data = _npz(arrays, tmp_path / "c.npz")
    _refused(tmp_path, polished, data, f"polish {field}", args=POLISH)
