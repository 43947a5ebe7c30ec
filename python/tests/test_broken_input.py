"""No input crashes the interpreter: broken scenes and files raise InputError, checked in a
child interpreter so that a crash fails this test instead of ending pytest."""

import subprocess
import sys
import textwrap

from conftest import ROOT

CHILD = textwrap.dedent(
    r'''
    import os, random, sys, pathlib
    import confmap
    root, tmp, cases = pathlib.Path(sys.argv[1]), pathlib.Path(sys.argv[2]), int(sys.argv[3])
    rng = random.Random(23)
    (tmp / "parts").mkdir()
    for m in (root / "meshes/parts").iterdir():
        (tmp / "parts" / m.name).write_bytes(m.read_bytes())
    (tmp / "sc").mkdir()
    base = (root / "meshes/double_turret/scene_5deg.toml").read_text()
    texts = [b"", b"\x00\xff" * 50, b"name = ", base.replace("5.0", "nan").encode(),
             base.replace('"../parts/gun.stl"', '"../parts"').encode(),
             base.replace("max = 60.0", "max = 1e300").encode(),
             base.replace("step = 5.0", "step = 1e-9").encode(),
             base.replace("[0.0, 1.0, 0.0]", "[0.0, 0.0, 0.0]").encode()]
    lines = base.splitlines()
    for _ in range(cases):  # seeded mutations: lines dropped, duplicated, bytes flipped
        l = list(lines)
        k = rng.randrange(3)
        i = rng.randrange(len(l))
        if k == 0:
            del l[i]
        elif k == 1:
            l.insert(i, l[rng.randrange(len(l))])
        t = "\n".join(l).encode()
        if k == 2:
            t = bytearray(t)
            t[rng.randrange(len(t))] = rng.randrange(256)
            t = bytes(t)
        texts.append(t)
    outcomes = {"ok": 0, "InputError": 0}
    for n, t in enumerate(texts):
        p = tmp / "sc" / "scene.toml"
        p.write_bytes(t)
        try:
            s = confmap.Scene.load(p)
            outcomes["ok"] += 1
        except confmap.InputError:
            outcomes["InputError"] += 1
    # Broken .cspace files: truncations and flipped bytes of a real one.
    cs = confmap.build(root / "meshes/dual_arm_scara/scene.toml", backend="cpu", clearance=True)
    good = tmp / "good.cspace"
    cs.save(good)
    data = good.read_bytes()
    for n in range(cases):
        b = bytearray(data)
        if n % 2:
            b = b[: rng.randrange(len(b))]
        else:
            for _ in range(1 + rng.randrange(4)):
                b[rng.randrange(min(len(b), 2048))] = rng.randrange(256)
        f = tmp / "bad.cspace"
        f.write_bytes(bytes(b))
        try:
            m = confmap.open(f)
            m.check()
            m.query([0.0] * len(m.shape))
            m.occupancy
            outcomes["ok"] += 1
        except confmap.InputError:
            outcomes["InputError"] += 1
    print(outcomes)
    assert outcomes["InputError"] > 0
    print("survived")
    '''
)


def test_broken_scenes_and_files_never_crash(tmp_path):
    cases = 60
    r = subprocess.run([sys.executable, "-c", CHILD, str(ROOT), str(tmp_path), str(cases)],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0 and "survived" in r.stdout, (r.returncode, r.stdout, r.stderr[-3000:])
