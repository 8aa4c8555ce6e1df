"""A device session: transport + protocol receiver; events with link statistics, protocol-mismatch detection,
reconnection, commands with acknowledgement."""
from __future__ import annotations

import re
import time
from dataclasses import dataclass, field
from typing import Iterator, List, Optional, Union

from . import protocol as P
from .errors import CliError
from .transport import LinkError, Transport

# no valid frame after this many bytes (or this long while bytes keep coming): not our protocol / wrong baud
MISMATCH_BYTES = 4096
MISMATCH_SECONDS = 3.0
# a device in text mode answers a command with a log line instead of an ACK frame (firmware/app/app.c send_ack)
TEXT_ACK = re.compile(rb"# ack 0x([0-9a-fA-F]{2}) result (\d+)\r?\n")
# with reconnect=True: try to reopen the port this often, give up (LinkError) after this long
RECONNECT_INTERVAL_S = 0.5
RECONNECT_GIVE_UP_S = 30.0


@dataclass
class LinkLost:
    """The link died (Session(reconnect=True) keeps trying to reopen it); message says how."""
    message: str


@dataclass
class Reconnected:
    """The link is back after down_s seconds; frames the device sent meanwhile show up as a sequence gap."""
    down_s: float
    count: int  # reconnections so far


Event = Union[P.Event, LinkLost, Reconnected]


class ProtocolMismatch(CliError):
    def __init__(self, message: str) -> None:
        super().__init__(message, status=4)


