"""The simulated fingers stay under their vendor velocity on the product's references.

Retargeted SynthSign test sentences (the streaming retargeter, chunked as the graph decodes
them), timed and differentiated by the graph's :class:`ReferenceScheduler`, executed by
:class:`G1Sim` with every contact on; the joint velocity is read at every control step, as
``/joint_states`` reports it. Before the hands' command-velocity headroom, their damping, the
inverse-dynamics feed-forward and the motors' torque-speed envelope, ~5 % of the control steps
had a finger over its vendor maximum (peak 3.5x).
"""

from __future__ import annotations

import numpy as np
import pytest

from robostar_core.robot import EMBEDDED_SCENE, limit_vector
from robostar_data.synth.corpus import SynthSign
from robostar_retarget import Retargeter
from robostar_retarget.schedule import ReferenceScheduler
from robostar_sim.model import build_sim_model
from robostar_sim.sim import G1Sim


@pytest.fixture(scope="module")
def executed() -> dict[str, np.ndarray]:
    rt = Retargeter()
    sim = G1Sim(build_sim_model(EMBEDDED_SCENE))
    names = list(sim.names)
    order = [list(rt.spec.joint_names).index(n) for n in names]
    vendor = limit_vector(names, "velocity")
    speeds = []
    for k, m in enumerate(SynthSign(seed=0).split("test")[:4]):
        rt.reset()
        q = np.stack([r.positions for c in range(0, len(m.data), 8)
                      for r in rt.retarget_frames(m.data[c:c + 8], fps=m.fps)])  # fmt: skip
        sched = ReferenceScheduler(m.fps, lead=0.1)
        uid = f"s{k}"
        sched.begin(uid, now=0.0)
        sched.push(uid, q[:, order], now=0.0)
        sched.end(uid, now=0.0)
        frames = sched.due(1e9)
        t0 = frames[0].stamp
        sim.reset(dict(zip(names, frames[0].positions, strict=True)))
        for f in frames:
            sim.add_reference(f.stamp - t0, names, f.positions, f.velocities)
        while sim.time < frames[-1].stamp - t0 + 0.1:
            sim.step()
            speeds.append(np.abs(sim.joint_state().velocity) / vendor)
    fingers = np.array(["finger" in n for n in names])
    v = np.asarray(speeds)
    return {"fingers": v[:, fingers], "body": v[:, ~fingers]}


def test_fingers_stay_under_their_vendor_velocity(executed) -> None:
    over = (executed["fingers"] > 1.0).any(axis=1).mean()
    assert over < 0.002, f"{over:.2%} of control steps have a finger over its vendor velocity"
    assert executed["fingers"].max() < 1.6


def test_arms_and_waist_stay_well_under_theirs(executed) -> None:
    assert executed["body"].max() < 0.8
