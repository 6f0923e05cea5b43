"""robostar_sim.dds: Cyclone configuration, participant life cycle, version report."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import pytest

from robostar_sim.dds import TOPIC_LOWSTATE, DdsParticipant, _config_xml, is_loopback
from robostar_sim.exceptions import BridgeError
from robostar_sim.unitree_hg import LowState_


@pytest.mark.parametrize(
    ("name", "expected"), [("lo", True), ("lo0", True), ("eth0", False), ("", False), (None, False)]
)
def test_loopback_interfaces_are_recognised(name, expected) -> None:
    assert is_loopback(name) is expected


def test_a_loopback_gets_unicast_peers_and_a_participant_index() -> None:
    """Cyclone 0.10 disables multicast on `lo`: discovery must go by unicast peers."""
    root = ET.fromstring(_config_xml("lo"))
    assert root.find("Domain/General/Interfaces/NetworkInterface").get("name") == "lo"
    assert [p.get("address") for p in root.iter("Peer")] == ["127.0.0.1"]
    assert root.find("Domain/Discovery/ParticipantIndex").text == "auto"


def test_a_robot_network_gets_only_the_peers_asked_for() -> None:
    root = ET.fromstring(_config_xml("eth0", ["192.168.123.161", "192.168.123.161"]))
    assert [p.get("address") for p in root.iter("Peer")] == ["192.168.123.161"]
    assert ET.fromstring(_config_xml("eth0")).find("Domain/Discovery") is None
    assert _config_xml(None) is None


def test_attribute_values_are_escaped() -> None:
    root = ET.fromstring(_config_xml('e"th<0'))
    assert root.find("Domain/General/Interfaces/NetworkInterface").get("name") == 'e"th<0'


def test_a_closed_domain_can_be_configured_again(dds_domain: int) -> None:
    a = DdsParticipant(dds_domain, network_interface="lo")
    b = DdsParticipant(dds_domain, network_interface="lo")
    with pytest.raises(BridgeError, match="already bound"):
        DdsParticipant(dds_domain, network_interface="lo", peers=["10.0.0.1"])
    a.close()
    with pytest.raises(BridgeError, match="already bound"):  # b still lives on it
        DdsParticipant(dds_domain, network_interface="lo", peers=["10.0.0.1"])
    b.close()
    b.close()  # idempotent
    with pytest.raises(BridgeError, match="closed"):
        b.topic(TOPIC_LOWSTATE, LowState_)
    with DdsParticipant(dds_domain, network_interface="lo", peers=["127.0.0.2"]) as c:
        assert c.reader(TOPIC_LOWSTATE, LowState_).take_latest() is None


_CONCURRENT_START = """
import sys, threading, time
from robostar_sim.dds import TOPIC_ARM_SDK, TOPIC_LOWCMD, TOPIC_LOWSTATE, DdsParticipant
from robostar_sim.unitree_hg import LowCmd_, LowState_

domain, rounds = int(sys.argv[1]), int(sys.argv[2])
stop = threading.Event()

def robot():  # as FakeG1.serve: its own participant and endpoints, then traffic
    with DdsParticipant(domain, network_interface="lo") as p:
        cmd, arm = p.reader(TOPIC_LOWCMD, LowCmd_), p.reader(TOPIC_ARM_SDK, LowCmd_)
        state = p.writer(TOPIC_LOWSTATE, LowState_)
        while not stop.is_set():
            cmd.take_all(); arm.take_all(); state.write(LowState_()); time.sleep(0.0005)

thread = threading.Thread(target=robot)
thread.start()
for _ in range(rounds):  # as a bridge starting meanwhile, again and again
    with DdsParticipant(domain, network_interface="lo") as q:
        q.reader(TOPIC_LOWSTATE, LowState_); q.writer(TOPIC_ARM_SDK, LowCmd_)
stop.set()
thread.join()
print("ok")
"""


def test_participants_start_safely_in_two_threads_of_one_process(dds_domain: int) -> None:
    """Cyclone's Python binding builds a type's XTypes data on first use, unsafely from two
    threads at once (seen as 'Failed to encode union' or a segfault): creation is serialised.
    In a child process, so a crash fails this test instead of the run."""
    import subprocess
    import sys

    proc = subprocess.run(
        [sys.executable, "-c", _CONCURRENT_START, str(dds_domain), "100"],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert proc.returncode == 0 and proc.stdout.strip() == "ok", proc.stderr[-2000:]
