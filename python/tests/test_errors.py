"""Bad input raises InputError (a ValueError) and failures a Failure (a RuntimeError), each
with the message the command line prints after `error: `."""

import json
import os
import shutil

import numpy as np
import pytest

import confmap
from conftest import ROOT, axis, cli, cli_error, write_cspace

SCENE_5 = ROOT / "meshes/double_turret/scene_5deg.toml"


def test_classes():
    assert issubclass(confmap.InputError, ValueError)
    for c in (confmap.Failure, confmap.GpuError, confmap.NoPath, confmap.WriteError):
        assert issubclass(c, RuntimeError)
    for c in (confmap.GpuError, confmap.NoPath, confmap.WriteError):
        assert issubclass(c, confmap.Failure)


@pytest.mark.parametrize(
    "replace,by",
    [
        ("safe_distance", "safe_distanse"),                 # unknown field
        ('mesh = "../parts/gun.stl"', 'mesh = "../parts/none.stl"'),  # missing mesh
        ("step = 5.0", "step = 7.0"),                       # non-integral grid
        ('parent = "t1"', 'parent = "nope"'),               # unknown parent
    ],
)
def test_bad_scene_has_the_cli_message(tmp_path, replace, by):
    text = SCENE_5.read_text()
    if replace not in text:
        pytest.fail(f"{replace!r} not in {SCENE_5}: update this test")
    sub = tmp_path / "sc"
    sub.mkdir()
    shutil.copytree(ROOT / "meshes/parts", tmp_path / "parts")
    p = sub / "scene.toml"
    p.write_text(text.replace(replace, by, 1))
    code, msg = cli_error("build", p, "-o", tmp_path / "x.cspace", "--backend", "cpu")
    assert code == 2
    with pytest.raises(confmap.InputError) as e:
        confmap.build(p, backend="cpu")
    assert str(e.value) == msg
    with pytest.raises(ValueError) as e2:
        confmap.Scene.load(p)
    assert str(e2.value) == msg
    assert not (tmp_path / "x.cspace").exists()


def test_bad_options_have_the_cli_message(tmp_path):
    # `--backend` is checked by clap's value parser on the command line (clap's own wording,
    # exit 2); the library's message names the value and the choices as well.
    code, msg = cli_error("build", SCENE_5, "--backend", "bogus", "-o", tmp_path / "x.cspace")
    assert code == 2 and "bogus" in msg
    with pytest.raises(confmap.InputError) as e:
        confmap.build(SCENE_5, backend="bogus")
    assert "`bogus`" in str(e.value) and "auto, gpu, cpu, reference" in str(e.value)
    _, msg = cli_error("build", SCENE_5, "--shard", "3/3", "-o", tmp_path / "x.cspace")
    with pytest.raises(confmap.InputError) as e:
        confmap.build(SCENE_5, shard=(3, 3))
    assert str(e.value) == msg


def small_file(tmp_path):
    cs = confmap.build(ROOT / "meshes/dual_arm_scara/scene.toml", backend="cpu", clearance=True)
    f = tmp_path / "ok.cspace"
    cs.save(f)
    return f


