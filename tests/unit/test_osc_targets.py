"""``--osc-out HOST:PORT`` parsing (the messages themselves are checked by liblo's oscdump:
tests/integration/test_osc_out.py)."""

from __future__ import annotations

import pytest

from rhycap_live.formats.errors import UserInputError
from rhycap_live.osc.out import Target, action_name, parse_target


def test_a_target_is_host_and_port() -> None:
    assert parse_target("127.0.0.1:9000") == Target("127.0.0.1", 9000)
    assert parse_target("desk.local:7000").text == "desk.local:7000"


@pytest.mark.parametrize("text", ["nowhere", ":9000", "host:", "host:0", "host:70000", "h:x"])
def test_a_bad_target_names_itself_and_the_form(text: str) -> None:
    with pytest.raises(UserInputError, match="expected HOST:PORT") as err:
        parse_target(text)
    assert repr(text) in str(err.value)


def test_actions_are_named_by_their_form() -> None:
    assert action_name("stance", "3134") == "cat stance"
    assert action_name("gesture", "1124") == "aim"
    assert action_name("stance", "") == ""
