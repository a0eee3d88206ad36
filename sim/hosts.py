"""Where the servers listen (meshcat, Dask's dashboard): this machine only unless the user
names another host, which is checked before anything starts."""

from __future__ import annotations

import contextlib
import socket

from twmm_wbc.errors import TwmmInputError

#: the host every server binds unless the user gives another: this machine only
LOCALHOST = "127.0.0.1"


def url_host(host: str) -> str:
    """``host`` as it goes into a URL (an IPv6 address in brackets)."""
    return f"[{host}]" if ":" in host and not host.startswith("[") else host


def check_host(host: str, option: str) -> str:
    """``host`` if a server can listen there, else an error naming ``option``.

    Args:
        host: a host name or an IP address (v4 or v6). option: what to call it in an error
            (the command-line option it came from).

    Returns:
        The host, unchanged.

    Raises:
        TwmmInputError: an empty name, a name that does not resolve, or an address that is
            not one of this machine's.
    """
    if not isinstance(host, str) or not host.strip():
        raise TwmmInputError(f"{option}: give a host name or an IP address (e.g. 127.0.0.1)")
    try:
        infos = socket.getaddrinfo(host, 0, type=socket.SOCK_STREAM, flags=socket.AI_PASSIVE)
    except (socket.gaierror, UnicodeError) as exc:
        reason = getattr(exc, "strerror", None) or str(exc)
        raise TwmmInputError(f"{option}: {host!r} does not resolve ({reason})") from None
    for family, kind, proto, _, addr in infos:
        with contextlib.suppress(OSError), socket.socket(family, kind, proto) as s:
            s.bind(addr)
            return host
    raise TwmmInputError(
        f"{option}: cannot listen on {host!r}: not an address of this machine "
        "(127.0.0.1 serves this machine only; 0.0.0.0 every interface)"
    )
