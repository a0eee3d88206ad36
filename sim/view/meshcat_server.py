"""A meshcat server bound to one host (127.0.0.1 unless asked), for the live viewers.

meshcat's own ``meshcat.Visualizer()`` starts ``python -m meshcat.servers.zmqserver``, whose
web server listens on every interface (tornado's ``listen(port)`` without an address) while it
prints ``127.0.0.1``. :class:`MeshcatServer` starts this module instead: the same
``ZMQWebSocketBridge``, its web server (HTTP and the browser's websocket) listening on the
host given, its ZMQ socket (this process's commands) on 127.0.0.1 only, and it reports the
address the web server actually bound. Run as a program it prints ``zmq_url=...`` and
``web_url=...`` (or ``error=...``) and serves until it is terminated.
"""

from __future__ import annotations

import argparse
import atexit
import contextlib
import errno
import os
import subprocess
import sys
import threading

from twmm_wbc.errors import TwmmInputError

from ..hosts import LOCALHOST, url_host

#: seconds to wait for the server to say where it listens (then it is ended) [s]
START_TIMEOUT = 60.0


def _bound_host(server) -> str:
    """The address a tornado HTTPServer's first listening socket is bound to."""
    sock = next(iter(server._sockets.values()))
    return sock.getsockname()[0]


def _make_bridge(host: str):
    """A ``ZMQWebSocketBridge`` whose web server listens on ``host`` only."""
    from meshcat.servers.zmqserver import ZMQWebSocketBridge

    class Bridge(ZMQWebSocketBridge):
        """meshcat's bridge; ZMQ on 127.0.0.1 (its ``host``), the web server on ``web_host``."""

        def make_app(self):
            app = super().make_app()
            plain_listen = app.listen

            def listen(port, **kwargs):
                self.http_server = plain_listen(port, address=host, **kwargs)
                return self.http_server

            app.listen = listen
            return app

    return Bridge(host=LOCALHOST)


def serve(host: str) -> int:
    """Run the bridge on ``host`` and print where it listens (the program's body)."""
    try:
        bridge = _make_bridge(host)
    except Exception as exc:  # meshcat tries 100 ports before it gives up
        print(f"error=cannot listen on {host}: {exc}", flush=True)
        return 1
    bound = _bound_host(bridge.http_server)
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url=http://{url_host(bound)}:{bridge.fileserver_port}/static/", flush=True)
    with contextlib.suppress(KeyboardInterrupt):
        bridge.run()
    return 0


def server_command(host: str) -> list[str]:
    """The command that starts a server of this module listening on ``host``."""
    return [sys.executable, "-u", "-m", "twmm_wbc.sim.view.meshcat_server", "--host", host]


class MeshcatServer:
    """A meshcat server process listening on ``host``, and a visualizer connected to it.

    meshcat's own messages are kept off stdout (the caller prints :attr:`url`); if the server
    cannot start, what it said goes to stderr.

    Args:
        host: where its web server listens (checked with :func:`~twmm_wbc.sim.hosts.check_host` by
            the CLI).

    Attributes:
        proc: the server process; url: its page (the address it bound); zmq_url: where the
            visualizer sends its commands; vis: a ``meshcat.Visualizer`` connected to it.

    Raises:
        TwmmInputError: the server could not listen on ``host``.
        RuntimeError: the server process ended before it said where it listens.
    """

    def __init__(self, host: str = LOCALHOST):
        import meshcat

        self.proc = subprocess.Popen(server_command(host), stdin=subprocess.DEVNULL,
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                     start_new_session=True)  # fmt: skip
        atexit.register(self.close)
        # a server that has not said where it listens within START_TIMEOUT is ended: the read
        # below then meets the end of its output and reports it, instead of waiting forever
        timer = threading.Timer(START_TIMEOUT, self.proc.kill)
        timer.start()
        try:
            said = self._read_urls()
        finally:
            timer.cancel()
        self.zmq_url, self.url = said["zmq_url"], said["web_url"]
        with open(os.devnull, "w") as quiet, contextlib.redirect_stdout(quiet):
            self.vis = meshcat.Visualizer(zmq_url=self.zmq_url)

    def _read_urls(self) -> dict[str, str]:
        said: dict[str, str] = {}
        while "web_url" not in said:
            line = self.proc.stdout.readline().decode("utf-8", "replace").strip()
            if not line:
                if self.proc.poll() is not None:
                    err = self.proc.stderr.read().decode("utf-8", "replace")
                    sys.stderr.write(err)
                    raise RuntimeError(
                        f"the meshcat server ended (exit {self.proc.returncode}) before it said "
                        f"where it listens (it is given {START_TIMEOUT:g} s)"
                    )
                continue
            key, _, value = line.partition("=")
            if key == "error":
                self.close()
                raise TwmmInputError(f"--meshcat-host: {value}")
            said[key] = value
        return said

    def alive(self) -> bool:
        """Whether the server process is still running."""
        return self.proc.poll() is None

    def close(self) -> None:
        """Stop the server (idempotent)."""
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        for stream in (self.proc.stdout, self.proc.stderr):
            with contextlib.suppress(OSError):
                stream.close()


class ServedView:
    """What a live viewer shares: its :class:`MeshcatServer`, the visualizer and the URL.

    Args:
        host: where the server's web page listens.

    Attributes:
        server: the server; vis: its ``meshcat.Visualizer``; url: its page (the address bound).
    """

    def __init__(self, host: str = LOCALHOST):
        self.server = MeshcatServer(host)
        self.vis, self.url = self.server.vis, self.server.url

    def alive(self) -> bool:
        """Whether the meshcat server still runs (a browser can still connect)."""
        return self.server.alive()

    def close(self) -> None:
        """Stop the meshcat server this viewer started."""
        self.server.close()


def main(argv: list[str] | None = None) -> int:
    """``python -m twmm_wbc.sim.view.meshcat_server --host HOST``: serve until terminated."""
    p = argparse.ArgumentParser(description="a meshcat server listening on one host")
    p.add_argument("--host", default=LOCALHOST)
    args = p.parse_args(argv)
    try:
        return serve(args.host)
    except OSError as exc:
        if exc.errno in (errno.EADDRNOTAVAIL, errno.EACCES):
            print(f"error=cannot listen on {args.host}: {exc.strerror}", flush=True)
            return 1
        raise


if __name__ == "__main__":
    sys.exit(main())
