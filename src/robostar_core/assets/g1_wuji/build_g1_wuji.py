# ruff: noqa: E501  (XML template lines are kept whole for readability)
"""Writes ``g1_wuji.xml`` (Unitree G1 rev 1.0 upper body + two Wuji-style 20-DoF hands).

Run ``python build_g1_wuji.py`` from anywhere; it rewrites ``g1_wuji.xml`` next to itself.
G1 chain and torque limits: MuJoCo Menagerie ``unitree_g1/g1.xml``; Wuji hand: vendor
``wuji-technology/wuji-description-release`` ``hand/body/mjcf/right.xml`` (release 2026.8.19);
mount: a third-party estimate. See README.md for the source of every number.
Inertials (centre of mass, principal axes, mass, principal moments): the public models' own, G1
bodies from MuJoCo Menagerie ``unitree_g1/g1.xml`` (G1 rev 1.0), hand bodies from Wuji's
``wuji-technology/wuji-hand-description`` ``mjcf/right.xml``; the wrist yaw link, which carries
the Wuji docking adapter instead of the G1's own hand, keeps a solid-box estimate of its mass.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent

# --- G1 rev 1.0 upper-body chain (MuJoCo Menagerie unitree_g1/g1.xml) -------------------
# name, parent, pos, quat(wxyz), joint, axis, range, mass, box dims (m; used for the inertia of
# the wrist yaw link only, see G1_INERTIAL)
G1_CHAIN = [
    (
        "waist_yaw_link",
        "pelvis",
        (0, 0, 0),
        (1, 0, 0, 0),
        "waist_yaw_joint",
        (0, 0, 1),
        (-2.618, 2.618),
        0.214,
        (0.05, 0.05, 0.04),
    ),
    (
        "waist_roll_link",
        "waist_yaw_link",
        (-0.0039635, 0, 0.044),
        (1, 0, 0, 0),
        "waist_roll_joint",
        (1, 0, 0),
        (-0.52, 0.52),
        0.086,
        (0.04, 0.04, 0.03),
    ),
    (
        "torso_link",
        "waist_roll_link",
        (0, 0, 0),
        (1, 0, 0, 0),
        "waist_pitch_joint",
        (0, 1, 0),
        (-0.52, 0.52),
        7.818,
        (0.16, 0.22, 0.36),
    ),
]
for side, s in (("left", 1.0), ("right", -1.0)):
    sq = 1.0 if side == "left" else -1.0
    roll_range = (-1.5882, 2.2515) if side == "left" else (-2.2515, 1.5882)
    G1_CHAIN += [
        (
            f"{side}_shoulder_pitch_link",
            "torso_link",
            (0.0039563, 0.10022 if side == "left" else -0.10021, 0.24778),
            (0.990264, sq * 0.139201, 1.38722e-05, -sq * 9.86868e-05),
            f"{side}_shoulder_pitch_joint",
            (0, 1, 0),
            (-3.0892, 2.6704),
            0.718,
            (0.06, 0.06, 0.06),
        ),
        (
            f"{side}_shoulder_roll_link",
            f"{side}_shoulder_pitch_link",
            (0, s * 0.038, -0.013831),
            (0.990268, -sq * 0.139172, 0, 0),
            f"{side}_shoulder_roll_joint",
            (1, 0, 0),
            roll_range,
            0.643,
            (0.06, 0.06, 0.08),
        ),
        (
            f"{side}_shoulder_yaw_link",
            f"{side}_shoulder_roll_link",
            (0, s * 0.00624, -0.1032),
            (1, 0, 0, 0),
            f"{side}_shoulder_yaw_joint",
            (0, 0, 1),
            (-2.618, 2.618),
            0.734,
            (0.06, 0.06, 0.12),
        ),
        (
            f"{side}_elbow_link",
            f"{side}_shoulder_yaw_link",
            (0.015783, 0, -0.080518),
            (1, 0, 0, 0),
            f"{side}_elbow_joint",
            (0, 1, 0),
            (-1.0472, 2.0944),
            0.6,
            (0.11, 0.06, 0.06),
        ),
        (
            f"{side}_wrist_roll_link",
            f"{side}_elbow_link",
            (0.1, s * 0.00188791, -0.01),
            (1, 0, 0, 0),
            f"{side}_wrist_roll_joint",
            (1, 0, 0),
            (-1.97222, 1.97222),
            0.085445,
            (0.04, 0.05, 0.05),
        ),
        (
            f"{side}_wrist_pitch_link",
            f"{side}_wrist_roll_link",
            (0.038, 0, 0),
            (1, 0, 0, 0),
            f"{side}_wrist_pitch_joint",
            (0, 1, 0),
            (-1.61443, 1.61443),
            0.48405,
            (0.05, 0.06, 0.06),
        ),
        # 0.08457647 kg (wrist_yaw_link without the Dex3 palm, Unitree unitree_ros
        # g1_description/g1_29dof_with_hand_rev_1_0.urdf) + 0.051956 kg (Wuji docking link,
        # hand/attachment/impact-resistant-attachment/mjcf/docking.xml).
        (
            f"{side}_wrist_yaw_link",
            f"{side}_wrist_pitch_link",
            (0.046, 0, 0),
            (1, 0, 0, 0),
            f"{side}_wrist_yaw_joint",
            (0, 0, 1),
            (-1.61443, 1.61443),
            0.13653247,
            (0.06, 0.05, 0.05),
        ),
    ]

# Inertials of the G1 bodies this model shares with the public one (MuJoCo Menagerie
# unitree_g1/g1.xml, G1 rev 1.0; the same file ships in the mjlab 1.6.0 wheel): body ->
# (com pos, principal-axes quat wxyz, mass [kg], principal moments [kg m^2]), in the body frame
# (our body frames are the public model's). *_wrist_yaw_link is not here: the public one carries
# the G1's rubber hand, ours the Wuji docking adapter (mass above, box inertia).
# fmt: off
G1_INERTIAL = {
    "pelvis": ((0, 0, -0.07605), (1, 0, -0.000399148, 0), 3.813, (0.010549, 0.0093089, 0.0079184)),
    "waist_yaw_link": ((0.003494, 0.000233, 0.018034), (0.289697, 0.591001, -0.337795, 0.672821), 0.214, (0.000163531, 0.000107714, 0.000102205)),
    "waist_roll_link": ((0, 2.3e-05, 0), (0.5, 0.5, -0.5, 0.5), 0.086, (8.245e-06, 7.079e-06, 6.339e-06)),
    "torso_link": ((0.00203158, 0.000339683, 0.184568), (0.999803, -6.03319e-05, 0.0198256, 0.00131986), 7.818, (0.121847, 0.109825, 0.0273735)),
    "left_shoulder_pitch_link": ((0, 0.035892, -0.011628), (0.654152, 0.0130458, -0.326267, 0.68225), 0.718, (0.000465864, 0.000432842, 0.000406394)),
    "left_shoulder_roll_link": ((-0.000227, 0.00727, -0.063243), (0.701256, -0.0196223, -0.00710317, 0.712604), 0.643, (0.000691311, 0.000618011, 0.000388977)),
    "left_shoulder_yaw_link": ((0.010773, -0.002949, -0.072009), (0.716879, -0.0964829, -0.0679942, 0.687134), 0.734, (0.00106187, 0.00103217, 0.000400661)),
    "left_elbow_link": ((0.064956, 0.004454, -0.010062), (0.541765, 0.636132, 0.388821, 0.388129), 0.6, (0.000443035, 0.000421612, 0.000259353)),
    "left_wrist_roll_link": ((0.0171394, 0.000537591, 4.8864e-07), (0.575338, 0.411667, -0.574906, 0.411094), 0.085445, (5.48211e-05, 4.96646e-05, 3.57798e-05)),
    "left_wrist_pitch_link": ((0.0229999, -0.00111685, -0.00111658), (0.249998, 0.661363, 0.293036, 0.643608), 0.48405, (0.000430353, 0.000429873, 0.000164648)),
    "right_shoulder_pitch_link": ((0, -0.035892, -0.011628), (0.68225, -0.326267, 0.0130458, 0.654152), 0.718, (0.000465864, 0.000432842, 0.000406394)),
    "right_shoulder_roll_link": ((-0.000227, -0.00727, -0.063243), (0.712604, -0.00710317, -0.0196223, 0.701256), 0.643, (0.000691311, 0.000618011, 0.000388977)),
    "right_shoulder_yaw_link": ((0.010773, 0.002949, -0.072009), (0.687134, -0.0679942, -0.0964829, 0.716879), 0.734, (0.00106187, 0.00103217, 0.000400661)),
    "right_elbow_link": ((0.064956, -0.004454, -0.010062), (0.388129, 0.388821, 0.636132, 0.541765), 0.6, (0.000443035, 0.000421612, 0.000259353)),
    "right_wrist_roll_link": ((0.0171394, -0.000537591, 4.8864e-07), (0.411667, 0.575338, -0.411094, 0.574906), 0.085445, (5.48211e-05, 4.96646e-05, 3.57798e-05)),
    "right_wrist_pitch_link": ((0.0229999, 0.00111685, -0.00111658), (0.643608, 0.293036, 0.661363, 0.249998), 0.48405, (0.000430353, 0.000429873, 0.000164648)),
}
# wrist_yaw_link estimate (0.13653247 kg: the G1 flange and the Wuji adapter): a solid box of the
# chain table's dims around this centre of mass [m]
WRIST_YAW_COM = (0.05, 0, 0)

# Inertials of the Wuji right hand's bodies (wuji-technology/wuji-hand-description, mjcf/right.xml,
# release v2026.04.27; masses equal those of wuji-description-release 2026.8.19 used above), in
# the body frames (ours are the vendor's): (com pos, principal-axes quat wxyz, principal moments
# [kg m^2]); the left hand mirrors them like its bodies.
WUJI_PALM_INERTIAL = ((-0.00297947143114252, 0.000455717622711663, 0.0366540864104669), (-0.01772809, -0.04274722, 0.09308295, 0.99458230), (1.40677446e-04, 9.58896475e-05, 5.81329061e-05))
WUJI_INERTIAL = {  # (finger, link) -> (pos, quat, moments)
    (1, 1): ((-0.00246282, -0.00124281, 0.00778015), (0.904243, 0.21652, 0.0443878, -0.365368), (3.37599e-07, 3.01198e-07, 2.11203e-07)),
    (1, 2): ((-0.00116283, 1.22067e-05, 0.0156645), (0.815906, 0.0024483, -0.00462559, 0.57816), (2.81725e-06, 2.75299e-06, 6.79766e-07)),
    (1, 3): ((-0.00112353, -1.57896e-05, 0.0130562), (0.999951, 0, 0.00989566, 0), (1.4604e-06, 1.42e-06, 4.49604e-07)),
    (1, 4): ((-0.00163662, -0.000195004, 0.0113477), (0.705265, -0.0511723, -0.0492473, 0.705378), (2.60181e-06, 2.58203e-06, 7.59817e-07)),
    (2, 1): ((-0.00132915, -3.29106e-08, 0.000319873), (0.92388, 0, 0.382683, 0), (1.1e-07, 7e-08, 5e-08)),
    (2, 2): ((-4.1182e-07, 0.00615772, 0.0209112), (0.70703, 0.0104245, 0.0104245, 0.70703), (6.34e-06, 6.31472e-06, 8.85281e-07)),
    (2, 3): ((-0.00112142, 4.36128e-06, 0.0157628), (0.999892, 0, -0.0146884, 0), (1.47088e-06, 1.44e-06, 4.49118e-07)),
    (2, 4): ((-0.000803077, -1.67703e-05, 0.00770942), (0.998113, 0.0132268, -0.0537103, 0.0266451), (1.58809e-06, 1.49171e-06, 4.20573e-07)),
    (3, 1): ((-0.00132914, 3.4987e-09, 0.000319937), (0.92388, 0, 0.382683, 0), (1.1e-07, 7e-08, 5e-08)),
    (3, 2): ((-4.16442e-07, 0.00615758, 0.0209112), (0.70703, 0.0104245, 0.0104245, 0.70703), (6.34e-06, 6.31472e-06, 8.85281e-07)),
    (3, 3): ((-0.00112142, 4.33099e-06, 0.0157628), (0.999892, 0, -0.0146884, 0), (1.47088e-06, 1.44e-06, 4.49118e-07)),
    (3, 4): ((-0.000801144, -1.7052e-05, 0.00761196), (0.998033, 0.0128625, -0.0554378, 0.0263073), (1.55453e-06, 1.45763e-06, 4.20205e-07)),
    (4, 1): ((-0.00132914, 1.00475e-08, 0.000319948), (0.92388, 0, 0.382683, 0), (1.1e-07, 7e-08, 5e-08)),
    (4, 2): ((-4.16197e-07, 0.00615758, 0.0209112), (0.70703, 0.0104245, 0.0104245, 0.70703), (6.34e-06, 6.31472e-06, 8.85281e-07)),
    (4, 3): ((-0.00112141, 4.34937e-06, 0.0157628), (0.999892, 0, -0.0146884, 0), (1.47088e-06, 1.44e-06, 4.49118e-07)),
    (4, 4): ((-0.000801413, -2.37496e-05, 0.00770949), (0.998083, 0.0137537, -0.0536109, 0.0276923), (1.58832e-06, 1.49181e-06, 4.20836e-07)),
    (5, 1): ((-0.00132914, 1.72348e-08, 0.000319969), (0.92388, 0, 0.382683, 0), (1.1e-07, 7e-08, 5e-08)),
    (5, 2): ((-4.14939e-07, 0.00615759, 0.0209112), (0.70703, 0.0104245, 0.0104245, 0.70703), (6.34e-06, 6.31472e-06, 8.85281e-07)),
    (5, 3): ((-0.00112141, 4.37031e-06, 0.0157628), (0.999892, 0, -0.0146884, 0), (1.47088e-06, 1.44e-06, 4.49118e-07)),
    (5, 4): ((-0.000805572, -1.62002e-05, 0.0077094), (0.998111, 0.0131911, -0.0538918, 0.0263751), (1.58815e-06, 1.49167e-06, 4.20431e-07)),
}
# fmt: on

# Torque limits [N m] (Menagerie unitree_g1) and velocity limits are in robot.py; armature
# [kg m^2] follows the rotor-inertia x gear^2 values used by public G1 MuJoCo models
# (mjlab/Menagerie classes): 7520-14 motor 0.01017752 (waist yaw), two 5020 motors 0.00721945 (waist
# roll/pitch), 5020 0.003609725 (shoulders, elbow, wrist roll), 4010 0.00425 (wrist pitch/yaw).
G1_FRC = {
    "waist_yaw_joint": 88.0, "waist_roll_joint": 50.0, "waist_pitch_joint": 50.0,
    "shoulder_pitch_joint": 25.0, "shoulder_roll_joint": 25.0, "shoulder_yaw_joint": 25.0,
    "elbow_joint": 25.0, "wrist_roll_joint": 25.0, "wrist_pitch_joint": 5.0,
    "wrist_yaw_joint": 5.0,
}  # fmt: skip
G1_ARMATURE = {
    "waist_yaw_joint": 0.01017752, "waist_roll_joint": 0.00721945,
    "waist_pitch_joint": 0.00721945, "shoulder_pitch_joint": 0.003609725,
    "shoulder_roll_joint": 0.003609725, "shoulder_yaw_joint": 0.003609725,
    "elbow_joint": 0.003609725, "wrist_roll_joint": 0.003609725,
    "wrist_pitch_joint": 0.00425, "wrist_yaw_joint": 0.00425,
}  # fmt: skip

# --- Wuji hand, right (wuji-description-release 2026.8.19, hand/body/mjcf/right.xml) --------
# finger -> list of (link, parent_suffix, pos, quat, range, frc, mass)
WUJI = {
    1: [
        (
            (0.0084399, 0.020587, 0.028893),
            (0.682219, -0.617669, 0.0805047, -0.382859),
            (0.0475, 1.6033),
            0.4452,
            0.0075,
        ),
        (
            (-0.0047549, -0.0058191, 0.014132),
            (0.726252, 0.290851, -0.0855912, -0.616958),
            (-0.1387, 0.9324),
            0.4259,
            0.0248,
        ),
        (
            (-0.000266705, 0.000991502, 0.0346656),
            (0.815739, 0.0150036, 0.0212382, 0.577836),
            (-0.4642, 1.5623),
            0.1888,
            0.0165,
        ),
        ((0, 0.0002, 0.0295), (1, 0, 0, 0), (-0.4699, 1.5568), 0.1468, 0.0206),
    ],
}
_F_REST = [  # finger 2-5 link2..link4 share geometry; (link1 pos, link1 quat, ranges, frc)
    (
        2,
        (-0.0058701, 0.029434, 0.091917),
        (0.991689, -0.0588295, -0.0292755, -0.110614),
        [(-0.1585, 1.5604), (-0.37, 0.37), (-0.4777, 1.5485), (-0.4683, 1.5753)],
        [0.6188, 0.1822, 0.2251, 0.217],
    ),
    (
        3,
        (-0.01046, 0.0074615, 0.089544),
        (0.999048, -1.26848e-05, -0.0436192, 0.000290547),
        [(-0.1644, 1.5516), (-0.37, 0.37), (-0.4739, 1.5512), (-0.4684, 1.5745)],
        [0.6494, 0.1827, 0.2078, 0.2018],
    ),
    (
        4,
        (-0.0076649, -0.013712, 0.084429),
        (0.997789, 0.0461019, -0.0405884, 0.0254002),
        [(-0.1554, 1.5585), (-0.37, 0.37), (-0.4765, 1.5487), (-0.4777, 1.5634)],
        [0.6389, 0.1832, 0.2249, 0.2044],
    ),
    (
        5,
        (-0.00226865, -0.0340011, 0.0742813),
        (0.990869, 0.0993173, -0.0383255, 0.0827362),
        [(-0.1626, 1.5585), (-0.37, 0.37), (-0.4768, 1.549), (-0.4683, 1.5735)],
        [0.6441, 0.1798, 0.2384, 0.1866],
    ),
]
for f, p1, q1, rngs, frcs in _F_REST:
    WUJI[f] = [
        (p1, q1, rngs[0], frcs[0], 0.0032),
        ((0.0022, 0, 0.00400001), (0.707107, 0, 0, 0.707107), rngs[1], frcs[1], 0.033),
        ((0, 0.00475, 0.0436177), (0.707012, 0, 0, -0.707202), rngs[2], frcs[2], 0.0165),
        ((0, -0.0002, 0.0295), (1, 0, 0, 0), rngs[3], frcs[3], 0.01718),
    ]
# Tip-link origin in link4 (Wuji URDF *_tip_link; tip-mesh pos in hand/body/mjcf/right.xml).
WUJI_TIP = {1: (-0.00105, -0.0002, 0.0313), 2: (-0.00105, 0.0002, 0.0267),
            3: (-0.00104909, 0.00020104, 0.0267), 4: (-0.00105961, 0.000190451, 0.0267),
            5: (-0.00104464, 0.00021131, 0.0267)}  # fmt: skip
# Armature (Wuji hand/body/mjcf/right.xml): 0.0005 on every joint1 and thumb joint2, 0.0002
# otherwise.
PALM_MASS = 0.16914
# Palm mesh bounding box (computed from Wuji hand/body/meshes/right/right_palm_link.STL):
# x -0.0178..0.0141, y -0.0429..0.0382, z -0.009..0.0958
PALM_BOX = ((-0.0178, 0.0141), (-0.0429, 0.0382), (-0.009, 0.0958))
# Mount (third-party estimate; Wuji ships no mount transform): palm origin at x = 0.0911 on
# *_wrist_yaw_link with rpy (0, pi/2, 0): palm +z (distal) along wrist +x.
MOUNT_POS = (0.0911, 0.0, 0.0)
MOUNT_QUAT = (0.7071068, 0.0, 0.7071068, 0.0)


def _fmt(v) -> str:
    return " ".join(f"{float(x):.8g}" for x in v)


def _box_inertia(mass: float, dims) -> tuple[float, float, float]:
    a, b, c = dims
    return (mass * (b * b + c * c) / 12, mass * (a * a + c * c) / 12, mass * (a * a + b * b) / 12)


def _inertial_xml(name: str, mass: float, dims) -> str:
    """The public model's inertial of a shared G1 body; the wrist yaw link's box estimate."""
    if name in G1_INERTIAL:
        pos, quat, public_mass, diag = G1_INERTIAL[name]
        assert abs(public_mass - mass) < 1e-9, name  # the chain table and the public model agree
        return (
            f'<inertial pos="{_fmt(pos)}" quat="{_fmt(quat)}" mass="{mass}" '
            f'diaginertia="{_fmt(diag)}"/>'
        )
    assert name.endswith("wrist_yaw_link"), name
    return (
        f'<inertial pos="{_fmt(WRIST_YAW_COM)}" mass="{mass}" '
        f'diaginertia="{_fmt(_box_inertia(mass, dims))}"/>'
    )


def _mirror_pos(p, side):
    return p if side == "right" else (p[0], -p[1], p[2])


def _mirror_quat(q, side):
    # Reflection y -> -y of a rotation: R' = M R M, i.e. (w, x, y, z) -> (w, -x, y, -z).
    return q if side == "right" else (q[0], -q[1], q[2], -q[3])


def _hand_xml(side: str, indent: str) -> str:
    out = []
    I = indent
    box_c = [0.5 * (lo + hi) for lo, hi in PALM_BOX]
    box_h = [0.5 * (hi - lo) for lo, hi in PALM_BOX]
    out.append(
        f'{I}<body name="{side}_palm_link" pos="{_fmt(MOUNT_POS)}" quat="{_fmt(MOUNT_QUAT)}">'
    )
    ppos, pquat, pdiag = WUJI_PALM_INERTIAL
    out.append(
        f'{I}  <inertial pos="{_fmt(_mirror_pos(ppos, side))}" '
        f'quat="{_fmt(_mirror_quat(pquat, side))}" mass="{PALM_MASS}" diaginertia="{_fmt(pdiag)}"/>'
    )
    out.append(
        f'{I}  <geom name="{side}_palm_visual" class="visual" type="box" '
        f'size="{_fmt(box_h)}" pos="{_fmt(_mirror_pos(box_c, side))}"/>'
    )
    out.append(
        f'{I}  <geom name="{side}_palm_collision" class="collision" type="box" '
        f'size="{_fmt(box_h)}" pos="{_fmt(_mirror_pos(box_c, side))}"/>'
    )
    out.append(f'{I}  <site name="{side}_palm" class="keypoint"/>')
    for f in range(1, 6):
        depth = I + "  "
        links = WUJI[f]
        for k, (pos, quat, rng, frc, mass) in enumerate(links, start=1):
            nxt = links[k][0] if k < 4 else WUJI_TIP[f]
            nxt = _mirror_pos(nxt, side)
            seg = np.asarray(nxt, dtype=float)
            length = float(np.linalg.norm(seg))
            r = 0.0085 if f == 1 else 0.0075
            ipos, iquat, idiag = WUJI_INERTIAL[(f, k)]
            armature = 0.0005 if (k == 1 or (f == 1 and k == 2)) else 0.0002
            name = f"{side}_finger{f}_link{k}"
            out.append(
                f'{depth}<body name="{name}" pos="{_fmt(_mirror_pos(pos, side))}" '
                f'quat="{_fmt(_mirror_quat(quat, side))}">'
            )
            out.append(
                f'{depth}  <inertial pos="{_fmt(_mirror_pos(ipos, side))}" '
                f'quat="{_fmt(_mirror_quat(iquat, side))}" mass="{mass}" '
                f'diaginertia="{_fmt(idiag)}"/>'
            )
            out.append(
                f'{depth}  <joint name="{side}_finger{f}_joint{k}" class="wuji_finger" '
                f'range="{_fmt(rng)}" actuatorfrcrange="{_fmt((-frc, frc))}" armature="{armature}"/>'
            )
            if length > 0.01:  # knuckle links (finger 2-5 link1, 4.6 mm) carry no geom
                fromto = _fmt((0, 0, 0, *seg))
                out.append(
                    f'{depth}  <geom name="{name}_visual" class="visual" type="capsule" '
                    f'size="{r}" fromto="{fromto}"/>'
                )
                out.append(
                    f'{depth}  <geom name="{name}_collision" class="collision" type="capsule" '
                    f'size="{r}" fromto="{fromto}"/>'
                )
            if k == 4:
                out.append(
                    f'{depth}  <site name="{side}_finger{f}_tip" class="keypoint" '
                    f'pos="{_fmt(_mirror_pos(WUJI_TIP[f], side))}"/>'
                )
            depth += "  "
        for _k in range(4, 0, -1):
            depth = depth[:-2]
            out.append(f"{depth}</body>")
    out.append(f"{I}</body>")
    return "\n".join(out)


def _arm_xml(side: str, indent: str) -> str:
    chain = [c for c in G1_CHAIN if c[0].startswith(side)]
    out = []
    depth = indent
    for name, _parent, pos, quat, joint, axis, rng, mass, dims in chain:
        key = joint.split("_", 1)[1]
        out.append(f'{depth}<body name="{name}" pos="{_fmt(pos)}" quat="{_fmt(quat)}">')
        out.append(f"{depth}  {_inertial_xml(name, mass, dims)}")
        out.append(
            f'{depth}  <joint name="{joint}" axis="{_fmt(axis)}" range="{_fmt(rng)}" '
            f'actuatorfrcrange="{_fmt((-G1_FRC[key], G1_FRC[key]))}" armature="{G1_ARMATURE[key]}"/>'
        )
        s = 1.0 if side == "left" else -1.0
        if key == "shoulder_pitch_joint":
            out.append(
                f'{depth}  <geom class="visual" type="cylinder" size="0.035 0.025" '
                f'pos="0 {s * 0.02:g} 0" zaxis="0 1 0"/>'
            )
        elif key == "shoulder_roll_joint":
            out.append(f'{depth}  <site name="{side}_shoulder" class="keypoint"/>')
            out.append(
                f'{depth}  <geom class="visual" type="capsule" size="0.032" fromto="0 0 0 0 0 -0.06"/>'
            )
        elif key == "shoulder_yaw_joint":
            out.append(
                f'{depth}  <geom name="{side}_upper_arm_visual" class="visual" type="capsule" '
                f'size="0.035" fromto="0 0 0.03 0 0 -0.08"/>'
            )
            out.append(
                f'{depth}  <geom name="{side}_upper_arm_collision" class="collision" '
                f'type="capsule" size="0.035" fromto="0 0 -0.0 0 0 -0.06"/>'
            )
        elif key == "elbow_joint":
            out.append(f'{depth}  <site name="{side}_elbow" class="keypoint"/>')
            out.append(
                f'{depth}  <geom name="{side}_forearm_visual" class="visual" type="capsule" '
                f'size="0.035" fromto="-0.01 0 -0.01 0.09 0 -0.01"/>'
            )
            out.append(
                f'{depth}  <geom name="{side}_forearm_collision" class="collision" type="capsule" '
                f'size="0.035" fromto="0.02 0 -0.01 0.09 0 -0.01"/>'
            )
        elif key == "wrist_pitch_joint":
            out.append(
                f'{depth}  <geom name="{side}_wrist_visual" class="visual" type="capsule" '
                f'size="0.03" fromto="-0.01 0 0 0.05 0 0"/>'
            )
            out.append(
                f'{depth}  <geom name="{side}_wrist_collision" class="collision" type="capsule" '
                f'size="0.03" fromto="0.0 0 0 0.04 0 0"/>'
            )
        elif key == "wrist_yaw_joint":
            # Wrist keypoint: the hand's rotation centre, oriented like the palm frame.
            out.append(
                f'{depth}  <site name="{side}_wrist" class="keypoint" quat="{_fmt(MOUNT_QUAT)}"/>'
            )
            # Wuji docking adapter: 28 x 25.5 x 49.6 mm (extents computed from Wuji's
            # unitree-g1-docking-adapter.stl), between the G1 flange (x = 0.0415) and the palm
            # origin (x = 0.0911).
            out.append(
                f'{depth}  <geom name="{side}_adapter_visual" class="visual" type="box" '
                f'size="0.0248 0.0128 0.014" pos="0.0663 0 0" material="dark"/>'
            )
            out.append(_hand_xml(side, depth + "  "))
        else:
            out.append(f'{depth}  <geom class="visual" type="sphere" size="0.03"/>')
        depth += "  "
    for _ in chain:
        depth = depth[:-2]
        out.append(f"{depth}</body>")
    return "\n".join(out)


def build() -> str:
    torso = [c for c in G1_CHAIN if not c[0].startswith(("left", "right"))]
    body = []
    depth = "    "
    body.append(f'{depth}<body name="pelvis" pos="0 0 0.793" childclass="g1_wuji">')
    body.append(f"{depth}  {_inertial_xml('pelvis', 3.813, None)}")
    body.append(
        f'{depth}  <geom name="pelvis_collision" class="collision" type="sphere" size="0.07" pos="0 0 -0.08"/>'
    )
    body.append(f'{depth}  <geom class="visual" type="sphere" size="0.07" pos="0 0 -0.08"/>')
    body.append(
        f'{depth}  <geom name="stand" class="visual" type="cylinder" size="0.03 0.36" '
        f'pos="0 0 -0.45" material="dark"/>'
    )
    depth += "  "
    for name, _parent, pos, quat, joint, axis, rng, mass, dims in torso:
        key = joint
        body.append(f'{depth}<body name="{name}" pos="{_fmt(pos)}" quat="{_fmt(quat)}">')
        body.append(f"{depth}  {_inertial_xml(name, mass, dims)}")
        body.append(
            f'{depth}  <joint name="{joint}" axis="{_fmt(axis)}" range="{_fmt(rng)}" '
            f'actuatorfrcrange="{_fmt((-G1_FRC[key], G1_FRC[key]))}" armature="{G1_ARMATURE[key]}"/>'
        )
        if name == "torso_link":
            body += [
                f'{depth}  <site name="torso" class="keypoint"/>',
                f'{depth}  <geom name="torso_visual" class="visual" type="capsule" size="0.09" fromto="0.01 0 0.08 0.01 0 0.2"/>',
                f'{depth}  <geom name="torso_collision" class="collision" type="capsule" size="0.09" fromto="0.01 0 0.08 0.01 0 0.2"/>',
                f'{depth}  <geom name="neck_visual" class="visual" type="cylinder" size="0.03 0.04" pos="0 0 0.34"/>',
                f'{depth}  <geom name="head_visual" class="visual" type="sphere" size="0.06" pos="0 0 0.43" material="dark"/>',
                f'{depth}  <geom name="head_collision" class="collision" type="sphere" size="0.06" pos="0 0 0.43"/>',
                f'{depth}  <site name="head" class="keypoint" pos="0 0 0.43"/>',
            ]
            body.append(_arm_xml("left", depth + "  "))
            body.append(_arm_xml("right", depth + "  "))
        else:
            body.append(f'{depth}  <geom class="visual" type="cylinder" size="0.04 0.02"/>')
        depth += "  "
    for _ in range(len(torso) + 1):
        depth = depth[:-2]
        body.append(f"{depth}</body>")

    excludes = []
    for side in ("left", "right"):
        for f in range(1, 6):
            excludes.append(
                f'    <exclude body1="{side}_palm_link" body2="{side}_finger{f}_link2"/>'
            )
        excludes.append(f'    <exclude body1="{side}_palm_link" body2="{side}_finger1_link3"/>')
        excludes.append(f'    <exclude body1="{side}_wrist_pitch_link" body2="{side}_palm_link"/>')
        excludes.append(f'    <exclude body1="{side}_elbow_link" body2="{side}_wrist_pitch_link"/>')
        excludes.append(f'    <exclude body1="torso_link" body2="{side}_shoulder_yaw_link"/>')

    return f"""<!-- GENERATED by build_g1_wuji.py; edit that script, not this file (see README.md). -->
