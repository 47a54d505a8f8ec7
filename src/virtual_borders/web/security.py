"""Who may talk to the page: a random token on every request, and Host/Origin checks.

The page can edit and save the map, so a request needs the token printed with the URL (in the
``token`` query parameter or the ``X-VB-Token`` header). The Host header and, when a browser sends
one, the Origin must name the served address or a name given with ``--allow-host``: a page on
another site that resolves its own name to 127.0.0.1 (DNS rebinding) is refused even though the
browser would let it connect.
"""

from __future__ import annotations

import hmac
import ipaddress
import secrets
from dataclasses import dataclass, field
from urllib.parse import urlsplit

from ..errors import ConfigError

TOKEN_HEADER = "x-vb-token"
TOKEN_QUERY = "token"
LOOPBACK_NAMES = ("127.0.0.1", "localhost", "::1")
WILDCARD_HOSTS = ("0.0.0.0", "::", "")


def new_token() -> str:
    """A URL-safe random token (128 bits)."""
    return secrets.token_urlsafe(16)


def is_loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return False


@dataclass(frozen=True)
class Access:
    """The token and the host names (lower case, no port) a request may use, on ``port``."""

    token: str
    port: int
    hosts: frozenset[str] = field(default_factory=frozenset)

    @classmethod
    def for_bind(cls, host: str, port: int, allow_hosts: tuple[str, ...] = (), token: str | None = None) -> Access:
        """The served address's names: the bound host itself (and the loopback names when it is a
        loopback address), plus ``allow_hosts``. A wildcard bind (0.0.0.0) accepts only the
        ``allow_hosts``; without any it refuses to start (ConfigError)."""
        names = {_host_name(h, "argument --allow-host") for h in allow_hosts}
        if host in WILDCARD_HOSTS:
            if not names:
                raise ConfigError(
                    f"argument --host {host or '0.0.0.0'}: expected at least one --allow-host NAME "
                    "(the name or address the page is opened by); every request would be refused"
                )
        else:
            names.add(_host_name(host, "argument --host"))
            if is_loopback(host):
                names.update(LOOPBACK_NAMES)
        return cls(token or new_token(), int(port), frozenset(names))

    def check_token(self, given: str | None) -> str:
        """"" when ``given`` is the token, else why not."""
        if not given:
            return "missing access token (open the URL printed by the server, with ?token=...)"
        if not hmac.compare_digest(given.encode("utf-8", "replace"), self.token.encode()):
            return "wrong access token"
        return ""

    def check_host(self, host_header: str | None) -> str:
        """"" when the Host header names the served address, else why not."""
        if not host_header:
            return "missing Host header"
        name, port = _split_host_port(host_header)
        if name not in self.hosts:
            return f"host {name!r} is not served here (allow it with --allow-host)"
        # No port in Host means 80: the page is only reached on its own port.
        if (port if port is not None else 80) != self.port:
            return f"host port {port or 80} is not the served port {self.port}"
        return ""

    def check_origin(self, origin: str | None) -> str:
        """"" when there is no Origin (not a browser's cross-site request) or it is the served
        address, else why not."""
        if origin is None:
            return ""
        parts = urlsplit(origin)
        if parts.scheme not in ("http", "https") or not parts.hostname:
            return f"origin {origin!r} is not served here"
        try:
            port = parts.port
        except ValueError:
            return f"origin {origin!r} is not served here"
        if parts.hostname.lower() not in self.hosts or (port or 80) != self.port:
            return f"origin {origin!r} is not served here"
        return ""


def _host_name(host: str, arg: str) -> str:
    name = host.strip().lower().strip("[]")
    if not name or any(c in name for c in "/ @?#"):
        raise ConfigError(f"{arg}: expected a host name or address, got {host!r}")
    return name


def _split_host_port(value: str) -> tuple[str, int | None]:
    value = value.strip().lower()
    if value.startswith("["):  # [::1]:8765
        end = value.find("]")
        name, rest = value[1:end], value[end + 1 :]
        port_text = rest[1:] if rest.startswith(":") else ""
    elif value.count(":") == 1:
        name, port_text = value.split(":")
    else:
        name, port_text = value, ""
    try:
        port = int(port_text) if port_text else None
    except ValueError:
        port = -1
    return name, port
