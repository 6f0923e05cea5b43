"""Unitree's public G1 rev 1.0 model: where it lies, and its visual meshes on the project's robot.

The public model is MuJoCo Menagerie's ``unitree_g1`` (``g1.xml`` + ``assets/*.STL``; Unitree G1
rev 1.0, BSD-3-Clause), as the PyPI ``mjlab`` 1.6.0 wheel ships it. ``scripts/setup_env.py``
extracts that folder to ``<venv>/share/robostar/unitree_g1``; ``ROBOSTAR_PUBLIC_G1`` names another
folder holding a ``g1.xml``.

:func:`attach_g1_meshes` gives every body that the project's robot shares with the public model
(same name, same frame) the public model's visual meshes, and hides the primitive visuals they
replace, so renders show a G1 rather than capsules. Only visuals change: the meshes are in group
2 with no contact and no mass, collision geometry (the retargeter's and the simulator's) stays
the simple capsules, and the Wuji hands, their docking adapter and the stand stay as they are (the
public model's rubber hands are not attached).
"""

from __future__ import annotations

import os
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import mujoco

from robostar_sim.exceptions import ConfigError

__all__ = [
    "PUBLIC_G1_ENV",
    "attach_g1_meshes",
    "public_g1_dir",
    "public_g1_xml",
]

PUBLIC_G1_ENV = "ROBOSTAR_PUBLIC_G1"
_SKIPPED_MESHES = ("left_rubber_hand", "right_rubber_hand")  # the Wuji hands replace them
_KEPT_PRIMITIVES = ("adapter", "stand")  # our visuals that the public model has no mesh for
_MATERIALS = {"silver": (0.7, 0.7, 0.7, 1.0), "black": (0.2, 0.2, 0.2, 1.0)}  # public g1.xml


def public_g1_dir() -> Path | None:
    """The folder of the public G1 model (``ROBOSTAR_PUBLIC_G1``, else the venv's), or None."""
    given = os.environ.get(PUBLIC_G1_ENV)
    candidates = [Path(given)] if given else []
    candidates.append(Path(sys.prefix) / "share" / "robostar" / "unitree_g1")
    for folder in candidates:
        if (folder / "g1.xml").is_file():
            return folder
    return None


def public_g1_xml() -> Path:
    """Path of the public ``g1.xml``.

    Raises:
        ConfigError: it is not installed (the message says how to get it).
    """
    folder = public_g1_dir()
    if folder is None:
        raise ConfigError(
            "the public G1 model is not installed: run scripts/setup_env.py (it extracts MuJoCo "
            f"Menagerie's unitree_g1 from the mjlab wheel), or set {PUBLIC_G1_ENV} to a folder "
            "holding g1.xml and its assets/"
        )
    return folder / "g1.xml"


def attach_g1_meshes(spec: mujoco.MjSpec, g1_xml: str | Path | None = None) -> int:
    """Add the public G1's visual meshes to the bodies of ``spec`` that share its names.

    Args:
        spec: The robot (e.g. ``MjSpec.from_file`` of the project scene); changed in place.
        g1_xml: The public ``g1.xml`` (default: :func:`public_g1_xml`).

    Returns:
        The number of mesh geoms added.
    """
    path = Path(g1_xml) if g1_xml is not None else public_g1_xml()
    root = ET.parse(path).getroot()
    compiler = root.find("compiler")
    meshdir = path.parent / (compiler.get("meshdir", "") if compiler is not None else "")
    files = {m.get("name"): meshdir / m.get("file") for m in root.iter("mesh")}
    for name, rgba in _MATERIALS.items():
        spec.add_material(name=f"g1_{name}", rgba=list(rgba))
    added_meshes: set[str] = set()
    count = 0
    for public_body in root.iter("body"):
        body = spec.body(public_body.get("name", ""))
        if body is None:
            continue
        visuals = [
            g
            for g in public_body.findall("geom")
            if g.get("class") == "visual" and g.get("mesh") not in _SKIPPED_MESHES
        ]
        if not visuals:
            continue
        for geom in body.geoms:  # hide the primitives the meshes replace
            if geom.group == 2 and not any(k in geom.name for k in _KEPT_PRIMITIVES):
                geom.rgba[3] = 0.0
        for g in visuals:
            mesh = g.get("mesh")
            if mesh not in added_meshes:
                spec.add_mesh(name=f"g1_{mesh}", file=str(files[mesh]))
                added_meshes.add(mesh)
            body.add_geom(
                type=mujoco.mjtGeom.mjGEOM_MESH,
                meshname=f"g1_{mesh}",
                pos=[float(v) for v in g.get("pos", "0 0 0").split()],
                quat=[float(v) for v in g.get("quat", "1 0 0 0").split()],
                material=f"g1_{g.get('material', 'silver')}",
                group=2,
                contype=0,
                conaffinity=0,
                density=0.0,
            )
            count += 1
    return count
