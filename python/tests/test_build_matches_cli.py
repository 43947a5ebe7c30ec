"""confmap.build gives the command line's bits, clearance, header and file, byte for byte,
for the bundled scenes; confmap.open reads the command line's file to the same arrays."""

import os

import numpy as np
import pytest

import confmap
from conftest import ROOT, cli

CASES = [
    ("meshes/double_turret/scene_5deg.toml", {"clearance": True}, None),
    ("meshes/double_turret/scene_5deg.toml", {"certified": True}, None),
    ("meshes/double_turret/scene.toml", {}, None),
    ("meshes/double_turret/scene_urdf_5deg.toml", {}, None),
    ("meshes/dual_arm_scara/scene.toml", {"clearance": True}, None),
    ("meshes/dual_arm_cell/scene.toml", {}, None),
    ("meshes/triple_turret/scene.toml", {"clearance": True}, "pair23"),
]


def cli_build(scene, out, opts, group):
    flags = [f"--{k}" for k, v in opts.items() if v]
    cli("build", ROOT / scene, "-o", out, "--backend", "cpu", *flags)
    return out.with_name(f"{out.stem}-{group}.cspace") if group else out


def same_arrays(a, b):
    assert a.shape == b.shape and a.dtype == b.dtype
    assert np.array_equal(a.view(np.uint8), b.view(np.uint8)), "arrays differ"


@pytest.mark.parametrize("scene,opts,group", CASES, ids=lambda c: str(c))
def test_build_is_the_cli_file(tmp_path, scene, opts, group):
    ref_path = cli_build(scene, tmp_path / "cli.cspace", opts, group)
    ref = confmap.open(ref_path, check=True)
    cs = confmap.build(ROOT / scene, backend="cpu", group=group, **opts)
    assert cs.shape == ref.shape == [a["count"] for a in ref.axes]
    assert len(cs) == int(np.prod(cs.shape))
    same_arrays(cs.packed, ref.packed)
    assert np.array_equal(cs.occupancy, ref.occupancy)
    if opts.get("clearance"):
        same_arrays(cs.clearance, ref.clearance)
    else:
        assert cs.clearance is None and ref.clearance is None
    assert cs.colliding == ref.colliding > 0
    h, r = cs.header, ref.header
    assert h.pop("sections") == {} and r.pop("sections")
    assert h == r
    out = tmp_path / "py.cspace"
    cs.save(out)
    assert out.read_bytes() == ref_path.read_bytes()
    assert cs.header["sections"] == ref.header["sections"]


def test_scene_is_the_cli_scene_json():
    import json

    path = ROOT / "meshes/double_turret/scene_urdf_5deg.toml"
    _, out, _ = cli("scene", path, "--json")
    want = json.loads(out)
    s = confmap.Scene.load(path)
    assert (s.joints, s.bodies, s.pairs) == (want["joints"], want["bodies"], want["pairs"])
    assert s.name == want["scene"] and s.sha256 == want["sha256"]
    cs = confmap.build(s, backend="cpu")
    assert cs.header["scene_sha256"] == s.sha256


def test_shard_is_the_cli_shard(tmp_path):
    scene = ROOT / "meshes/double_turret/scene_5deg.toml"
    cli("build", scene, "--shard", "1/3", "-o", tmp_path / "part.cspace", "--backend", "cpu")
    cs = confmap.build(scene, backend="cpu", shard=(1, 3))
    cs.save(tmp_path / "py.cspace")
    assert (tmp_path / "py.cspace").read_bytes() == (tmp_path / "part.cspace").read_bytes()
    assert np.array_equal(confmap.build(scene, backend="cpu", shard="1/3").packed, cs.packed)


def test_gpu_backend_agrees_outside_the_band():
    """backend="gpu" on any adapter (CI: lavapipe/llvmpipe, CONFMAP_REQUIRE_GPU=1)."""
    scene = ROOT / "meshes/double_turret/scene_5deg.toml"
    try:
        g = confmap.build(scene, backend="gpu")
    except confmap.GpuError as e:
        if os.environ.get("CONFMAP_REQUIRE_GPU") == "1":
            raise
        pytest.skip(f"no GPU adapter: {e}")
    c = confmap.build(scene, backend="cpu")
    assert g.header["backend"] == "gpu"
    differ = int(np.unpackbits((g.packed ^ c.packed).view(np.uint8)).sum())
    assert differ <= max(c.header["band"], g.header["band"]), differ
