"""confmap.open maps a file and reads only its header; the arrays are views on the bits."""

import gc
import os

import numpy as np
import pytest

import confmap
from conftest import ROOT, axis, write_cspace


def rss_bytes():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def test_open_of_a_w6_sized_file_reads_only_the_header(tmp_path):
    # The W6 grid (double turret at 0.5°): 1.29 GB of bits, a sparse file here.
    axes = [axis("t1", 720, 0.5, True), axis("e1", 141, 0.5, lo=-10.0),
            axis("t2", 720, 0.5, True), axis("e2", 141, 0.5, lo=-10.0)]
    path = write_cspace(tmp_path / "w6.cspace", axes, sparse_zero=True)
    size = path.stat().st_size
    assert size > 1_280_000_000
    gc.collect()
    before = rss_bytes()
    cs = confmap.open(path)
    packed = cs.packed
    assert packed.shape == (size_words := (len(cs) + 63) // 64,)
    first, last = int(packed[0]), int(packed[-1])
    hit = cs.query([10.0, 0.0, 100.0, 20.0])
    grown = rss_bytes() - before
    print(f"open + views + 3 reads of a {size / 1e9:.2f} GB file: RSS +{grown / 2**20:.1f} MiB")
    assert (first, last, hit["collision"]) == (0, 0, False)
    assert len(cs) == 720 * 141 * 720 * 141 and size_words * 8 <= size
    assert grown < 64 << 20, f"open grew RSS by {grown} bytes for a {size}-byte file"


def test_views_share_memory_and_are_read_only():
    cs = confmap.build(ROOT / "meshes/double_turret/scene_5deg.toml", backend="cpu", clearance=True)
    p1, p2 = cs.packed, cs.packed
    assert np.shares_memory(p1, p2)
    c1, c2 = cs.clearance, cs.clearance
    assert np.shares_memory(c1, c2) and c1.dtype == np.float16 and c1.shape == tuple(cs.shape)
    assert p1.dtype == np.uint64
    for a in (p1, c1):
        assert not a.flags.writeable
        with pytest.raises(ValueError):
            a[0] = 1
    occ = cs.occupancy  # the documented copy
    assert occ.dtype == np.bool_ and occ.shape == tuple(cs.shape)
    assert not np.shares_memory(occ, p1)
    bits = np.unpackbits(p1.view(np.uint8), bitorder="little")[: len(cs)].reshape(cs.shape)
    assert np.array_equal(bits.astype(bool), occ)
    # A view keeps its C-space alive.
    want = p1.copy()
    del cs, p2, c2
    gc.collect()
    assert np.array_equal(p1, want) and c1.max() > 0


def test_mapped_views_share_the_mapping(tmp_path):
    cs = confmap.build(ROOT / "meshes/dual_arm_scara/scene.toml", backend="cpu", clearance=True)
    cs.save(tmp_path / "s.cspace")
    m = confmap.open(tmp_path / "s.cspace", check=True)
    assert str(m.path) == str(tmp_path / "s.cspace")
    assert np.shares_memory(m.packed, m.packed) and np.shares_memory(m.clearance, m.clearance)
    assert np.array_equal(m.packed, cs.packed)
    assert np.array_equal(m.clearance.view(np.uint16), cs.clearance.view(np.uint16))
    assert not m.packed.flags.writeable


def test_query_one_and_many_as_the_cli(tmp_path):
    import json
    from conftest import cli

    cs = confmap.build(ROOT / "meshes/double_turret/scene_5deg.toml", backend="cpu", clearance=True)
    f = tmp_path / "q.cspace"
    cs.save(f)
    rng = np.random.default_rng(7)
    lo = np.array([a["min"] for a in cs.axes])
    hi = np.array([a["min"] + (a["count"] - 1) * a["step"] for a in cs.axes])
    pts = lo + rng.random((25, 4)) * (hi - lo)
    many = cs.query(pts)
    # strided input (a transposed copy's transpose) reads the same
    assert np.array_equal(cs.query(np.asfortranarray(pts))["index"], many["index"])
    assert cs.query(np.asfortranarray(pts)[3])["index"] == list(many["index"][3])
    assert many["index"].shape == (25, 4) and many["collision"].dtype == np.bool_
    assert many["collision"].any() and not many["collision"].all()
    for k in range(0, 25, 6):
        _, out, _ = cli("query", f, "--at", ",".join(repr(float(x)) for x in pts[k]), "--json")
        want = json.loads(out)
        one = cs.query(pts[k])
        # clearance_mm: an f16 value, printed by the CLI as the shortest f32 that reads back
        assert np.float32(one.pop("clearance_mm")) == np.float32(want.pop("clearance_mm"))
        assert one == want
        assert list(many["index"][k]) == want["index"]
        assert bool(many["collision"][k]) == want["collision"]
        assert many["clearance_mm"][k] == np.float32(cs.query(pts[k])["clearance_mm"])
