"""The console script's entry point: the garbage collector settings it owns."""

from __future__ import annotations

import gc
from collections.abc import Iterator

import pytest

from activeobs.cli import main as cli_main


@pytest.fixture
def restored_gc() -> Iterator[None]:
    threshold = gc.get_threshold()
    yield
    gc.unfreeze()
    gc.set_threshold(*threshold)


def test_main_runs_the_app_then_freezes_what_is_left(
    restored_gc: None, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setattr("sys.argv", ["activeobs", "--help"])
    gc.unfreeze()
    _, older, oldest = gc.get_threshold()
    with pytest.raises(SystemExit) as exit_info:
        cli_main.main()
    assert exit_info.value.code == 0
    assert "Usage" in capsys.readouterr().out  # the app ran
    # The youngest generation is collected less often; the older ones keep their settings.
    assert gc.get_threshold() == (cli_main.GC_YOUNG_THRESHOLD, older, oldest)
    # Everything alive at the end is frozen, out of the interpreter's last collection.
    assert gc.get_freeze_count() > 0


def test_main_freezes_even_when_the_command_fails(
    restored_gc: None, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setattr("sys.argv", ["activeobs", "no-such-command"])
    gc.unfreeze()
    with pytest.raises(SystemExit) as exit_info:
        cli_main.main()
    assert exit_info.value.code == 2
    assert gc.get_freeze_count() > 0
