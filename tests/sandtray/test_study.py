"""`sandtray study`: the three conditions per seed, in parallel, each with its own log."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest

from sandtray.cli import main
from sandtray.eventlog import read_events


def test_a_study_runs_every_condition_per_seed(tmp_path: Path) -> None:
    out = tmp_path / "study"
    assert (
        main(["study", "--seeds", "3,4", "--rounds", "1", "--workers", "2", "--out", str(out)]) == 0
    )
    for seed in (3, 4):
        for condition in ("supervised", "autonomous", "passive"):
            summary = json.loads((out / f"seed-{seed}" / condition / "summary.json").read_text())
            assert summary["condition"] == condition and len(summary["rounds"]) == 1
        assert (out / f"seed-{seed}" / "memory.npz").exists()
        start = next(read_events(out / f"seed-{seed}" / "autonomous" / "events.jsonl"))
        assert start["memory_instances"] > 0  # the robot alone acts on what it was taught
    rows = list(csv.DictReader((out / "results.csv").open()))
    assert len(rows) == 6 and {r["condition"] for r in rows} == {
        "supervised",
        "autonomous",
        "passive",
    }
    study = json.loads((out / "study.json").read_text())
    assert study["supervised"]["sessions"] == 2 and study["passive"]["rounds"][0]["proposals"] == 0


def test_a_study_session_is_the_same_as_simulate(tmp_path: Path) -> None:
    assert (
        main(
            [
                "study",
                "--seeds",
                "5",
                "--rounds",
                "1",
                "--workers",
                "1",
                "--out",
                str(tmp_path / "s"),
            ]
        )
        == 0
    )
    assert (
        main(
            ["simulate", "--seed", "5", "--rounds", "1", "--out", str(tmp_path / "one"), "--quiet"]
        )
        == 0
    )
    study = (tmp_path / "s" / "seed-5" / "supervised" / "events.jsonl").read_bytes()
    assert study == (tmp_path / "one" / "events.jsonl").read_bytes()


def test_a_study_wants_a_folder_of_its_own(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "keep.txt").write_text("mine")
    assert main(["study", "--seeds", "1", "--out", str(tmp_path)]) == 2
    assert "not empty" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["keep.txt"]
