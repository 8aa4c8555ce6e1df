"""A wrong or missing sensor is reported over the link (HELLO sensor id, a TEXT line, STATUS sensor code) and the
firmware keeps running and retrying: no hang, no crash."""
from __future__ import annotations

import pytest

import fwqemu
from conftest import image
from imuq import protocol as P


@pytest.mark.parametrize("board", ["qemu-m3", "qemu-m0"])
@pytest.mark.parametrize("name,sensor_id,code,text", [
    ("imuq-wrongchip", 0x70, P.SENSOR_WRONG_ID, "wrong chip: WHO_AM_I is 0x70"),
    ("imuq-nochip", 0x00, P.SENSOR_NO_RESPONSE, "no response at 0x68"),
])
def test_sensor_fault_reported(board, name, sensor_id, code, text):
    s = fwqemu.start(image(board, name), board)
    try:
        # boot report plus two retries (one per second of device time), then a QUERY still gets answered
        assert s.read_until(lambda fr: sum(f.type == P.FrameType.STATUS for f in fr) >= 3, 60)
        q = s.send(P.FrameType.QUERY)
        assert s.read_until(lambda fr: any(f.type == P.FrameType.ACK for f in fr), 30)
        msgs = fwqemu.messages(s.frames)
    finally:
        s.close()
    hello = msgs[0]
    assert isinstance(hello, P.Hello) and hello.sensor_id == sensor_id and hello.board == board
    texts = [m.text for m in msgs if isinstance(m, P.Text) and not m.text.startswith("qmc5883l:")]
    assert texts and all(text in t for t in texts), texts
    # the magnetometer's line: these images have none on the bus (SIM_MAG=0), and HELLO says so
    mag_lines = [m.text for m in msgs if isinstance(m, P.Text) and m.text.startswith("qmc5883l:")]
    assert len(mag_lines) == 1 and mag_lines[0].endswith(": 6-axis"), mag_lines
    assert hello.mag_chip == P.MAG_NONE
    status = [m for m in msgs if isinstance(m, P.Status)]
    assert all(st.sensor == code and st.samples == 0 for st in status)
    assert not any(isinstance(m, (P.RawSample, P.Orientation)) for m in msgs)
    ack = [m for m in msgs if isinstance(m, P.Ack)][0]
    assert ack.cmd_seq == q and ack.result == P.ACK_OK
