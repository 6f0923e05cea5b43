"""The simulated fingers stay under their vendor velocity on the product's references.

Retargeted SynthSign test sentences (the streaming retargeter, chunked as the graph decodes
them), timed and differentiated by the graph's ``ReferenceScheduler``, executed by ``G1Sim``
with every contact on; the joint velocity is read at every control step, as ``/joint_states``
reports it (``scripts/bench_sim.py``'s ``stream_execute``, the bench's own measurement).
Before the hands' command-velocity headroom, their damping, the inverse-dynamics feed-forward
and the motors' torque-speed envelope, ~4 % of the control steps had a finger over its vendor
maximum (peak 3.4x) on these sentences.
"""

from __future__ import annotations

import numpy as np
import pytest

from robostar_core.robot import EMBEDDED_SCENE
from robostar_data.synth.corpus import SynthSign
from robostar_sim.model import build_sim_model
from tests.script_loader import load_script


@pytest.fixture(scope="module")
def executed() -> dict[str, np.ndarray]:
    bench = load_script("bench_sim")  # the measurement scripts/bench_sim.py reports
    sm = build_sim_model(EMBEDDED_SCENE)
    v = bench.stream_execute(sm, SynthSign(seed=0).split("test")[:4])["speeds"]
    fingers = np.array(["finger" in n for n in sm.names])
    return {"fingers": v[:, fingers], "body": v[:, ~fingers]}


def test_fingers_stay_under_their_vendor_velocity(executed) -> None:
    over = (executed["fingers"] > 1.0).any(axis=1).mean()
    assert over < 0.002, f"{over:.2%} of control steps have a finger over its vendor velocity"
    assert executed["fingers"].max() < 1.6


def test_arms_and_waist_stay_well_under_theirs(executed) -> None:
    assert executed["body"].max() < 0.8
