"""Bag folders without DDS: format, metadata, reading, damage, recovery."""

import os
import subprocess
import sys

import pytest
import yaml
from bringup_helpers import CMD, KIN, write_chunked_bag
from mcap.reader import make_reader
from mcap_ros2.reader import read_ros2_messages

from fish_bringup.bag import BagExists, BagWriter
from fish_bringup.qos import INFINITE_NS, QosSpec, qos_list_from_yaml, qos_list_to_yaml, subscription_qos_for
from fish_bringup.reader import BagError, bag_info, read_messages
from fish_bringup.recovery import recover, scan


def test_bag_folder_is_what_rosbag2_and_foxglove_read(tmp_path):
    sent = write_chunked_bag(tmp_path / "run", chunks=3, per_chunk=10)
    folder = tmp_path / "run"
    assert sorted(p.name for p in folder.iterdir()) == ["metadata.yaml", "run_0.mcap"]
    meta = yaml.safe_load((folder / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["version"] == 9 and meta["storage_identifier"] == "mcap"
    assert meta["message_count"] == 30 and meta["relative_file_paths"] == ["run_0.mcap"]
    assert meta["compression_format"] == "" and meta["files"][0]["message_count"] == 30
    assert meta["starting_time"]["nanoseconds_since_epoch"] == 1000 and meta["duration"]["nanoseconds"] == 29
    topics = {t["topic_metadata"]["name"]: t for t in meta["topics_with_message_count"]}
    assert topics[KIN]["message_count"] == 15
    assert topics[KIN]["topic_metadata"]["offered_qos_profiles"][0]["reliability"] == "best_effort"
    assert topics[KIN]["topic_metadata"]["serialization_format"] == "cdr"

    with open(folder / "run_0.mcap", "rb") as f:
        reader = make_reader(f)
        assert reader.get_header().profile == "ros2"
        summary = reader.get_summary()
        assert summary.statistics.message_count == 30 and summary.statistics.chunk_count == 3
        assert {c.compression for c in summary.chunk_indexes} == {"zstd"}
        assert all(c.message_index_offsets for c in summary.chunk_indexes)
        assert {s.encoding for s in summary.schemas.values()} == {"ros2msg"}
        assert {s.name for s in summary.schemas.values()} == {
            "fish_msgs/msg/BodyKinematics",
            "fish_msgs/msg/TorqueCommand",
        }
        assert {c.message_encoding for c in summary.channels.values()} == {"cdr"}
        for ch in summary.channels.values():
            assert set(ch.metadata) == {"offered_qos_profiles", "topic_type_hash"}
        assert [m.name for m in reader.iter_metadata()] == ["rosbag2"]
    decoded = list(read_ros2_messages(str(folder / "run_0.mcap")))
    assert len(decoded) == 30 and decoded[0].ros_msg.x == 0.0 and decoded[2].ros_msg.x == 2.0
    got = [(m.topic, m.data) for m in read_messages(folder, decode=False)]
    assert got == [x for chunk in sent for x in chunk]


def test_qos_yaml_is_the_jazzy_form_and_round_trips():
    text = qos_list_to_yaml([QosSpec(reliability="best_effort", depth=5)])
    d = yaml.safe_load(text)[0]
    assert d["history"] == "keep_last" and d["reliability"] == "best_effort" and d["durability"] == "volatile"
    assert d["deadline"] == {"sec": 9223372036, "nsec": 854775807} and d["liveliness"] == "automatic"
    assert d["avoid_ros_namespace_conventions"] is False
    assert qos_list_from_yaml(text) == [QosSpec(reliability="best_effort", depth=5, deadline_ns=INFINITE_NS)]
    mixed = [QosSpec(), QosSpec(reliability="best_effort", durability="transient_local")]
    assert subscription_qos_for(mixed).reliability == "best_effort"
    assert subscription_qos_for(mixed).durability == "volatile"
    assert subscription_qos_for([QosSpec(durability="transient_local")]).durability == "transient_local"


def test_writer_refuses_to_overwrite(tmp_path):
    write_chunked_bag(tmp_path / "b", 1, 2)
    with pytest.raises(BagExists):
        BagWriter(tmp_path / "b")


def _kill9_copy(tmp_path, cut_inside_chunk: int):
    """A bag as a killed recorder leaves it: no metadata.yaml, file cut inside a chunk."""
    sent = write_chunked_bag(tmp_path / "bag", chunks=8, per_chunk=20)
    file = tmp_path / "bag" / "bag_0.mcap"
    with open(file, "rb") as f:
        chunk = make_reader(f).get_summary().chunk_indexes[cut_inside_chunk]
    os.truncate(file, chunk.chunk_start_offset + chunk.chunk_length // 2)
    (tmp_path / "bag" / "metadata.yaml").unlink()
    return sent


def test_truncated_bag_gives_a_clear_error_saying_what_can_be_recovered(tmp_path):
    _kill9_copy(tmp_path, cut_inside_chunk=5)
    with pytest.raises(BagError) as err:
        list(read_messages(tmp_path / "bag"))
    text = str(err.value)
    assert "truncated" in text and "5 complete chunk(s) with 100 message(s)" in text
    assert "ros2run fish_bringup bag_recover" in text
    cli = subprocess.run(
        [sys.executable, "-m", "fish_bringup.bag_cli", "--dry-run", str(tmp_path / "bag")],
        capture_output=True,
        text=True,
    )
    assert cli.returncode == 0 and "5 complete chunk(s)" in cli.stdout
    info = subprocess.run(
        [
            sys.executable,
            "-c",
            "import sys; from fish_bringup.bag_cli import info_main; sys.exit(info_main())",
            str(tmp_path / "bag"),
        ],
        capture_output=True,
        text=True,
    )
    assert info.returncode == 1 and "can be recovered" in info.stderr and "Traceback" not in info.stderr


def test_corrupted_chunk_gives_a_clear_error_and_recovery_skips_it(tmp_path):
    sent = write_chunked_bag(tmp_path / "bag", chunks=4, per_chunk=10)
    file = tmp_path / "bag" / "bag_0.mcap"
    with open(file, "rb") as f:
        chunk = make_reader(f).get_summary().chunk_indexes[1]
    with open(file, "r+b") as f:  # garble compressed bytes in the middle of chunk 1
        f.seek(chunk.chunk_start_offset + chunk.chunk_length - 40)
        f.write(b"\x00" * 24)
    with pytest.raises(BagError, match="unreadable") as err:
        list(read_messages(tmp_path / "bag"))
    assert "3 complete chunk(s) with 30 message(s)" in str(err.value) and "1 corrupt chunk(s) skipped" in str(err.value)
    report, folder = recover(tmp_path / "bag", tmp_path / "fixed")
    assert report.chunks_bad == 1
    got = [(m.topic, m.data) for m in read_messages(folder, decode=False)]
    assert got == [x for i, chunk in enumerate(sent) if i != 1 for x in chunk]


def test_not_an_mcap_file_is_a_clear_error(tmp_path):
    (tmp_path / "x.mcap").write_bytes(b"hello world, not a bag at all")
    with pytest.raises(BagError, match="not an MCAP file"):
        bag_info(tmp_path / "x.mcap")
    with pytest.raises(BagError, match="no such bag"):
        bag_info(tmp_path / "missing")


def test_recovery_in_place_returns_every_complete_chunk(tmp_path):
    sent = _kill9_copy(tmp_path, cut_inside_chunk=6)
    assert scan(tmp_path / "bag").chunks_ok == 6
    out = subprocess.run(
        [sys.executable, "-m", "fish_bringup.bag_cli", str(tmp_path / "bag")], capture_output=True, text=True
    )
    assert out.returncode == 0, out.stderr
    assert "recovered 6 complete chunk(s) with 120 message(s)" in out.stdout
    folder = tmp_path / "bag"
    assert (folder / "metadata.yaml").is_file() and (folder / "bag_0.mcap.damaged").is_file()
    got = [(m.topic, m.data) for m in read_messages(folder, decode=False)]
    assert got == [x for chunk in sent[:6] for x in chunk]
    info = bag_info(folder)
    assert info.topics[KIN].count == 60 and info.topics[CMD].count == 60
    # the recovered channels keep their recorded QoS metadata
    assert qos_list_from_yaml(info.topics[KIN].metadata["offered_qos_profiles"])[0].reliability == "best_effort"


def test_recovering_a_bare_mcap_file_makes_a_bag_folder_beside_it(tmp_path):
    sent = _kill9_copy(tmp_path, cut_inside_chunk=3)
    bare = tmp_path / "run.mcap"
    os.replace(tmp_path / "bag" / "bag_0.mcap", bare)
    report, folder = recover(bare)
    assert folder == tmp_path / "run" and sorted(p.name for p in folder.iterdir()) == ["metadata.yaml", "run_0.mcap"]
    assert bare.is_file()  # the damaged original is left as it was
    meta = yaml.safe_load((folder / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["relative_file_paths"] == ["run_0.mcap"] and meta["message_count"] == 60
    assert [(m.topic, m.data) for m in read_messages(folder, decode=False)] == [x for c in sent[:3] for x in c]