def describe_garbage(sample: bytes, url: str) -> str:
    """A one-line diagnosis of bytes that contain no valid imuq frame."""
    text = sample.replace(b"\r", b"\n")
    printable = sum(1 for b in sample if 32 <= b < 127 or b in (9, 10, 13))
    lines = [ln for ln in text.split(b"\n") if ln.strip()]
    if lines and sum(1 for ln in lines if ln.startswith((b"Q,", b"R,", b"#"))) >= max(1, len(lines) // 2):
        return (f"the device at {url} is in text mode (lines like {lines[0][:40].decode(errors='replace')!r}); "
                f"switch it to binary frames with: imuq send {url} text off")
    if sample and printable >= 0.9 * len(sample):
        first = lines[0][:40].decode(errors="replace") if lines else ""
        return (f"the device at {url} sends text that is not the imuq protocol ({first!r}): "
                f"a device speaking another protocol?")
    return (f"received {len(sample)} bytes from {url} but no valid imuq frame: wrong baud rate (try --baud) "
            f"or a device speaking another protocol")


@dataclass
class RateMeter:
    """Output rate over a sliding window of the frames' device timestamps (seconds): the rate the device produces,
    whatever the link's buffering or an emulator's speed does to arrival times. A timestamp going backwards (a
    device reset) restarts the window."""
    window_s: float = 2.0
    times: List[float] = field(default_factory=list)

    def add(self, t: float) -> None:
        if self.times and t < self.times[-1]:
            self.times.clear()
        self.times.append(t)
        cut = t - self.window_s
        while self.times and self.times[0] < cut:
            self.times.pop(0)

    def rate(self) -> float:
        if len(self.times) < 2:
            return 0.0
        span = self.times[-1] - self.times[0]
        return (len(self.times) - 1) / span if span > 0 else 0.0


class Session:
    """Reads the device: events() yields protocol events; send() writes commands (own sequence numbers)."""

    def __init__(self, url: str, baud: int = 921600, timeout: float = 0.1, reconnect: bool = False,
                 mismatch_bytes: int = MISMATCH_BYTES, mismatch_seconds: float = MISMATCH_SECONDS,
                 reconnect_give_up_s: float = RECONNECT_GIVE_UP_S) -> None:
        self.url = url
        self.transport = Transport(url, baud=baud, timeout=timeout)
        self.rx = P.Receiver()
        self.reconnect = reconnect
        self.reconnects = 0
        self.reconnect_give_up_s = reconnect_give_up_s
        self.down_since: Optional[float] = None  # the link is down (reconnect=True), since then
        self._down_message = ""
        self._next_try = 0.0
        self.mismatch_bytes = mismatch_bytes
        self.mismatch_seconds = mismatch_seconds
        self.tx_seq = 0
        self.started = time.monotonic()
        self.first_byte_at: Optional[float] = None
        self._sample = bytearray()
        self.rate = RateMeter()
        self._backlog: List[Event] = []
        self._check_mismatch = True
        self._tap: Optional[bytearray] = None  # command(): a copy of the bytes received, for text-mode ACK lines

    def close(self) -> None:
        self.transport.close()

    def __enter__(self) -> "Session":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ---- receiving ----
    def poll(self) -> List[Event]:
        """Reads what has arrived (waits at most the transport timeout) and returns the decoded events. With
        reconnect=True a dead link gives a LinkLost event, then reopening is tried every RECONNECT_INTERVAL_S
        (Reconnected when it is back; LinkError after reconnect_give_up_s)."""
        if self.down_since is not None:
            return self._try_reconnect()
        try:
            data = self.transport.read()
        except LinkError as exc:
            if not self.reconnect:
                raise
            self.down_since = time.monotonic()
            self._down_message = str(exc)
            self._next_try = self.down_since
            self.rx.decoder.reset()  # a frame cut by the link's death must not join the first bytes after it
            return [LinkLost(str(exc))]
        if not data:
            return []
        now = time.monotonic()
        if self.first_byte_at is None:
            self.first_byte_at = now
        if self._tap is not None:
            self._tap += data
        events = self.rx.feed(data)
        if self.rx.stats.echoes and self.rx.stats.frames == 0:
            raise ProtocolMismatch(f"{self.url} sends back the host's own commands and no device frame: a loop-back "
                                   f"(loop://, TX wired to RX), not a device")
        if self._check_mismatch and self.rx.link.frames == 0:
            if len(self._sample) < 512:
                self._sample += data[:512 - len(self._sample)]
            if self.rx.link.bytes >= self.mismatch_bytes or (
                    now - self.first_byte_at >= self.mismatch_seconds and self.rx.link.bytes >= 64):
                raise ProtocolMismatch(describe_garbage(bytes(self._sample), self.url))
        for ev in events:
            if isinstance(ev, P.Orientation):
                self.rate.add(ev.t_us / 1e6)
        return events

    def _try_reconnect(self) -> List[Event]:
        assert self.down_since is not None
        now = time.monotonic()
        if now < self._next_try:
            time.sleep(min(self.transport.timeout, self._next_try - now))
            return []
        try:
            self.transport.open()
        except LinkError as exc:
            if now - self.down_since >= self.reconnect_give_up_s:
                raise LinkError(f"{self._down_message}; could not reconnect within "
                                f"{self.reconnect_give_up_s:g} s: {exc}") from None
            self._next_try = now + RECONNECT_INTERVAL_S
            return []
        down_s, self.down_since = now - self.down_since, None
        self.reconnects += 1
        return [Reconnected(down_s, self.reconnects)]

    def events(self, duration: Optional[float] = None, idle_timeout: Optional[float] = 5.0) -> Iterator[Event]:
        """Events until duration seconds have passed (forever if None); LinkError after idle_timeout seconds
        without a byte (not counting the time the link is down while reconnecting)."""
        end = None if duration is None else time.monotonic() + duration
        backlog, self._backlog = self._backlog, []
        for ev in backlog:
            yield ev
        last_bytes, last_change = self.rx.link.bytes, time.monotonic()
        while end is None or time.monotonic() < end:
            for ev in self.poll():
                yield ev
            now = time.monotonic()
            if self.rx.link.bytes != last_bytes or self.down_since is not None:
                last_bytes, last_change = self.rx.link.bytes, now
            elif idle_timeout is not None and now - last_change > idle_timeout:
                hint = "" if self.rx.link.frames else " (is it an imuq device? right port?)"
                raise LinkError(f"no data from {self.url} for {idle_timeout:g} s{hint}; a stopped device "
                                f"starts again with: imuq send {self.url} start")

    # ---- commands ----
    def send(self, msg: P.Message) -> int:
        """Sends a command frame; returns its sequence number."""
        seq = self.tx_seq
        self.tx_seq = (self.tx_seq + 1) & 0xFFFF
        self.transport.write(P.encode_message(msg, seq))
        return seq

    def command(self, msg: P.Message, timeout: float = 2.0) -> P.Ack:
        """Sends a command and waits for its ACK (CliError if none arrives or the device refuses it). A device in
        text mode answers with an '# ack 0x<type> result <n>' line instead (no sequence number): accepted too, so
        e.g. SET_TEXT_MODE 0 works on a device streaming text."""
        # a 0x00 first: ends any partial frame the device may hold
        self.transport.write(b"\x00")
        seq = self.send(msg)
        end = time.monotonic() + timeout
        name = P.FrameType(msg.TYPE).name
        text = bytearray()
        self._tap, self._check_mismatch = text, False  # the ACK decides here, text or not
        try:
            while time.monotonic() < end:
                batch = self.poll()
                self._backlog += batch
                result = None
                for ev in batch:
                    if isinstance(ev, P.Ack) and ev.cmd_seq == seq and ev.cmd_type == msg.TYPE:
                        result = ev.result
                        break
                if result is None:
                    for m in TEXT_ACK.finditer(text):
                        if int(m.group(1), 16) == msg.TYPE:
                            result = int(m.group(2))
                            break
                    del text[:max(0, len(text) - 64)]  # keep a line split across reads
                if result is not None:
                    if result != P.ACK_OK:
                        raise CliError(f"device refused {name}: {P.ACK_NAMES.get(result, result)}")
                    return P.Ack(msg.TYPE, result, seq)
        finally:
            self._tap, self._check_mismatch = None, True
        raise CliError(f"no acknowledgement from {self.url} within {timeout:g} s for {name} "
                       f"(is it an imuq device, at the right baud rate?)")

    def wait_hello(self, timeout: float = 2.0) -> Optional[P.Hello]:
        """The device's HELLO: the one already received, else asks with QUERY."""
        if self.rx.hello is not None:
            return self.rx.hello
        self.transport.write(b"\x00")
        self.send(P.Query())
        end = time.monotonic() + timeout
        while time.monotonic() < end and self.rx.hello is None:
            self._backlog += self.poll()
        return self.rx.hello
