"""Model-file integrity: the manifest catches missing, truncated and edited files."""

from __future__ import annotations

from pathlib import Path

import pytest

from robostar_generator.assets import AssetIntegrityError, verify, write_manifest


def make(root: Path) -> Path:
    (root / "generator").mkdir(parents=True)
    (root / "generator" / "weights.pt").write_bytes(b"\x00\x01" * 1000)
    (root / "generator" / "generator.json").write_text('{"format": 1}')
    write_manifest(root)
    return root


def test_intact_files_verify(tmp_path: Path) -> None:
    manifest = verify(make(tmp_path))
    assert set(manifest["files"]) == {"generator/weights.pt", "generator/generator.json"}
    assert manifest["total_bytes"] == 2000 + 13


@pytest.mark.parametrize(
    ("damage", "message"),
    [
        (lambda p: p.write_bytes(b"\x00\x02" * 1000), "sha256 differs"),
        (lambda p: p.write_bytes(b"version https://git-lfs"), "bytes, expected 2000"),
        (lambda p: p.unlink(), "missing"),
    ],
)
def test_damaged_files_are_named(tmp_path: Path, damage, message: str) -> None:
    root = make(tmp_path)
    damage(root / "generator" / "weights.pt")
    with pytest.raises(AssetIntegrityError, match=f"weights.pt: .*{message}"):
        verify(root)


def test_no_manifest(tmp_path: Path) -> None:
    with pytest.raises(AssetIntegrityError, match=r"MANIFEST\.json is missing"):
        verify(tmp_path)
