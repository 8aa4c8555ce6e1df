"""ROS 2 / Foxglove MCAP out and in (imuq convert, imuq log --mcap, imuq replay BAG.mcap): read back with mcap's
reader + mcap-ros2-support and with rosbags (an independent decoder), field for field against the CSV; the REP 103
frames by a known rotation; a valid MCAP (summary, chunk indexes); bad bags in one line."""
from __future__ import annotations

import math
from pathlib import Path
from typing import Dict, List

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from clirun import imuq, one_line_error
from devemu import DeviceEmulator
from imuq import mcapio
from imuq import protocol as P

def csv_rows(path: Path) -> np.ndarray:
    return np.array([[float(x) for x in ln.split(",")] for ln in path.read_text().splitlines()
                     if ln and not ln.startswith("#") and not ln[0].isalpha()])


def read_mcap(path: Path) -> Dict[str, List]:
    """Every decoded message per topic, by mcap's reader with mcap-ros2-support's decoder, in log-time order."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    out: Dict[str, List] = {}
    with open(path, "rb") as fh:
        for _, ch, msg, m in make_reader(fh, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
            out.setdefault(ch.topic, []).append((msg.log_time, m))
    return out


def read_rosbags(path: Path) -> Dict[str, List]:
    from rosbags.highlevel import AnyReader
    out: Dict[str, List] = {}
    with AnyReader([path]) as r:
        for c, t, raw in r.messages():
            out.setdefault(c.topic, []).append((t, r.deserialize(raw, c.msgtype)))
    return out


@pytest.fixture(scope="module")
def imu_files(tmp_path_factory: pytest.TempPathFactory) -> Dict[str, Path]:
    d = tmp_path_factory.mktemp("mcap")
    imu, truth = d / "imu.csv", d / "truth.csv"
    assert imuq("sim", "--profile", "drone", "--duration", "2", "--rate", "500", "-o", str(imu), "--truth",
                str(truth)).returncode == 0
    est, bag = d / "est.csv", d / "imu.mcap"
    assert imuq("replay", str(imu), "-o", str(est)).returncode == 0
    r = imuq("convert", str(imu), "-o", str(bag), "--frame-id", "board")
    assert r.returncode == 0, r.stderr
    assert "1000 samples" in r.stdout
    return {"imu": imu, "est": est, "bag": bag, "dir": d}


@pytest.mark.parametrize("reader", [read_mcap, read_rosbags], ids=["mcap-ros2", "rosbags"])
def test_imu_messages_equal_the_csv_field_for_field(imu_files: Dict[str, Path], reader) -> None:
    imu, est = csv_rows(imu_files["imu"]), csv_rows(imu_files["est"])
    msgs = reader(imu_files["bag"])
    assert set(msgs) == {"/imu/data", "/imu/pose", "/tf"}
    data = msgs["/imu/data"]
    assert len(data) == len(imu) == 1000
    for k, (log_time, m) in enumerate(data):
        t_ns = int(round(imu[k, 0] * 1e6)) * 1000
        assert log_time == t_ns
        assert m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec == t_ns
        assert m.header.frame_id == "board"
        q = m.orientation
        assert max(abs(a - b) for a, b in zip((q.w, q.x, q.y, q.z), est[k, 1:])) <= 1e-9
        assert (m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z) == tuple(imu[k, 1:4])
        assert (m.linear_acceleration.x, m.linear_acceleration.y, m.linear_acceleration.z) == tuple(imu[k, 4:7])
        for cov in (m.orientation_covariance, m.angular_velocity_covariance, m.linear_acceleration_covariance):
            assert list(cov) == [0.0] * 9  # known to be unknown: the filter keeps no attitude covariance
    poses, tfs = msgs["/imu/pose"], msgs["/tf"]
    assert len(poses) == len(tfs) == 1000
    for k in (0, 499, 999):
        p = poses[k][1]
        assert p.frame_id == "world"
        o = p.pose.orientation
        assert max(abs(a - b) for a, b in zip((o.w, o.x, o.y, o.z), est[k, 1:])) <= 1e-9
        tr = tfs[k][1].transforms[0]
        assert (tr.header.frame_id, tr.child_frame_id) == ("world", "board")
        assert (tr.transform.rotation.w, tr.transform.rotation.x) == (o.w, o.x)


def test_the_file_is_valid_mcap_with_summary_and_chunk_indexes(imu_files: Dict[str, Path]) -> None:
    from mcap.reader import make_reader
    from mcap.stream_reader import StreamReader
    from mcap.records import ChunkIndex, DataEnd, Footer, MessageIndex
    with open(imu_files["bag"], "rb") as fh:
        rd = make_reader(fh)
        header, s = rd.get_header(), rd.get_summary()
    assert header.profile == "ros2"
    assert s is not None and s.statistics.message_count == 3000
    assert s.statistics.channel_message_counts == {1: 1000, 2: 1000, 3: 1000}
    assert {sch.name for sch in s.schemas.values()} == {mcapio.IMU_TYPE, mcapio.POSE_TYPE, mcapio.TF_TYPE}
    assert {sch.encoding for sch in s.schemas.values()} == {"ros2msg"}
    assert {c.message_encoding for c in s.channels.values()} == {"cdr"}
    assert s.chunk_indexes and all(ci.compression == "zstd" for ci in s.chunk_indexes)
    assert sum(len(ci.message_index_offsets) for ci in s.chunk_indexes) >= 3
    # every record in order, with the CRCs checked, up to the footer
    kinds = [type(r) for r in StreamReader(str(imu_files["bag"]), validate_crcs=True).records]
    assert kinds[-1] is Footer and DataEnd in kinds and ChunkIndex in kinds and MessageIndex in kinds


def test_replaying_the_bag_gives_the_replay_of_the_csv(imu_files: Dict[str, Path]) -> None:
    out = imu_files["dir"] / "from_bag.csv"
    r = imuq("replay", str(imu_files["bag"]), "-o", str(out))
    assert r.returncode == 0, r.stderr
    assert "IMU from /imu/data: 1000 messages" in r.stderr
    np.testing.assert_array_equal(csv_rows(out), csv_rows(imu_files["est"]))


def test_a_known_roll_is_a_positive_rotation_about_x_in_flu(tmp_path: Path) -> None:
    """REP 103: body FLU, earth ENU. 90 deg/s about +x (FLU, right side up) for 1 s, gyro integration only: the
    Imu orientation is +90 deg about x, and a yaw likewise about +z (counter-clockwise from above)."""
    for axis, k in (("1,0,0", 1), ("0,0,1", 3)):
        imu, truth, bag = tmp_path / f"i{k}.csv", tmp_path / f"t{k}.csv", tmp_path / f"b{k}.mcap"
        assert imuq("sim", "--profile", "constant", "--param", f"axis={axis}", "--param", "rate_dps=90",
                    "--no-noise", "--duration", "1.001", "--rate", "1000", "-o", str(imu), "--truth",
                    str(truth)).returncode == 0
        est = tmp_path / f"e{k}.csv"
        assert imuq("replay", str(imu), "-o", str(est), "--mode", "gyro", "--arith", "f32").returncode == 0
        assert imuq("convert", str(est), "--imu", str(imu), "-o", str(bag)).returncode == 0
        for reader in (read_mcap, read_rosbags):
            last = reader(bag)["/imu/data"][-1][1]
            q = np.array([last.orientation.w, last.orientation.x, last.orientation.y, last.orientation.z])
            want = np.zeros(4)
            want[0], want[k] = math.cos(math.radians(45)), math.sin(math.radians(45))
            np.testing.assert_allclose(q * np.sign(q[0]), want, atol=2e-4)
            rate = [last.angular_velocity.x, last.angular_velocity.y, last.angular_velocity.z]
            assert rate[k - 1] == pytest.approx(math.radians(90), rel=1e-9)


def test_orientation_only_csv_marks_rates_as_not_provided(imu_files: Dict[str, Path]) -> None:
    bag = imu_files["dir"] / "est.mcap"
    r = imuq("convert", str(imu_files["est"]), "-o", str(bag))
    assert r.returncode == 0 and "orientation only" in r.stdout
    m = read_rosbags(bag)["/imu/data"][5][1]
    assert m.angular_velocity_covariance[0] == -1.0 and m.linear_acceleration_covariance[0] == -1.0
    assert m.orientation_covariance[0] == 0.0
    # and such a bag cannot be replayed: it has no IMU samples
    line = one_line_error(imuq("replay", str(bag), "-o", str(imu_files["dir"] / "x.csv")))
    assert "message 1 has no angular velocity (its covariance[0] is -1)" in line


@settings(max_examples=25, deadline=None)
@given(st.lists(st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1),
                          st.floats(-1e4, 1e4), st.floats(-1e4, 1e4), st.floats(-1e4, 1e4)),
                min_size=1, max_size=20))
def test_writer_round_trips_any_values(tmp_path_factory: pytest.TempPathFactory, vals: list) -> None:
    path = tmp_path_factory.mktemp("rt") / "x.mcap"
    with mcapio.McapImuWriter(path) as w:
        for i, v in enumerate(vals):
            w.write(i * 1_000_000 + 7, v[:4], v[4:], v[4:][::-1])
    got = read_mcap(path)["/imu/data"]
    for i, (t, m) in enumerate(got):
        v = vals[i]
        assert t == i * 1_000_000 + 7
        assert (m.orientation.w, m.orientation.x, m.orientation.y, m.orientation.z) == tuple(v[:4])
        assert (m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z) == tuple(v[4:])
        assert (m.linear_acceleration.x, m.linear_acceleration.y, m.linear_acceleration.z) == tuple(v[4:][::-1])


# ---- bad bags: one line, exit 2, nothing written -------------------------------------------------------------
def test_bad_bags_give_one_line_and_no_output(imu_files: Dict[str, Path]) -> None:
    d = imu_files["dir"]
    data = imu_files["bag"].read_bytes()
    cases = {}
    cases["truncated"] = d / "truncated.mcap"
    cases["truncated"].write_bytes(data[: len(data) // 2])
    corrupt = bytearray(data)
    for i in range(400, 4000, 7):
        corrupt[i] ^= 0x5A
    cases["corrupt"] = d / "corrupt.mcap"
    cases["corrupt"].write_bytes(bytes(corrupt))
    back = d / "backwards.mcap"
    with mcapio.McapImuWriter(back) as w:
        for t in (1_000_000, 2_000_000, 1_500_000):
            w.write(t * 1000, (1, 0, 0, 0), (0, 0, 0), (0, 0, 9.8))
    cases["backwards"] = back
    no_imu = d / "no_imu.mcap"
    from mcap.writer import Writer
    with open(no_imu, "wb") as fh:
        w = Writer(fh)
        w.start()
        c = w.register_channel("/chatter", "json", w.register_schema("x", "jsonschema", b"{}"))
        w.add_message(c, 0, b"{}", 0)
        w.finish()
    cases["no_imu"] = no_imu
    expect = {"truncated": "truncated MCAP: it does not end with the format's closing magic", "corrupt": "damaged MCAP",
              "backwards": "/imu/data message 3: header.stamp 1.500000 s does not come after the previous "
                           "message's (earlier)", "no_imu": "no sensor_msgs/msg/Imu topic in this MCAP"}
    for name, path in cases.items():
        out = d / f"{name}.csv"
        line = one_line_error(imuq("replay", str(path), "-o", str(out)))
        assert str(path) in line and expect[name] in line, (name, line)
        assert not out.exists(), name


def test_two_imu_topics_need_topic(tmp_path: Path) -> None:
    bag = tmp_path / "two.mcap"
    with mcapio.McapImuWriter(bag) as w:
        w.write(1000, (1, 0, 0, 0), (0, 0, 0), (0, 0, 9.8))
        w.w.write_message("/imu2", w.imu, {"header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": "x"},
                                           "orientation": {"x": 0, "y": 0, "z": 0, "w": 1},
                                           "orientation_covariance": [0.0] * 9,
                                           "angular_velocity": {"x": 0, "y": 0, "z": 0},
                                           "angular_velocity_covariance": [0.0] * 9,
                                           "linear_acceleration": {"x": 0, "y": 0, "z": 9.8},
                                           "linear_acceleration_covariance": [0.0] * 9}, log_time=2000)
        w.write(3000, (1, 0, 0, 0), (0, 0, 0), (0, 0, 9.8))
    out = tmp_path / "o.csv"
    line = one_line_error(imuq("replay", str(bag), "-o", str(out)))
    assert "2 sensor_msgs/msg/Imu topics (/imu/data, /imu2): choose one with --topic" in line
    assert "no sensor_msgs/msg/Imu topic '/nope'" in one_line_error(imuq("replay", str(bag), "-o", str(out),
                                                                         "--topic", "/nope"))
    r = imuq("replay", str(bag), "-o", str(out), "--topic", "/imu/data")
    assert r.returncode == 0 and len(csv_rows(out)) == 2


def test_convert_refuses_what_it_cannot_convert(tmp_path: Path) -> None:
    other = tmp_path / "other.csv"
    other.write_text("a,b\n1,2\n")
    out = tmp_path / "o.mcap"
    assert "neither an IMU CSV" in one_line_error(imuq("convert", str(other), "-o", str(out)))
    ned = tmp_path / "ned.csv"
    ned.write_text("# frame: ned: x\nt,qw,qx,qy,qz\n0,1,0,0,0\n")
    assert "in frame ned" in one_line_error(imuq("convert", str(ned), "-o", str(out)))
    bad = tmp_path / "bad.csv"
    bad.write_text("t,qw,qx,qy,qz\n0,1,0,0,0\n0.001,0,0,0,0\n")
    assert "bad.csv:3: not a finite, non-zero quaternion" in one_line_error(imuq("convert", str(bad), "-o",
                                                                                 str(out)))
    assert not out.exists()
    assert "--frame-id must be a non-empty name" in one_line_error(imuq("convert", str(bad), "-o", str(out),
                                                                        "--frame-id", "a b"))


def test_log_mcap_writes_the_session_with_raw_rates(tmp_path: Path) -> None:
    out, bag = tmp_path / "flight.csv", tmp_path / "flight.mcap"
    with DeviceEmulator(rate_hz=200, mask=P.SEL_ORIENTATION | P.SEL_RAW, hold_until_host=True) as emu:
        r = imuq("log", emu.path, "-o", str(out), "--raw", "--duration", "1", "--mcap", str(bag))
    assert r.returncode == 0, r.stderr
    assert f"samples to {bag}" in r.stderr
    rows = csv_rows(out)
    raw = csv_rows(out.with_name("flight.raw.csv"))
    msgs = read_rosbags(bag)["/imu/data"]
    assert len(msgs) == len(rows) > 50
    by_t = {int(round(x[0] * 1e6)): x for x in raw}
    with_rates = 0
    for (t, m), row in zip(msgs, rows):
        assert t == int(round(row[0] * 1e6)) * 1000
        assert (m.orientation.w, m.orientation.x, m.orientation.y, m.orientation.z) == tuple(row[1:5])
        rr = by_t.get(t // 1000)
        if rr is not None:
            with_rates += 1
            assert (m.angular_velocity.x, m.linear_acceleration.z) == (rr[1], rr[6])
        else:
            assert m.angular_velocity_covariance[0] == -1.0
    assert with_rates >= len(msgs) - 2


def test_log_mcap_refuses_append_before_the_link_opens(tmp_path: Path) -> None:
    out = tmp_path / "f.csv"
    line = one_line_error(imuq("log", "/dev/does-not-exist", "-o", str(out), "--append", "--mcap",
                               str(tmp_path / "f.mcap")))
    assert "--mcap with --append" in line
