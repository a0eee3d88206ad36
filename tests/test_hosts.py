"""Where servers listen: the loopback default, a URL's host part, and the check of a host the
user names (resolves, and is an address of this machine), the error naming the option."""

from __future__ import annotations

import pytest

from twmm_wbc.errors import TwmmInputError
from twmm_wbc.sim.hosts import LOCALHOST, check_host, url_host


def test_the_default_is_this_machine_only():
    assert LOCALHOST == "127.0.0.1"
    assert check_host(LOCALHOST, "--x-host") == LOCALHOST


URLS = [
    ("127.0.0.1", "127.0.0.1"),
    ("::1", "[::1]"),
    ("[::1]", "[::1]"),
    ("localhost", "localhost"),
]


@pytest.mark.parametrize(("host", "shown"), URLS)
def test_url_host_brackets_an_ipv6_address(host, shown):
    assert url_host(host) == shown


@pytest.mark.parametrize(
    ("host", "needle"),
    [
        ("", "--x-host: give a host name or an IP address"),
        ("no-such-host.invalid", "--x-host: 'no-such-host.invalid' does not resolve"),
        ("192.0.2.7", "--x-host: cannot listen on '192.0.2.7': not an address of this machine"),
    ],
)
def test_a_host_that_cannot_serve_is_refused_naming_the_option(host, needle):
    with pytest.raises(TwmmInputError, match=needle.replace("(", r"\(")):
        check_host(host, "--x-host")
