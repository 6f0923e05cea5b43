"""robostar_retarget: human sign motion (133-D SMPL-X) -> G1 + 20-DoF hand joint references.

Importing this package must not import torch (the retarget node runs without it).
"""

__all__: list[str] = []
