"""Shared helpers: the repository, the `confmap` command line to compare against, and a
.cspace writer of our own (contract §2) for files no bundled scene makes."""

import json
import os
import struct
import subprocess
import zlib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def cli_path() -> Path:
    """The `confmap` binary: $CONFMAP_BIN, else the workspace's target/{debug,release}."""
    env = os.environ.get("CONFMAP_BIN")
    candidates = [Path(env)] if env else [ROOT / "target/debug/confmap", ROOT / "target/release/confmap"]
    for c in candidates:
        if c.is_file():
            return c
    pytest.fail(
        "no confmap binary to compare against: set CONFMAP_BIN or run `cargo build` "
        f"(looked for {', '.join(map(str, candidates))})"
    )


def cli(*args, check=True):
    """Run the command line; returns (exit code, stdout, stderr)."""
    r = subprocess.run([str(cli_path()), *map(str, args)], capture_output=True, text=True, cwd=ROOT)
    if check and r.returncode != 0:
        raise AssertionError(f"confmap {' '.join(map(str, args))} exited {r.returncode}: {r.stderr}")
    return r.returncode, r.stdout, r.stderr


def cli_error(*args):
    """The message the command line prints after `error: ` (it must fail)."""
    code, _, err = cli(*args, check=False)
    assert code != 0, f"confmap {args} succeeded"
    at = err.find("error: ")
    assert at == 0 or (at > 0 and err[at - 1] == "\n"), err
    return code, err[at + len("error: "):].rstrip("\n")


def write_cspace(path, axes, words=None, clearance_bytes=None, sparse_zero=False):
    """Write a .cspace file (contract §2) without the library: `axes` as dicts, `words` the
    occupancy as bytes (little-endian u64 words). With `sparse_zero` the sections are all
    zeros and left as a hole in the file (a large file that takes no disk)."""
    count = 1
    for a in axes:
        count *= a["count"]
    occ_bytes = 8 * ((count + 63) // 64)

    def zero_crc(n):
        crc, chunk = 0, bytes(64 << 20)
        while n > 0:
            k = min(n, len(chunk))
            crc = zlib.crc32(chunk[:k], crc)
            n -= k
        return crc

    if sparse_zero:
        occ_crc = zero_crc(occ_bytes)
    else:
        assert len(words) == occ_bytes
        occ_crc = zlib.crc32(words)
    sections = {"occupancy": {"offset": 0, "bytes": occ_bytes, "dtype": "bits-u64le", "crc32": occ_crc}}
    clr_off = (occ_bytes + 63) // 64 * 64
    if clearance_bytes is not None:
        assert len(clearance_bytes) == 2 * count
        sections["clearance"] = {"offset": clr_off, "bytes": 2 * count, "dtype": "f16le", "crc32": zlib.crc32(clearance_bytes)}
    header = {
        "format": "cspace", "version": 1, "scene": "synthetic", "scene_sha256": "",
        "safe_distance": 5.0, "point_spacing": 5.0, "clearance_cap": 100.0,
        "axes": axes, "sections": sections,
    }
    js = json.dumps(header).encode()
    data_start = (16 + len(js) + 63) // 64 * 64
    with open(path, "wb") as f:
        f.write(b"CSPACE01" + struct.pack("<Q", len(js)) + js)
        f.write(bytes(data_start - 16 - len(js)))
        if sparse_zero:
            f.truncate(data_start + occ_bytes)
        else:
            f.write(words)
            if clearance_bytes is not None:
                f.write(bytes(clr_off - occ_bytes))
                f.write(clearance_bytes)
    return path


def axis(name, count, step, wrap=False, lo=0.0):
    return {"name": name, "min": lo, "step": step, "count": count, "wrap": wrap}
