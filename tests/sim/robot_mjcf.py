"""A self-contained G1 upper body + two Wuji-style hands as an MJCF string, for tests and benches.

Numbers: the G1 rev 1.0 upper-body chain of MuJoCo Menagerie `unitree_g1/g1.xml` and the Wuji
right hand (`hand/body/mjcf/right.xml`, release 2026.8.19; the left hand mirrored through the
body's xz-plane), mounted with the third-party estimate (palm at x = 0.0911 m on
`*_wrist_yaw_link`, palm +z along the wrist +x).
Geometry is coarse capsules carrying the links' masses. It is a fixture, not the project's
robot model (that is the embedded MJCF of `robostar_core.robot`); the simulator handles both
by joint name.
"""

from __future__ import annotations

import math

# body, parent, pos, quat, joint, axis, range, mass, torque limit
_ARM = [
    (
        "shoulder_pitch",
        "torso_link",
        (0.0039563, 0.10022, 0.24778),
        (0.990264, 0.139201, 1.38722e-05, -9.86868e-05),
        (0, 1, 0),
        (-3.0892, 2.6704),
        0.718,
        25,
    ),
    (
        "shoulder_roll",
        "shoulder_pitch",
        (0, 0.038, -0.013831),
        (0.990268, -0.139172, 0, 0),
        (1, 0, 0),
        (-1.5882, 2.2515),
        0.643,
        25,
    ),
    (
        "shoulder_yaw",
        "shoulder_roll",
        (0, 0.00624, -0.1032),
        (1, 0, 0, 0),
        (0, 0, 1),
        (-2.618, 2.618),
        0.734,
        25,
    ),
    (
        "elbow",
        "shoulder_yaw",
        (0.015783, 0, -0.080518),
        (1, 0, 0, 0),
        (0, 1, 0),
        (-1.0472, 2.0944),
        0.6,
        25,
    ),
    (
        "wrist_roll",
        "elbow",
        (0.1, 0.00188791, -0.01),
        (1, 0, 0, 0),
        (1, 0, 0),
        (-1.97222, 1.97222),
        0.085445,
        25,
    ),
    (
        "wrist_pitch",
        "wrist_roll",
        (0.038, 0, 0),
        (1, 0, 0, 0),
        (0, 1, 0),
        (-1.61443, 1.61443),
        0.48405,
        5,
    ),
    (
        "wrist_yaw",
        "wrist_pitch",
        (0.046, 0, 0),
        (1, 0, 0, 0),
        (0, 0, 1),
        (-1.61443, 1.61443),
        0.254576,
        5,
    ),
]
# capsule fromto per arm link (in the link frame), Menagerie-like
_ARM_GEOM = {
    "shoulder_pitch": (0, 0, 0, 0, 0.03, -0.01),
    "shoulder_roll": (0, 0, 0, 0, 0.005, -0.09),
    "shoulder_yaw": (0, 0, -0.08, 0, 0, 0.0),
    "elbow": (-0.01, 0, -0.01, 0.08, 0, -0.01),
    "wrist_roll": (0, 0, 0, 0.03, 0, 0),
    "wrist_pitch": (-0.01, 0, 0, 0.04, 0, 0),
    "wrist_yaw": (0, 0, 0, 0.03, 0, 0),
}

