import csv
import json

import numpy as np
import pytest
from PIL import Image

from totter.experiments.config import load_study
from totter.experiments.report import build_report, write_report
from totter.experiments.store import STORE_NAME, Store, StoreError

# Synthetic final best fitness per arm label family (3 trials each), shaped like the paper.
FINAL = {
    "keystroke-ss-seeded-500": [44.0, 42.0, 46.0],
    "keyup-keydown-ss-seeded-500": [1.0, 1.0, 1.0],
    "bitmask-ss-seeded-500": [33.0, 37.0, 35.0],
    "bitmask-duration-ss-seeded-500": [1.0, 2.0, 1.0],
    "bitmask-ss-random": [1.0, 1.1, 1.0],
    "bitmask-ss-seeded-500-dyn-r": [1.4, 1.4, 1.4],
    "bitmask-ss-seeded-500-dyn-rm": [1.0, 1.0, 1.0],
    "bitmask-cell-seeded-500": [36.0, 36.05, 35.95],
}


def make_store(tmp_path, trials=3, evaluations=50):
    from totter.game import GAME_VERSION

    study = load_study("paper").with_overrides(trials=trials, evaluations=evaluations)
    st = Store.create(tmp_path, GAME_VERSION, study.to_dict())
    st.add_trials([(a, i, c.seed, c.to_json()) for a, i, c in study.trial_configs()], GAME_VERSION)
    for t in st.trials():
        final = FINAL.get(t.arm, [20.0, 22.0, 24.0])[t.trial_index]
        init = 1.0 if "random" in t.arm else 5.0
        best = list(np.linspace(init, final, evaluations))
        mean = [b / 2 for b in best]
        summary = {
            "best_fitness": final,
            "mean_fitness": final / 2,
            "initial_best_fitness": init,
            "best_genome": '["A"]',
            "best_status": "timeout" if final > 10 else "fallen",
            "best_distance": final / 2,
            "best_game_seconds": 45.0 if final > 10 else 3.0,
            "evaluations": evaluations,
            "seed_evaluations": 0,
            "extra": {},
        }
        st.finish_trial(t.id, best, mean, summary, 0.1)
    st.close()
    return tmp_path


def test_tables_from_synthetic_store(tmp_path):
    rep = build_report(make_store(tmp_path))
    assert rep.done == rep.total == 45
    e1 = {a.label: a for a in rep.experiments[0].arms}
    assert e1["Keystroke"].mbf == pytest.approx(44.0)
    assert e1["Keystroke"].maf == pytest.approx(22.0)
    assert e1["Keystroke"].sigma_mbf == pytest.approx(np.std([44, 42, 46], ddof=1))
    assert e1["Keystroke"].standing == 1.0 and e1["Keyup-Keydown"].standing == 0.0
    assert e1["Bitmask"].best_distance == pytest.approx(18.5)
    lo, hi = e1["Bitmask"].bootstrap_ci()
    assert 33.0 <= lo <= e1["Bitmask"].mbf <= hi <= 37.0
    js = rep.table_json()
    assert set(js) == {"experiments"} and list(js["experiments"]) == ["1", "2", "3", "4"]
    assert list(js["experiments"]["3"]) == ["Static", "Dynamic M", "Dynamic R", "Dynamic R-M"]
    assert set(js["experiments"]["4"]["Cell-S"]) == {"MBF", "MAF", "sigma_MBF"}
    verdicts = {f.claim.split(" (")[0].split(":")[0]: f.verdict for f in rep.findings}
    assert len(rep.findings) == 5
    assert verdicts["Seeding with M = 500 beats random initialisation"] == "holds"
    assert verdicts["Keystroke and Bitmask beat Keyup-Keydown and Bitmask-Duration"] == "holds"
    assert verdicts["Dynamic replacement fails"] == "holds"
    assert verdicts["The cellular GA has the lowest sigma_MBF among the seeded arms"] == "holds"


def test_written_report_files_and_figures(tmp_path):
    run = make_store(tmp_path)
    _, out = write_report(run)
    assert out == run / "report"
    md = (out / "report.md").read_text()
    assert "## Experiment 1: Representations" in md and "The paper's findings" in md
    with open(out / "tables.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 4 + 5 + 4 + 6 and rows[0]["arm"] == "Keystroke"
    assert json.loads((out / "report.json").read_text())["experiments"]["1"]
    for key in "1234":
        png = out / f"experiment-{key}.png"
        assert (out / f"experiment-{key}.svg").read_text().lstrip().startswith("<?xml")
        with Image.open(png) as img:
            assert img.size == (800, 500)
            px = np.asarray(img.convert("RGB"))
        assert px.std() > 10
        assert len(np.unique(px.reshape(-1, 3), axis=0)) > 20
        assert (px < 250).any(axis=2).mean() > 0.02  # not blank: lines and text drawn


def test_incomplete_run_reports_finished_trials_only(tmp_path):
    from totter.game import GAME_VERSION

    study = load_study("paper").with_overrides(trials=2, experiments=["1"])
    st = Store.create(tmp_path, GAME_VERSION, study.to_dict())
    st.add_trials([(a, i, c.seed, c.to_json()) for a, i, c in study.trial_configs()], GAME_VERSION)
    st.close()
    rep = build_report(tmp_path)
    assert rep.done == 0
    assert all(v["MBF"] is None for v in rep.table_json()["experiments"]["1"].values())
    assert all(f.verdict == "not measured" for f in rep.findings)
    _, out = write_report(tmp_path)
    assert "Incomplete run" in (out / "report.md").read_text()


def test_corrupt_store_writes_nothing(tmp_path):
    (tmp_path / STORE_NAME).write_bytes(b"\0garbage" * 64)
    with pytest.raises(StoreError):
        write_report(tmp_path)
    assert not (tmp_path / "report").exists()
