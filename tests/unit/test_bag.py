"""bag.py without ROS: writer/reader round trip (mcap and rosbags' AnyReader), stamps as bag time,
metadata.yaml, a truncated bag read up to its last chunk and recovered, foreign files refused with
a clear error by iesp-bag (exit 2, no traceback), CSV export."""
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from iesp_tools import bag as B
from iesp_tools.bag_cli import main as cli

ROOT = Path(__file__).resolve().parents[2]
SRC = ROOT / "src" / "iesp_vehicle_sim"
TOPICS = {"/clock": "rosgraph_msgs/msg/Clock", "/vehicle/wheel_speeds": "iesp_msgs/msg/WheelSpeeds",
          "/scenario/events": "iesp_msgs/msg/ScenarioEvents"}


def write_bag(path, n=1000, chunk_size=4096, close=True, scenario_file=None):
    ts = B.typestore()
    T = ts.types
    w = B.BagWriter(path, TOPICS, chunk_size=chunk_size, scenario_file=scenario_file)
    w.write("/scenario/events", ts.serialize_cdr(T["iesp_msgs/msg/ScenarioEvents"](
        header=T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](sec=0, nanosec=0), frame_id=""),
        events=[T["iesp_msgs/msg/ScenarioEvent"](
            type="burst", trigger=0, at=6.0, wheels=np.array([False, False, False, True]),
            names=["deflation_duration", "mu_long_burst", "mu_trasv_burst"], values=np.array([3.0, 0.05, 0.05]))]),
        "iesp_msgs/msg/ScenarioEvents"))
    for k in range(n):
        t = T["builtin_interfaces/msg/Time"](sec=k // 200, nanosec=(k % 200) * 5_000_000)
        w.write("/clock", ts.serialize_cdr(T["rosgraph_msgs/msg/Clock"](clock=t), "rosgraph_msgs/msg/Clock"))
        w.write("/vehicle/wheel_speeds", ts.serialize_cdr(T["iesp_msgs/msg/WheelSpeeds"](
            header=T["std_msgs/msg/Header"](stamp=t, frame_id="base_link"), omega=np.array([1.0, 2.0, 3.0, k])),
            "iesp_msgs/msg/WheelSpeeds"))
    if close:
        w.close()
    return w


def test_round_trip_with_both_readers_and_rosbag2_metadata(tmp_path):
    write_bag(tmp_path / "b")
    bag = B.open_bag(tmp_path / "b")
    assert bag.complete and bag.counts == {"/clock": 1000, "/vehicle/wheel_speeds": 1000, "/scenario/events": 1}
    assert bag.compression == "zstd" and bag.chunks > 5
    ws = [m for m in bag.messages(["/vehicle/wheel_speeds"])]
    assert [m.log_time for m in ws] == [k * 5_000_000 for k in range(1000)]   # bag time = header stamp
    assert ws[-1].decode().omega[3] == 999.0
    any_ = B.read_rosbags(tmp_path / "b")
    assert sorted((t, ts, raw) for t, _, ts, raw in any_) == sorted((m.topic, m.log_time, m.raw) for m in bag.messages())
    meta = yaml.safe_load((tmp_path / "b" / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["version"] == 9 and meta["storage_identifier"] == "mcap" and meta["message_count"] == 2001
    assert meta["relative_file_paths"] == ["b_0.mcap"] and meta["duration"]["nanoseconds"] == 999 * 5_000_000
    qos = {t["topic_metadata"]["name"]: t["topic_metadata"]["offered_qos_profiles"][0]["durability"]
           for t in meta["topics_with_message_count"]}
    assert qos == {"/clock": "volatile", "/vehicle/wheel_speeds": "volatile", "/scenario/events": "transient_local"}


def test_an_existing_bag_is_never_overwritten(tmp_path):
    (tmp_path / "b").mkdir()
    with pytest.raises(B.BagError, match="exists already"):
        B.BagWriter(tmp_path / "b", TOPICS)


def test_an_unclosed_bag_is_read_up_to_its_last_chunk_and_recovered(tmp_path):
    w = write_bag(tmp_path / "b", close=False)   # as after SIGKILL: chunks on disk, no summary, no metadata.yaml
    with pytest.raises(B.BagError, match=r"incomplete bag: .* are readable \(--partial"):
        B.open_bag(tmp_path / "b")
    part = B.open_bag(tmp_path / "b", partial=True)
    n = part.counts["/vehicle/wheel_speeds"]
    assert 900 < n < 1000 and part.counts["/clock"] in (n, n + 1)
    assert [m.log_time for m in part.messages(["/vehicle/wheel_speeds"])] == [k * 5_000_000 for k in range(n)]
    del w
    rec = B.recover(tmp_path / "b", tmp_path / "r")
    assert rec.complete and rec.counts == part.counts


def test_a_cut_file_is_read_up_to_the_cut(tmp_path):
    write_bag(tmp_path / "b")
    f = tmp_path / "b" / "b_0.mcap"
    data = f.read_bytes()
    f.write_bytes(data[: len(data) // 2])
    part = B.open_bag(tmp_path / "b", partial=True)
    assert 0 < part.counts["/clock"] < 1000 and not part.complete


@pytest.mark.parametrize("content", [b"", b"hello, this is not a bag at all\n" * 10, b"\x89MCAP0\r\n\x01\x02"])
def test_iesp_bag_refuses_a_foreign_or_truncated_file_with_a_clear_error(tmp_path, content):
    f = tmp_path / "x.mcap"
    f.write_bytes(content)
    r = subprocess.run([sys.executable, "-m", "iesp_tools.bag_cli", "info", str(f)], capture_output=True, text=True,
                       env={**os.environ, "PYTHONPATH": f"{SRC}{os.pathsep}{os.environ.get('PYTHONPATH', '')}"}, timeout=120)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert r.stderr.startswith(f"iesp-bag: error: {f}") or r.stderr.startswith(f"iesp-bag: error: {tmp_path}"), r.stderr
    assert ("not an MCAP file" in r.stderr) or ("incomplete bag" in r.stderr), r.stderr


def test_iesp_bag_on_a_missing_path_and_a_directory_without_mcap(tmp_path, capsys):
    assert cli(["info", str(tmp_path / "nope")]) == 2
    assert "no such file or directory" in capsys.readouterr().err
    assert cli(["metrics", str(tmp_path)]) == 2
    assert "no .mcap file" in capsys.readouterr().err


def test_info_and_export(tmp_path, capsys):
    write_bag(tmp_path / "b", n=10)
    assert cli(["info", str(tmp_path / "b")]) == 0
    out = capsys.readouterr().out
    assert "Topic: /vehicle/wheel_speeds" in out and "Count: 10" in out and "Complete:          yes" in out
    assert cli(["export", str(tmp_path / "b"), "--topic", "/vehicle/wheel_speeds", "--fields", "omega,header.stamp"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == "t,omega[0],omega[1],omega[2],omega[3],header.stamp" and len(lines) == 11
    assert lines[-1].split(",")[4] == "9.0"
    assert cli(["export", str(tmp_path / "b"), "--topic", "/vehicle/wheel_speeds", "--fields", "beta"]) == 2
    assert "has no field 'beta' (fields: header.stamp.sec" in capsys.readouterr().err
    assert cli(["metrics", str(tmp_path / "b")]) == 2
    assert "no /scenario/trajectory message" in capsys.readouterr().err


@pytest.mark.parametrize("case", ["billion_laughs", "too_many_aliases", "recursive_alias", "five_megabyte_value"])
def test_a_hostile_embedded_scenario_gets_the_yaml_limits_of_a_file(tmp_path, case):
    from hostile_scenarios import CASES
    content, expected = CASES[case]
    sc = tmp_path / "s.yaml"
    sc.write_text(content)
    write_bag(tmp_path / "b", n=10, scenario_file=sc)
    where = f"{tmp_path / 'b'} (scenario {sc}): metadata 'iesp_scenario' field 'yaml'"
    with pytest.raises(B.BagError) as e:
        B.bag_scenario(B.open_bag(tmp_path / "b"))
    for part in expected:
        assert part.format(file=where) in str(e.value), str(e.value)
    assert len(str(e.value)) < 400


def test_a_hostile_metadata_yaml_is_refused_naming_it(tmp_path):
    from hostile_scenarios import laughs
    write_bag(tmp_path / "b", n=10)
    meta = tmp_path / "b" / "metadata.yaml"
    meta.write_text(laughs(9))
    with pytest.raises(B.BagError, match=rf"^{meta}: refused: its aliases expand to \d+ nodes"):
        B.open_bag(tmp_path / "b")
    meta.write_text("rosbag2_bagfile_information: {storage_identifier: sqlite3, relative_file_paths: [b_0.mcap]}\n")
    with pytest.raises(B.BagError, match=rf"^{meta}: storage 'sqlite3' is not mcap"):
        B.open_bag(tmp_path / "b")
    meta.write_text("[1, 2]\n")
    with pytest.raises(B.BagError, match=rf"^{meta}: the top level must be a mapping, not list"):
        B.open_bag(tmp_path / "b")


def _flip(path, offset, n=16):
    data = bytearray(path.read_bytes())
    for i in range(offset, offset + n):
        data[i] ^= 0xFF
    path.write_bytes(bytes(data))


def _chunk_indexes(mcap_path):
    from mcap.reader import make_reader
    with open(mcap_path, "rb") as f:
        return sorted(make_reader(f).get_summary().chunk_indexes, key=lambda c: c.chunk_start_offset)


def test_a_damaged_chunk_is_named_with_its_time_range_and_never_read_as_good_data(tmp_path, capsys):
    """Issue 21, item 6: 16 bytes flipped inside the middle chunk's data: open_bag refuses the bag
    naming the chunk and its bag-time range, `info` says Complete: NO, the CLI exits non-zero; with
    partial the other chunks are read and the damaged one is left out."""
    w = write_bag(tmp_path / "b", n=1000, chunk_size=4096)
    good = B.open_bag(tmp_path / "b")
    assert good.complete and B.verify_crcs(good.mcap_path, _summary(good.mcap_path)) == []
    cis = _chunk_indexes(w.mcap_path)
    mid = cis[len(cis) // 2]
    _flip(w.mcap_path, mid.chunk_start_offset + mid.chunk_length // 2)
    where = f"chunk {len(cis) // 2 + 1} of {len(cis)} (bag time {mid.message_start_time / 1e9:.3f}.." \
            f"{mid.message_end_time / 1e9:.3f} s) is damaged"
    with pytest.raises(B.BagError, match=re.escape(where)):
        B.open_bag(tmp_path / "b")
    part = B.open_bag(tmp_path / "b", partial=True)
    assert not part.complete and where in part.problem
    got = [m.log_time for m in part.messages(["/clock"])]
    assert got and not [t for t in got if mid.message_start_time <= t <= mid.message_end_time]
    assert sum(part.counts.values()) < sum(good.counts.values())
    assert cli(["metrics", str(tmp_path / "b")]) != 0
    assert where in capsys.readouterr().err


def test_damage_between_the_chunks_fails_the_data_section_crc_and_the_summary_its_own(tmp_path):
    w = write_bag(tmp_path / "b", n=1000, chunk_size=4096)
    cis = _chunk_indexes(w.mcap_path)
    # the records after the first chunk (its message indexes) and before the second
    _flip(w.mcap_path, cis[0].chunk_start_offset + cis[0].chunk_length + 4, 4)
    with pytest.raises(B.BagError, match="the data section fails its CRC outside every chunk"):
        B.open_bag(tmp_path / "b")
    w = write_bag(tmp_path / "c", n=1000, chunk_size=4096)
    summary_start = _summary_start(w.mcap_path)
    _flip(w.mcap_path, summary_start + 40, 2)
    with pytest.raises(B.BagError, match="summary"):
        B.open_bag(tmp_path / "c")


def test_relative_file_paths_must_stay_in_the_bags_directory(tmp_path):
    write_bag(tmp_path / "b", n=10)
    meta = tmp_path / "b" / "metadata.yaml"
    text = meta.read_text()
    name = yaml.safe_load(text)["rosbag2_bagfile_information"]["relative_file_paths"][0]
    meta.write_text(text.replace(name, "../../etc/passwd"))
    with pytest.raises(B.BagError, match=r"metadata.yaml: field 'relative_file_paths' = '../../etc/passwd': must "
                                         r"name a file inside the bag's directory"):
        B.open_bag(tmp_path / "b")


def _summary(mcap_path):
    from mcap.reader import make_reader
    with open(mcap_path, "rb") as f:
        return make_reader(f).get_summary()


def _summary_start(mcap_path):
    import struct
    data = mcap_path.read_bytes()
    return struct.unpack_from("<Q", data, len(data) - 8 - 29 + 9)[0]