# Wuji right hand: finger -> [(pos, quat, range, torque limit, mass)] for links 1..4
_HAND = {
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
_FINGER_ROOT = {
    2: (
        (-0.0058701, 0.029434, 0.091917),
        (0.991689, -0.0588295, -0.0292755, -0.110614),
        (-0.1585, 1.5604),
        0.6188,
    ),
    3: (
        (-0.01046, 0.0074615, 0.089544),
        (0.999048, -1.26848e-05, -0.0436192, 0.000290547),
        (-0.1644, 1.5516),
        0.6494,
    ),
    4: (
        (-0.0076649, -0.013712, 0.084429),
        (0.997789, 0.0461019, -0.0405884, 0.0254002),
        (-0.1554, 1.5585),
        0.6389,
    ),
    5: (
        (-0.00226865, -0.0340011, 0.0742813),
        (0.990869, 0.0993173, -0.0383255, 0.0827362),
        (-0.1626, 1.5585),
        0.6441,
    ),
}
for _f, (_pos, _quat, _rng, _tau) in _FINGER_ROOT.items():
    _HAND[_f] = [
        (_pos, _quat, _rng, _tau, 0.0032),
        ((0.0022, 0, 0.004), (0.707107, 0, 0, 0.707107), (-0.37, 0.37), 0.18, 0.033),
        ((0, 0.00475, 0.0436177), (0.707012, 0, 0, -0.707202), (-0.4777, 1.5485), 0.2078, 0.0165),
        ((0, -0.0002, 0.0295), (1, 0, 0, 0), (-0.4683, 1.5634), 0.1866, 0.01718),
    ]


def _fmt(values: tuple[float, ...]) -> str:
    return " ".join(f"{v:.7g}" for v in values)


def _mirror_pos(p: tuple[float, ...], side: str) -> tuple[float, ...]:
    return p if side == "right" else (p[0], -p[1], p[2])


def _mirror_quat(q: tuple[float, ...], side: str) -> tuple[float, ...]:
    # reflection through the xz-plane: (w, x, y, z) -> (w, -x, y, -z)
    return q if side == "right" else (q[0], -q[1], q[2], -q[3])


def _hand(side: str) -> str:
    out = [
        f'<body name="{side}_palm_link" pos="0.0911 0 0" '
        f'quat="{math.cos(math.pi / 4):.7g} 0 {math.sin(math.pi / 4):.7g} 0">',
        '<geom type="box" size="0.015 0.04 0.05" pos="0 0 0.045" mass="0.169" '
        'contype="2" conaffinity="1"/>',
    ]
    for finger, links in _HAND.items():
        closes = 0
        for k, (pos, quat, rng, tau, mass) in enumerate(links, start=1):
            out.append(
                f'<body name="{side}_finger{finger}_link{k}" pos="{_fmt(_mirror_pos(pos, side))}" '
                f'quat="{_fmt(_mirror_quat(quat, side))}">'
            )
            out.append(
                f'<joint name="{side}_finger{finger}_joint{k}" axis="0 1 0" '
                f'range="{_fmt(rng)}" actuatorfrcrange="{-tau:.5g} {tau:.5g}"/>'
            )
            length = 0.012 if k in (1, 2) and finger != 1 else 0.022
            out.append(
                f'<geom type="capsule" size="0.007" fromto="0 0 0 0 0 {length}" mass="{mass}"'
                ' contype="0" conaffinity="0"/>'
            )
            closes += 1
        out.append("</body>" * closes)
    out.append("</body>")
    return "\n".join(out)


def _arm(side: str) -> str:
    sign = 1 if side == "left" else -1
    out = []
    for name, _parent, pos, quat, axis, rng, mass, tau in _ARM:
        p = (pos[0], sign * pos[1], pos[2])
        q = (quat[0], sign * quat[1], quat[2], sign * quat[3])
        r = rng
        if side == "right" and name == "shoulder_roll":
            r = (-rng[1], -rng[0])
        g = _ARM_GEOM[name]
        out.append(f'<body name="{side}_{name}_link" pos="{_fmt(p)}" quat="{_fmt(q)}">')
        out.append(
            f'<joint name="{side}_{name}_joint" axis="{_fmt(axis)}" range="{_fmt(r)}" '
            f'actuatorfrcrange="{-tau} {tau}"/>'
        )
        # arm links collide with the torso and the floor only (contype 2 / conaffinity 1); the
        # shoulder links, which touch the torso at rest, not at all
        contact = (
            'contype="0" conaffinity="0"' if "shoulder" in name else 'contype="2" conaffinity="1"'
        )
        out.append(
            f'<geom type="capsule" size="0.03" mass="{mass}" {contact} '
            f'fromto="{_fmt((g[0], sign * g[1], g[2], g[3], sign * g[4], g[5]))}"/>'
        )
    out.append(_hand(side))
    out.append("</body>" * len(_ARM))
    return "\n".join(out)


def robot_mjcf(*, hands: bool = True, free_base: bool = True) -> str:
    """MJCF text of the test robot: pelvis (optionally on a free joint), waist, torso, two arms.

    Args:
        hands: Attach the two 20-DoF hands (57 joints in all, 17 without).
        free_base: Give the pelvis a free joint (the simulator removes it for a fixed base).
    """
    arms = _arm("left") + "\n" + _arm("right")
    if not hands:
        arms = arms.replace(_hand("left"), "").replace(_hand("right"), "")
    free = '<freejoint name="floating_base_joint"/>' if free_base else ""
    return f"""<mujoco model="g1_wuji_test">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002"/>
  <worldbody>
    <light pos="0 0 3" dir="0 0 -1"/>
    <geom name="floor" type="plane" size="2 2 0.1" rgba="0.8 0.8 0.8 1"
          contype="1" conaffinity="3"/>
    <body name="pelvis" pos="0 0 0.793">
      {free}
      <geom type="sphere" size="0.07" pos="0 0 -0.08" mass="3.8" contype="0" conaffinity="0"/>
      <body name="waist_yaw_link">
        <joint name="waist_yaw_joint" axis="0 0 1" range="-2.618 2.618"
               actuatorfrcrange="-88 88"/>
        <geom type="sphere" size="0.02" mass="0.214" contype="0" conaffinity="0"/>
        <body name="waist_roll_link" pos="-0.0039635 0 0.044">
          <joint name="waist_roll_joint" axis="1 0 0" range="-0.52 0.52"
                 actuatorfrcrange="-50 50"/>
          <geom type="sphere" size="0.02" mass="0.086" contype="0" conaffinity="0"/>
          <body name="torso_link">
            <joint name="waist_pitch_joint" axis="0 1 0" range="-0.52 0.52"
                   actuatorfrcrange="-50 50"/>
            <geom type="capsule" size="0.09" fromto="0.01 0 0.08 0.01 0 0.2" mass="7.818"
                  contype="1" conaffinity="2"/>
            <geom type="sphere" size="0.06" pos="0 0 0.43" mass="0.1" contype="1" conaffinity="2"/>
            {arms}
          </body>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
"""
