"""A ``--scheduler`` address that answers but is not a Dask scheduler
(an HTTP server, a peer sending garbage, one saying nothing) or is no address at all ends
in one line, exit status 2, within the probe's timeout. Servers listen on 127.0.0.1 only.

The real scheduler's case is tests/experiments/test_cluster.py (DaskPool probes it too).
"""

from __future__ import annotations

import contextlib
import http.server
import socket
import struct
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import pytest

pytest.importorskip("distributed")

from slipmj.cli import main  # noqa: E402
from slipmj.errors import InputError, UnavailableError  # noqa: E402
from slipmj.experiments import pool  # noqa: E402

FIG08 = Path(__file__).resolve().parents[2] / "experiments" / "fig08_mpi_pareto.yaml"
TIMEOUT = 1.0  # s, the probe's timeout in these tests


@contextmanager
def tcp_server(greeting: bytes | None) -> Iterator[str]:
    """A server on 127.0.0.1 that sends ``greeting`` to each connection (None: nothing,
    it waits until the client leaves), its address as ``tcp://127.0.0.1:PORT``."""
    listener = socket.create_server(("127.0.0.1", 0))
    listener.settimeout(0.2)
    stop = threading.Event()

    def serve():
        while not stop.is_set():
            try:
                conn, _ = listener.accept()
            except TimeoutError:
                continue
            with conn:
                if greeting is not None:
                    conn.sendall(greeting)
                conn.settimeout(5)
                with contextlib.suppress(OSError):
                    conn.recv(1024)  # until the client closes

    thread = threading.Thread(target=serve, daemon=True)
    thread.start()
    try:
        yield f"tcp://127.0.0.1:{listener.getsockname()[1]}"
    finally:
        stop.set()
        thread.join(5)
        listener.close()


@contextmanager
def http_server() -> Iterator[str]:
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), http.server.SimpleHTTPRequestHandler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        yield f"tcp://127.0.0.1:{server.server_address[1]}"
    finally:
        server.shutdown()
        server.server_close()


def dask_greeting(message: dict) -> bytes:
    """What a Dask server sends first, made with Dask's own framing functions."""
    import msgpack
    from distributed.protocol.utils import pack_frames

    body = pack_frames([msgpack.packb(message)])
    return struct.pack("Q", len(body)) + body


def probe(address: str) -> tuple[float, Exception]:
    t0 = time.monotonic()
    with pytest.raises((InputError, UnavailableError)) as err:
        pool.check_scheduler(address, timeout=TIMEOUT)
    return time.monotonic() - t0, err.value


def test_an_http_server_is_not_a_scheduler():
    with http_server() as address:
        seconds, err = probe(address)
    assert isinstance(err, UnavailableError) and "said nothing within 1 s" in str(err)
    assert seconds < TIMEOUT + 2, seconds


@pytest.mark.parametrize(
    "garbage",
    [
        b"\xff" * 64,  # read as Dask's length: 2^64 - 1 bytes (it tried to allocate 3 EiB)
        b"HTTP/1.0 200 OK\r\n\r\nhello",  # a server that talks first, in another protocol
        struct.pack("Q", 40) + b"\x00" * 40,  # a plausible length, then no frames
        dask_greeting({"hello": 1}),  # Dask's framing, not its handshake
    ],
)
def test_a_peer_sending_garbage_is_not_a_scheduler(garbage):
    with tcp_server(garbage) as address:
        seconds, err = probe(address)
    assert isinstance(err, UnavailableError), err
    assert "does not speak Dask's protocol" in str(err) and "\n" not in str(err)
    assert seconds < TIMEOUT + 2, seconds


def test_a_silent_peer_is_not_a_scheduler():
    with tcp_server(None) as address:
        seconds, err = probe(address)
    assert "said nothing within 1 s" in str(err) and seconds < TIMEOUT + 2


def test_a_peer_that_stops_mid_greeting_is_not_a_scheduler():
    with tcp_server(struct.pack("Q", 58) + b"\x01") as address:
        seconds, err = probe(address)
    assert "sent 9 byte(s), then nothing more, within 1 s" in str(err), err
    assert seconds < TIMEOUT + 2


def test_dask_s_greeting_is_accepted():
    # The bytes a real scheduler sends (captured from distributed 2026.11: compression,
    # python, pickle-protocol), framed by Dask's own pack_frames.
    hello = {"compression": None, "python": [3, 11, 7], "pickle-protocol": 5}
    with tcp_server(dask_greeting(hello)) as address:
        pool.check_scheduler(address, timeout=TIMEOUT)  # no error


@pytest.mark.parametrize(
    ("address", "words"),
    [
        ("bogus://x", "unknown protocol 'bogus'"),
        ("inproc://x", "unknown protocol 'inproc'"),
        ("tcp://127.0.0.1", "expected tcp://HOST:PORT"),
        ("tcp://127.0.0.1:99999", "expected tcp://HOST:PORT"),
        ("tcp://:8786", "expected tcp://HOST:PORT"),
    ],
)
def test_addresses_that_are_not_addresses(address, words):
    _, err = probe(address)
    assert isinstance(err, InputError) and words in str(err), err


def test_the_command_line_says_it_in_one_line(tmp_path, capsys):
    with tcp_server(b"\xff" * 64) as address:
        status = main(["run", str(FIG08), "--scheduler", address, "--out", str(tmp_path)])
    out, err = capsys.readouterr()
    assert status == 2 and out == "" and err.count("\n") == 1, err
    assert err.startswith(
        f"slipmj run: error: the Dask scheduler at {address} does not speak Dask's protocol"
    )
    status = main(["run", str(FIG08), "--scheduler", "bogus://x", "--out", str(tmp_path)])
    out, err = capsys.readouterr()
    assert status == 2 and err.count("\n") == 1 and "unknown protocol 'bogus'" in err, err
