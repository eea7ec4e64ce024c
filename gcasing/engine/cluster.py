"""The Dask scheduler of ``gcasing sweep --cluster ADDRESS`` (or ``GCASING_CLUSTER``):
its address checked, then connected to, within :data:`CONNECT_SECONDS`.

An address is one of (``docs/sweeps.md``):

- ``tcp://HOST:PORT`` (or ``HOST:PORT``, Dask's default protocol), ``tls://HOST:PORT``
  (TLS, with the client's certificate files in Dask's configuration,
  ``distributed.comm.tls.*``): HOST a host name, an IPv4 address or an IPv6 address in
  brackets (``[::1]``), PORT a number from 1 to 65535;
- ``inproc://…``: a scheduler started in the same Python process (the library's
  ``LocalCluster(processes=False)``; a command never finds one).

Everything that can be checked without the scheduler is checked first (the address,
TLS credentials, a TCP connection to the host and port, which a closed port refuses at
once); a problem is one :class:`ClusterError` line naming the address, and a client
that failed half-way is closed before the error is raised, so nothing is left to fail
again at interpreter exit.
"""

from __future__ import annotations

import contextlib
import ipaddress
import re
import socket
import threading
import time
from dataclasses import dataclass
from typing import Any

from gcasing.errors import GcasingError

__all__ = ["CONNECT_SECONDS", "SCHEMES", "Address", "ClusterError", "connect", "parse_address"]

CONNECT_SECONDS = 10.0
"""The longest a connection to a scheduler is tried for, in all."""

SCHEMES = ("tcp", "tls", "inproc")
"""The protocols gcasing connects over."""

_LONGEST = 300  # characters of an address
_LABEL = re.compile(r"^(?!-)[A-Za-z0-9-]{1,63}(?<!-)$")  # a host name's label (RFC 1123)


class ClusterError(GcasingError):
    """A cluster address is malformed, or its scheduler cannot be reached."""


@dataclass(frozen=True)
class Address:
    """A checked scheduler address: ``scheme``, ``host`` and ``port`` (``None`` for
    ``inproc``, whose ``host`` is the rest of the address), and ``text``, the address as
    given to Dask."""

    scheme: str
    host: str
    port: int | None
    text: str


def _shown(address: str) -> str:
    from gcasing.text import shown

    return shown(address, limit=100)


def _bad(address: str, problem: str) -> ClusterError:
    return ClusterError(f"--cluster {_shown(address)}: {problem}")


def parse_address(address: str) -> Address:
    """The scheme, host and port of ``address`` (see the module's docstring), or a
    one-line :class:`ClusterError` saying what is wrong.

    >>> parse_address("tcp://127.0.0.1:8786")
    Address(scheme='tcp', host='127.0.0.1', port=8786, text='tcp://127.0.0.1:8786')
    >>> parse_address("scheduler:8786").text
    'tcp://scheduler:8786'
    >>> parse_address("garbage")
    Traceback (most recent call last):
    gcasing.engine.cluster.ClusterError: --cluster garbage: expected tcp://HOST:PORT,
    tls://HOST:PORT or inproc://ADDRESS (a host and a port)
    """
    expected = "expected tcp://HOST:PORT, tls://HOST:PORT or inproc://ADDRESS"
    if len(address) > _LONGEST or not address.isascii() or not address.isprintable():
        raise _bad(address, f"{expected} (printable ASCII, at most {_LONGEST} characters)")
    if any(ch.isspace() for ch in address):
        raise _bad(address, f"{expected}, without spaces")
    scheme, sep, rest = address.partition("://")
    if not sep:
        scheme, rest = "tcp", address
    scheme = scheme.lower()
    if scheme not in SCHEMES:
        raise _bad(address, f"unknown protocol {scheme!r}: {expected}")
    if scheme == "inproc":
        if not rest:
            raise _bad(address, expected)
        return Address(scheme, rest, None, f"inproc://{rest}")
    host, colon, port = rest.rpartition(":")
    if not colon or not host:
        raise _bad(address, f"{expected} (a host and a port)")
    if not (port.isdigit() and 1 <= int(port) <= 65535):
        raise _bad(address, f"the port {port!r} is not a number from 1 to 65535")
    if not _host(host):
        raise _bad(address, f"{host!r} is not a host name, an IPv4 address or an [IPv6] address")
    return Address(scheme, host.strip("[]"), int(port), f"{scheme}://{host}:{int(port)}")


