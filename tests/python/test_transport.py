"""imuq.transport.Transport at the end of a link: every byte the device sent before the link died is read, then one
LinkError says the link was lost -- over socket:// (pyserial raises at EOF from inside the read that follows the
last byte), straight and through a Session counting frames. (pyserial's socket:// close waits 0.3 s: few examples.)"""
from __future__ import annotations

import socket
import threading
from typing import List

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from imuq import protocol as P
from imuq.session import Session
from imuq.transport import LinkError, Transport


class OneShotDevice:
    """A TCP peer that, once the host side is open (pyserial's socket:// open discards what has arrived by then),
    sends its chunks and closes the connection."""

    def __init__(self, chunks: List[bytes]) -> None:
        self.chunks = chunks
        self.listener = socket.socket()
        self.listener.bind(("127.0.0.1", 0))
        self.listener.listen(1)
        self.url = f"socket://127.0.0.1:{self.listener.getsockname()[1]}"
        self.host_open = threading.Event()
        self.error: List[BaseException] = []
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self) -> None:
        try:
            conn, _ = self.listener.accept()
            with conn:
                if not self.host_open.wait(10):
                    raise TimeoutError("the host side never opened")
                for c in self.chunks:
                    conn.sendall(c)
        except BaseException as exc:  # reported by finish()
            self.error.append(exc)
        finally:
            self.listener.close()

    def finish(self) -> None:
        self.thread.join(10)
        assert not self.thread.is_alive() and not self.error, self.error


def read_to_the_end(t: Transport) -> bytes:
    got = bytearray()
    while True:
        try:
            got += t.read()
        except LinkError as exc:
            assert "lost" in str(exc) and "disconnected" in str(exc), exc
            return bytes(got)


chunks = st.lists(st.binary(min_size=1, max_size=300), min_size=1, max_size=8)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(chunks=chunks, backlog=st.booleans())
def test_every_byte_before_the_link_died_is_read(chunks: List[bytes], backlog: bool) -> None:
    dev = OneShotDevice(chunks)
    t = Transport(dev.url)
    try:
        dev.host_open.set()
        if backlog:  # all sent and closed before the first read (a host behind the device)
            dev.finish()
        got = read_to_the_end(t)
        dev.finish()
        assert got == b"".join(chunks)
        # the link stays dead: reading and writing say so
        for op in (t.read, lambda: t.write(b"\x00")):
            try:
                op()
            except LinkError:
                pass
            else:
                raise AssertionError("a dead link read or written without an error")
    finally:
        t.close()


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(n=st.integers(1, 60), lead=st.booleans(), backlog=st.booleans())
def test_a_session_counts_the_last_frame_before_the_link_died(n: int, lead: bool, backlog: bool) -> None:
    # a device's output ending with a whole frame (its delimiter the last byte), with or without the 0x00 a
    # firmware sends before its first frame: the session receives every frame, none lost
    wire = (b"\x00" if lead else b"") + b"".join(
        P.encode_message(P.RawSample(t_us=1000 * k, ax=k, gz=-k), k) for k in range(n))
    dev = OneShotDevice([wire])
    sess = Session(dev.url)
    try:
        dev.host_open.set()
        if backlog:
            dev.finish()
        raws = []
        try:
            for ev in sess.events(idle_timeout=10):
                if isinstance(ev, P.RawSample):
                    raws.append(ev.seq)
        except LinkError as exc:
            assert "lost" in str(exc)
        dev.finish()
        assert raws == list(range(n))
        assert sess.rx.stats.frames == n and sess.rx.stats.lost == 0 and sess.rx.decoder.pending == 0
    finally:
        sess.close()


def test_rate_meter_counts_device_time_and_restarts_on_a_reset() -> None:
    from imuq.session import RateMeter
    m = RateMeter(window_s=2.0)
    for i in range(301):  # 100 Hz of device time, whatever the arrival times were
        m.add(10.0 + i / 100.0)
    assert abs(m.rate() - 100.0) < 1e-9
    m.add(0.5)  # the device reset: its clock starts again
    assert m.rate() == 0.0
    m.add(0.51)
    assert abs(m.rate() - 100.0) < 1e-9
