"""SMPL-X neutral rest skeleton (betas = 0): 55 joints, names, parents, rest positions.

Source: the ``template_J`` array of the Meshcapade SMPL-X Blender add-on
(``smplx_betas_to_joints_neutral.json``), cross-checked against the SMPLSim/PHC SMPL-X MJCF
offsets (agree to 5e-5 m); rounded to 0.1 mm. Frame: native SMPL-X model frame, +y up, +x
body-left, +z forward; the rest pose is a T-pose with the palms facing down (-y).
Joint order and parents follow ``smplx/joint_names.py`` (parents precede children).
"""

from __future__ import annotations

from typing import Final

import numpy as np

SMPLX_JOINT_NAMES: Final[tuple[str, ...]] = (
    "pelvis",
    "left_hip",
    "right_hip",
    "spine1",
    "left_knee",
    "right_knee",
    "spine2",
    "left_ankle",
    "right_ankle",
    "spine3",
    "left_foot",
    "right_foot",
    "neck",
    "left_collar",
    "right_collar",
    "head",
    "left_shoulder",
    "right_shoulder",
    "left_elbow",
    "right_elbow",
    "left_wrist",
    "right_wrist",
    "jaw",
    "left_eye_smplhf",
    "right_eye_smplhf",
    "left_index1",
    "left_index2",
    "left_index3",
    "left_middle1",
    "left_middle2",
    "left_middle3",
    "left_pinky1",
    "left_pinky2",
    "left_pinky3",
    "left_ring1",
    "left_ring2",
    "left_ring3",
    "left_thumb1",
    "left_thumb2",
    "left_thumb3",
    "right_index1",
    "right_index2",
    "right_index3",
    "right_middle1",
    "right_middle2",
    "right_middle3",
    "right_pinky1",
    "right_pinky2",
    "right_pinky3",
    "right_ring1",
    "right_ring2",
    "right_ring3",
    "right_thumb1",
    "right_thumb2",
    "right_thumb3",
)
SMPLX_PARENTS: Final[tuple[int, ...]] = (
    -1,
    0,
    0,
    0,
    1,
    2,
    3,
    4,
    5,
    6,
    7,
    8,
    9,
    9,
    9,
    12,
    13,
    14,
    16,
    17,
    18,
    19,
    15,
    15,
    15,
    20,
    25,
    26,
    20,
    28,
    29,
    20,
    31,
    32,
    20,
    34,
    35,
    20,
    37,
    38,
    21,
    40,
    41,
    21,
    43,
    44,
    21,
    46,
    47,
    21,
    49,
    50,
    21,
    52,
    53,
)
# (55, 3) absolute rest positions in the SMPL-X model frame [m] (pelvis is NOT at 0).
SMPLX_REST_JOINTS: Final[np.ndarray] = np.array(
    [
        [0.0031, -0.3514, 0.0120],  # 0 pelvis
        [0.0613, -0.4442, -0.0140],  # 1 left_hip
        [-0.0601, -0.4553, -0.0092],  # 2 right_hip
        [0.0004, -0.2415, -0.0156],  # 3 spine1
        [0.1160, -0.8229, -0.0234],  # 4 left_knee
        [-0.1044, -0.8177, -0.0260],  # 5 right_knee
        [0.0098, -0.1097, -0.0215],  # 6 spine2
        [0.0726, -1.2260, -0.0552],  # 7 left_ankle
        [-0.0889, -1.2284, -0.0462],  # 8 right_ankle
        [-0.0015, -0.0574, 0.0069],  # 9 spine3
        [0.1198, -1.2840, 0.0630],  # 10 left_foot
        [-0.1277, -1.2868, 0.0728],  # 11 right_foot
        [-0.0137, 0.1077, -0.0247],  # 12 neck
        [0.0448, 0.0275, -0.0003],  # 13 left_collar
        [-0.0492, 0.0269, -0.0065],  # 14 right_collar
        [0.0111, 0.2682, -0.0040],  # 15 head
        [0.1641, 0.0852, -0.0158],  # 16 left_shoulder
        [-0.1518, 0.0804, -0.0191],  # 17 right_shoulder
        [0.4182, 0.0131, -0.0582],  # 18 left_elbow
        [-0.4229, 0.0439, -0.0456],  # 19 right_elbow
        [0.6702, 0.0363, -0.0607],  # 20 left_wrist
        [-0.6722, 0.0394, -0.0609],  # 21 right_wrist
        [-0.0047, 0.2677, -0.0096],  # 22 jaw
        [0.0316, 0.3108, 0.0622],  # 23 left_eye_smplhf
        [-0.0316, 0.3108, 0.0622],  # 24 right_eye_smplhf
        [0.7721, 0.0276, -0.0413],  # 25 left_index1
        [0.8040, 0.0298, -0.0383],  # 26 left_index2
        [0.8266, 0.0275, -0.0383],  # 27 left_index3
        [0.7796, 0.0300, -0.0647],  # 28 left_middle1
        [0.8102, 0.0308, -0.0687],  # 29 left_middle2
        [0.8337, 0.0288, -0.0728],  # 30 left_middle3
        [0.7542, 0.0218, -0.1044],  # 31 left_pinky1
        [0.7697, 0.0206, -0.1164],  # 32 left_pinky2
        [0.7852, 0.0190, -0.1277],  # 33 left_pinky3
        [0.7676, 0.0270, -0.0880],  # 34 left_ring1
        [0.7957, 0.0285, -0.0933],  # 35 left_ring2
        [0.8185, 0.0271, -0.1004],  # 36 left_ring3
        [0.7108, 0.0183, -0.0351],  # 37 left_thumb1
        [0.7278, 0.0193, -0.0101],  # 38 left_thumb2
        [0.7484, 0.0142, 0.0054],  # 39 left_thumb3
        [-0.7721, 0.0276, -0.0413],  # 40 right_index1
        [-0.8040, 0.0298, -0.0383],  # 41 right_index2
        [-0.8266, 0.0275, -0.0383],  # 42 right_index3
        [-0.7796, 0.0300, -0.0647],  # 43 right_middle1
        [-0.8102, 0.0308, -0.0687],  # 44 right_middle2
        [-0.8337, 0.0288, -0.0728],  # 45 right_middle3
        [-0.7542, 0.0218, -0.1044],  # 46 right_pinky1
        [-0.7697, 0.0206, -0.1164],  # 47 right_pinky2
        [-0.7852, 0.0190, -0.1277],  # 48 right_pinky3
        [-0.7676, 0.0270, -0.0880],  # 49 right_ring1
        [-0.7957, 0.0285, -0.0933],  # 50 right_ring2
        [-0.8185, 0.0271, -0.1004],  # 51 right_ring3
        [-0.7108, 0.0183, -0.0351],  # 52 right_thumb1
        [-0.7278, 0.0193, -0.0101],  # 53 right_thumb2
        [-0.7484, 0.0142, 0.0054],  # 54 right_thumb3
    ],
    dtype=np.float64,
)
SMPLX_REST_JOINTS.setflags(write=False)