def _host(host: str) -> bool:
    if host.startswith("[") and host.endswith("]"):
        try:
            ipaddress.IPv6Address(host[1:-1])
        except ValueError:
            return False
        return True
    labels = host.removesuffix(".").split(".")
    return len(host) <= 253 and all(_LABEL.match(label) for label in labels)


def connect(address: str, *, timeout: float = CONNECT_SECONDS) -> Any:
    """A ``dask.distributed.Client`` of the scheduler at ``address``, not made the
    process's default; Dask is imported here (the optional extra ``gcasing[cluster]``).
    Any failure is one :class:`ClusterError` line, within ``timeout`` seconds."""
    try:
        from distributed import Client
    except ImportError:
        raise _bad(
            address, "dask.distributed is not installed: install 'gcasing[cluster]'"
        ) from None
    checked = parse_address(address)
    deadline = time.monotonic() + timeout
    _check_reachable(checked, address, timeout)
    made: list[Any] = []

    class _Client(Client):
        """A client remembered as soon as it exists, so that one whose start fails is
        closed here, not by its ``__del__`` at interpreter exit (which waits 20 s for
        a stopped event loop, then prints a traceback)."""

        def __init__(self, *args: Any, **kwargs: Any) -> None:
            made.append(self)
            super().__init__(*args, **kwargs)  # type: ignore[no-untyped-call]

    # In a thread of its own, waited for until the deadline: Dask bounds the TCP
    # connection by its timeout, not the handshake that follows (a port that accepts and
    # stays silent would hold the command for ever).
    outcome: dict[str, Any] = {}

    def start() -> None:
        try:
            outcome["client"] = _Client(
                checked.text, timeout=max(1.0, deadline - time.monotonic()), set_as_default=False
            )
        except Exception as exc:
            outcome["error"] = exc

    thread = threading.Thread(target=start, name="gcasing-cluster-connect", daemon=True)
    thread.start()
    thread.join(max(0.0, deadline - time.monotonic()))
    if "client" in outcome:
        return outcome["client"]
    if "error" in outcome:
        problem = f"cannot connect to a Dask scheduler ({_reason(outcome['error'])})"
    else:  # still waiting: what it says once closed is not the reason
        problem = f"no answer from a Dask scheduler within {timeout:g} s"
    for client in made:
        with contextlib.suppress(Exception):  # closing what never opened
            client.close(timeout=2)
    raise _bad(address, problem)


def _reason(exc: BaseException) -> str:
    from gcasing.text import shown

    return shown(str(exc) or type(exc).__name__, limit=200)


def _check_reachable(checked: Address, address: str, timeout: float) -> None:
    """What can be known before Dask connects: a TLS client's credentials, an inproc
    scheduler of this process, a TCP connection to the host and port."""
    if checked.scheme == "tls":
        import dask.config
        from distributed.security import Security

        security = Security()  # type: ignore[no-untyped-call]
        context = security.get_connection_args("client").get("ssl_context")  # type: ignore[no-untyped-call]
        if context is None and not dask.config.get("distributed.client.security-loader", None):
            raise _bad(
                address,
                "tls:// needs the client's TLS files in Dask's configuration "
                "(distributed.comm.tls.ca-file, distributed.comm.tls.client.cert and .key)",
            )
    if checked.scheme == "inproc":
        from distributed.comm.inproc import global_manager

        try:
            found = global_manager.get_listener_for(checked.host)  # type: ignore[no-untyped-call]
        except ValueError:
            found = None
        if found is None:
            raise _bad(
                address,
                "no scheduler of this process at that address (inproc:// is for a "
                "scheduler in the same Python process)",
            )
        return
    assert checked.port is not None
    try:
        with socket.create_connection((checked.host, checked.port), timeout=timeout):
            pass
    except socket.gaierror as exc:
        raise _bad(address, f"cannot resolve the host {checked.host!r} ({exc.strerror})") from None
    except TimeoutError:
        raise _bad(address, f"no answer from {checked.host} within {timeout:g} s") from None
    except OSError as exc:
        raise _bad(address, f"cannot connect to {checked.host} ({exc.strerror or exc})") from None
