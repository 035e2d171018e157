"""``live --link`` without the optional Link binding: one line, exit 2 (the installed
package without the extra is checked in ``tests/integration/test_wheel_install.py``)."""

from __future__ import annotations

import sys

import pytest

from rhycap_live.cli import main


def test_link_without_its_binding_says_how_to_install_it(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setitem(sys.modules, "link", None)  # ``import link`` raises ImportError
    assert main(["live", "--link", "--virtual", "kit", "--headless", "--seconds", "1"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert err.startswith("rhycap-live: error: --link: Ableton Link is not installed: ")
    assert "pip install 'rhycap_live[link]'" in err and "GPL" in err


def test_start_stop_sync_needs_link(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["live", "--link-start-stop", "--virtual", "kit", "--headless"]) == 2
    assert capsys.readouterr().err == "rhycap-live: error: --link-start-stop: needs --link\n"
