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
    assert main(["kitchen", "serve", "--method", "irl", "--window", "0", "--out", str(out)]) == 2
    assert "--window: window_s must be positive, got 0.0" in capsys.readouterr().err
    assert not out.exists()


def test_serve_needs_a_method(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        main(["kitchen", "serve", "--method", "tamer"])
    assert "invalid choice: 'tamer' (choose from 'sparc', 'irl')" in capsys.readouterr().err