@pytest.mark.parametrize("damage", ["magic", "truncate", "header_json"])
def test_bad_file_has_the_cli_message(tmp_path, damage):
    b = bytearray(small_file(tmp_path).read_bytes())
    if damage == "magic":
        b[0:8] = b"NOTCSPAC"
    elif damage == "truncate":
        b = b[: len(b) // 2]
    else:
        b[20] = ord("!")
    f = tmp_path / "bad.cspace"
    f.write_bytes(bytes(b))
    code, msg = cli_error("inspect", f)
    assert code == 2
    with pytest.raises(confmap.InputError) as e:
        confmap.open(f)
    assert str(e.value) == msg


def test_corrupted_section_found_by_check_not_by_open(tmp_path):
    b = bytearray(small_file(tmp_path).read_bytes())
    b[-3] ^= 0x40  # a clearance byte
    f = tmp_path / "crc.cspace"
    f.write_bytes(bytes(b))
    _, msg = cli_error("inspect", f)
    assert "CRC-32 mismatch" in msg
    cs = confmap.open(f)  # lazy: the header is fine
    with pytest.raises(confmap.InputError) as e:
        cs.check()
    assert str(e.value) == msg
    with pytest.raises(confmap.InputError) as e:
        confmap.open(f, check=True)
    assert str(e.value) == msg


def test_query_outside_the_grid_has_the_cli_message(tmp_path):
    f = small_file(tmp_path)
    cs = confmap.open(f)
    a = cs.axes[1]
    assert not a["wrap"]
    at = [0.0] * len(cs.shape)
    at[1] = a["min"] - 3 * a["step"]
    _, msg = cli_error("query", f, "--at", ",".join(map(str, at)))
    with pytest.raises(confmap.InputError) as e:
        cs.query(at)
    assert str(e.value) == msg.replace(str(f), str(f))
    _, msg = cli_error("query", f, "--at", "1,2")
    with pytest.raises(confmap.InputError) as e:
        cs.query([1, 2])
    assert str(e.value) == msg
    with pytest.raises(confmap.InputError) as e:
        cs.query(np.array([[a["min"] for a in cs.axes], at]))
    assert str(e.value).startswith("angles[1]: --at: ")


def test_plan_errors_have_the_cli_messages(tmp_path):
    cs = confmap.build(SCENE_5, backend="cpu")
    f = tmp_path / "p.cspace"
    cs.save(f)
    occ = cs.occupancy
    hit = np.argwhere(occ)[0]
    start = [a["min"] + i * a["step"] for a, i in zip(cs.axes, hit)]
    free = [40.0, -10.0, 320.0, 50.0]
    csv = lambda v: ",".join(map(str, v))
    _, msg = cli_error("plan", f, "--start", csv(start), "--target", csv(free))
    # The command line names the file by its path, a build by its scene.
    opened = confmap.open(f)
    with pytest.raises(confmap.InputError) as e:
        opened.plan(start, free)
    assert str(e.value) == msg
    _, msg = cli_error("plan", f, "--start", csv(free), "--target", csv(free), "--method", "astar")
    with pytest.raises(confmap.InputError) as e:
        opened.plan(free, free, method="astar")
    assert str(e.value) == msg


def test_no_path_raises_no_path_with_the_cli_message(tmp_path):
    # A wrap axis cut in two by walls at 0° and 180° (as tests/plan_cli.rs).
    axes = [axis("t", 72, 5.0, True), axis("e", 8, 5.0)]
    words = bytearray(8 * ((72 * 8 + 63) // 64))
    for e in range(8):
        for t in (0, 36):
            i = t * 8 + e
            words[i // 8] |= 1 << (i % 8)
    f = write_cspace(tmp_path / "wall.cspace", axes, bytes(words))
    cs = confmap.open(f, check=True)
    for method in ("full", "rct"):
        code, out, _ = cli("plan", f, "--start", "90,0", "--target", "270,0", "--method", method, "--json", check=False)
        assert code == 1
        with pytest.raises(confmap.NoPath) as e:
            cs.plan([90, 0], [270, 0], method=method)
        assert str(e.value) == json.loads(out)["message"]
    assert cs.plan([90, 0], [120, 35]).shape == (8, 2)  # 7 steps on e


def test_save_refusals_and_write_errors(tmp_path):
    f = small_file(tmp_path)
    cs = confmap.open(f)
    with pytest.raises(confmap.InputError):
        cs.save(f)  # its own input
    link = tmp_path / "link.cspace"
    os.symlink(tmp_path / "elsewhere", link)
    _, msg = cli_error("build", SCENE_5, "-o", link)
    with pytest.raises(confmap.InputError) as e:
        cs.save(link)
    assert str(e.value) == msg
    # An existing folder that refuses new files: an I/O failure while writing (exit 1); a
    # missing folder would be bad usage (exit 2, contract §3).
    target = "/proc/x.cspace"
    code, msg = cli_error("build", ROOT / "meshes/dual_arm_scara/scene.toml", "-o", target, "--backend", "cpu")
    assert code == 1
    built = confmap.build(ROOT / "meshes/dual_arm_scara/scene.toml", backend="cpu")
    with pytest.raises(confmap.WriteError) as e:
        built.save(target)
    assert str(e.value) == msg
    assert sorted(p.name for p in tmp_path.iterdir() if p.name.startswith(".")) == []
