"""Where OSC goes to or comes from: a host and a UDP port, as ``--osc-out`` and
``--osc-in`` write them (``HOST:PORT``; ``--osc-in`` may give the port alone)."""

from __future__ import annotations

from dataclasses import dataclass

from ..formats.errors import UserInputError

#: Where ``--osc-in PORT`` listens when it names no host: this machine only.
LISTEN_HOST = "127.0.0.1"


@dataclass(frozen=True)
class Target:
    """A UDP endpoint: ``host`` (a name or an address) and ``port``."""

    host: str
    port: int

    @property
    def text(self) -> str:
        return f"{self.host}:{self.port}"


def parse_target(text: str, option: str = "--osc-out", default_host: str | None = None) -> Target:
    """``HOST:PORT`` (the port 1..65535), or ``PORT`` alone where ``default_host`` is given;
    bad text raises ``UserInputError`` naming ``option`` and the text."""
    host, sep, port = text.rpartition(":")
    if not sep and default_host is not None:
        host = default_host
    if not host or not port.isdigit() or not 0 < int(port) < 65536:
        example = "9000 or 0.0.0.0:9000" if default_host is not None else "127.0.0.1:9000"
        form = "[HOST:]PORT" if default_host is not None else "HOST:PORT"
        raise UserInputError(option, repr(text), f"expected {form}, e.g. {example}")
    return Target(host, int(port))
