"""robostar_core: what every stage shares, and nothing stage-specific.

No torch and no stage import (``tests/architecture`` enforces it); every stage may import it.

- ``motion``: the one motion format (133-D SMPL-X layout, ``Motion``, resampling,
  normalisation, rotations, forward kinematics);
- ``topics``: every graph topic with its message type and QoS;
- ``interfaces``: message <-> library conversions (message classes imported lazily);
- ``rosmain``: the node runner (signals, spin, shutdown) and the shared node idioms;
- ``bag``: crash-safe rosbag2 recording and reading;

"""

__all__: list[str] = []