<mujoco model="g1_wuji">
  <compiler angle="radian" autolimits="true"/>

  <option timestep="0.002" integrator="implicitfast"/>

  <default>
    <default class="g1_wuji">
      <joint damping="0.1" frictionloss="0.05"/>
      <site size="0.008" rgba="1 0 0 1" group="5"/>
      <default class="wuji_finger">
        <joint axis="0 1 0" damping="0.005" frictionloss="0"/>
      </default>
      <default class="keypoint">
        <site size="0.006" rgba="0.1 0.8 0.1 1" group="5"/>
      </default>
      <default class="visual">
        <geom group="2" contype="0" conaffinity="0" density="0" material="metal"/>
      </default>
      <default class="collision">
        <geom group="3" contype="1" conaffinity="1" density="0" condim="3" friction="0.8 0.02 0.01"
          rgba="0.9 0.3 0.3 0.4"/>
      </default>
    </default>
  </default>

  <asset>
    <material name="metal" rgba="0.7 0.7 0.72 1"/>
    <material name="dark" rgba="0.2 0.2 0.22 1"/>
  </asset>

  <worldbody>
{chr(10).join(body)}
  </worldbody>

  <contact>
{chr(10).join(excludes)}
  </contact>

  <keyframe>
    <key name="home" qpos="{_fmt(_home_qpos())}"/>
  </keyframe>
</mujoco>
"""


def _home_qpos() -> list[float]:
    """All joints at 0 except the hand joints clamped into range (thumb joint1 > 0)."""
    q = [0.0] * 3  # waist
    for _side in ("left", "right"):
        q += [0.0] * 7
        for f in range(1, 6):
            for _pos, _quat, rng, _frc, _mass in WUJI[f]:
                q.append(min(max(0.0, rng[0]), rng[1]))
    return q


if __name__ == "__main__":
    (HERE / "g1_wuji.xml").write_text(build())
    print(f"wrote {HERE / 'g1_wuji.xml'}")
