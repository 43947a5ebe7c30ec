"""confmap: robot configuration spaces (C-spaces) from point clouds, planning on them.

The same engine, files and messages as the ``confmap`` command line.
"""

import os
import pathlib
from typing import Any, Callable, Dict, List, Literal, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

_Path = Union[str, "os.PathLike[str]"]
_Backend = Literal["auto", "gpu", "cpu", "reference"]

class InputError(ValueError):
    """Bad input: a scene, a .cspace file or an argument (the command line's exit code 2)."""

class Failure(RuntimeError):
    """A failure while doing valid work (the command line's exit code 1)."""

class GpuError(Failure):
    """backend="gpu" found no usable adapter, or the GPU failed during the build."""

class NoPath(Failure):
    """CSpace.plan found no collision-free path between start and target."""

class WriteError(Failure):
    """Writing an output file failed (nothing is left under its name)."""

class Scene:
    """A loaded and validated scene: joints, bodies (sample points), checked pairs."""

    @staticmethod
    def load(path: _Path) -> "Scene":
        """Load a scene TOML and every mesh, point cloud and URDF robot it names."""
        ...
    @property
    def name(self) -> str: ...
    @property
    def path(self) -> pathlib.Path: ...
    @property
    def sha256(self) -> str: ...
    @property
    def joints(self) -> List[Dict[str, Any]]:
        """``name, parent, axis, pivot, grid`` per joint (``confmap scene --json``)."""
        ...
    @property
    def bodies(self) -> List[Dict[str, Any]]:
        """``name, joint, points, source`` per body."""
        ...
    @property
    def pairs(self) -> List[List[str]]:
        """The checked pairs, by body name."""
        ...
    @property
    def groups(self) -> List[str]:
        """The ``[[cspace]]`` group names (``build(..., group=NAME)``)."""
        ...

class CSpace:
    """A C-space: grid axes, occupancy bits (1 = collision), optional clearance [mm]."""

    @property
    def axes(self) -> List[Dict[str, Any]]:
        """``name, min, step, count, wrap`` per axis (degrees)."""
        ...
    @property
    def shape(self) -> List[int]: ...
    @property
    def path(self) -> Optional[pathlib.Path]:
        """The file it was opened from; ``None`` for a build."""
        ...
    @property
    def header(self) -> Dict[str, Any]: ...
    @property
    def colliding(self) -> int: ...
    @property
    def certified(self) -> bool: ...
    @property
    def packed(self) -> npt.NDArray[np.uint64]:
        """Occupancy words, zero-copy and read-only: bit ``i % 64`` of word ``i // 64``."""
        ...
    @property
    def occupancy(self) -> npt.NDArray[np.bool_]:
        """A bool array of ``.shape`` (a copy: one byte per configuration)."""
        ...
    @property
    def clearance(self) -> Optional[npt.NDArray[np.float16]]:
        """Clearance [mm] of ``.shape``, zero-copy and read-only, or ``None``."""
        ...
    def query(self, angles: npt.ArrayLike) -> Dict[str, Any]:
        """One configuration (n angles) or an (N, n) array, snapped to the grid: ``index,
        angles, collision, clearance_mm``."""
        ...
    def plan(
        self,
        start: Sequence[float],
        target: Sequence[float],
        method: Literal["full", "rct"] = "full",
        converge: Literal["fast", "medium", "optimum"] = "optimum",
    ) -> npt.NDArray[np.float64]:
        """A collision-free path, (points, n) grid angles; raises ``NoPath``."""
        ...
    def save(self, path: _Path) -> None:
        """Write a ``.cspace`` file atomically."""
        ...
    def check(self) -> None:
        """Read and check every section (CRC-32, trailing bits, clearance values)."""
        ...
    def __len__(self) -> int: ...

def build(
    scene: Union[Scene, _Path],
    backend: _Backend = "auto",
    clearance: bool = False,
    certified: bool = False,
    shard: Union[None, Tuple[int, int], str] = None,
    group: Optional[str] = None,
    progress: Union[None, bool, Callable[[int, int], Any]] = None,
) -> CSpace:
    """Build the C-space of a scene (``confmap build``), the GIL released; Ctrl-C raises
    ``KeyboardInterrupt``."""
    ...

def open(path: _Path, *, check: bool = False) -> CSpace:
    """Open a ``.cspace`` file memory-mapped: only its header is read."""
    ...

def verify(
    scene: Union[Scene, _Path],
    cspace: Union[CSpace, _Path],
    samples: Union[None, int, Literal["all"]] = None,
    seed: int = 1,
    cell_points: int = 2,
) -> Dict[str, Any]:
    """Check a C-space against the true surfaces (``confmap verify --json``)."""
    ...
