"""``sandtray kitchen serve``: bad options are named before anything is served or written."""

from __future__ import annotations

from pathlib import Path

import pytest

from sandtray.cli import main


def test_serve_refuses_a_folder_that_holds_a_log(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "events.jsonl").write_text("keep me\n")
    assert (
        main(["kitchen", "serve", "--method", "sparc", "--port", "0", "--out", str(tmp_path)]) == 2
    )
    assert "already holds a session log" in capsys.readouterr().err
    assert (tmp_path / "events.jsonl").read_text() == "keep me\n"


def test_serve_names_a_bad_window(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "run"
    for bad in ("0", "nan", "inf", "1e308"):  # nan once ended the session thread
        with pytest.raises(SystemExit) as e:
            main(["kitchen", "serve", "--method", "irl", "--window", bad, "--out", str(out)])
        assert e.value.code == 2
        assert "argument --window: must be a number in (0, 60]" in capsys.readouterr().err
    assert not out.exists()


def test_serve_needs_a_method(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        main(["kitchen", "serve", "--method", "tamer"])
    assert "invalid choice: 'tamer' (choose from 'sparc', 'irl')" in capsys.readouterr().err
