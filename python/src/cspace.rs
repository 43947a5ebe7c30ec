//! `confmap.CSpace` and `confmap.open`: a C-space held in memory (a fresh build) or a `.cspace`
//! file memory-mapped (contract §2), with NumPy views on its sections.

use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard};

use half::f16;
use numpy::ndarray::{ArrayViewD, IxDyn};
use numpy::{PyArray1, PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use confmap::cspace::file::Layout;
use confmap::cspace::{Bitmap, CSpaceFile, Grid, Header};
use confmap::error::Error;

use crate::errors::{to_py_as, InputError, Kind, OrPy};

/// Where the bits live.
enum Store {
    /// A build, or a file read in full. Invariant the views rely on: nothing replaces or grows
    /// the file's `occupancy` words or `clearance` vector after construction (saving only
    /// rewrites the header), so pointers into them stay valid while the object lives.
    Owned(Mutex<CSpaceFile>),
    /// A `.cspace` file mapped read-only; only its header has been read and validated.
    Mapped {
        path: PathBuf,
        header: Header,
        lay: Layout,
        map: memmap2::Mmap,
    },
}

/// A C-space: the grid axes, the occupancy bits (1 = collision) and optionally the clearance.
///
/// Made by ``confmap.build`` (in memory) or ``confmap.open`` (a ``.cspace`` file,
/// memory-mapped). Configuration index: row-major over ``axes``, last axis fastest.
///
/// - ``.axes``: list of dicts ``name, min, step, count, wrap`` (degrees).
/// - ``.shape``: the axis counts.
/// - ``.packed``: the occupancy as ``uint64`` words (bit ``i % 64`` of word ``i // 64``), a
///   zero-copy, read-only view.
/// - ``.occupancy``: a ``bool`` array of ``.shape``. Always a copy (NumPy has no 1-bit type):
///   one byte per configuration, 8 times ``.packed``.
/// - ``.clearance``: a ``float16`` array of ``.shape`` [mm], a zero-copy read-only view, or
///   ``None`` when built without ``clearance=True``.
/// - ``.header``: the file header as a dict (``confmap inspect --json`` without its counts).
/// - ``.query(angles)``, ``.plan(start, target)``, ``.save(path)``, ``.check()``.
#[pyclass(frozen, module = "confmap")]
pub struct CSpace {
    store: Store,
    grid: Grid,
    /// How messages name this C-space: its file, or the scene it was built from.
    label: String,
}

impl CSpace {
    /// A C-space held in memory; `label` names it in messages.
    pub fn owned(file: CSpaceFile, label: String) -> CSpace {
        CSpace {
            grid: file.grid(),
            store: Store::Owned(Mutex::new(file)),
            label,
        }
    }

    fn lock(m: &Mutex<CSpaceFile>) -> MutexGuard<'_, CSpaceFile> {
        m.lock().unwrap_or_else(|p| p.into_inner())
    }

    pub fn grid(&self) -> &Grid {
        &self.grid
    }

    pub fn label(&self) -> &str {
        &self.label
    }

    /// The file it was opened from (none for a build).
    pub fn source(&self) -> Option<&Path> {
        match &self.store {
            Store::Owned(_) => None,
            Store::Mapped { path, .. } => Some(path),
        }
    }

    pub fn configs(&self) -> usize {
        self.grid.len()
    }

    pub fn file_header(&self) -> Header {
        match &self.store {
            Store::Owned(f) => Self::lock(f).header.clone(),
            Store::Mapped { header, .. } => header.clone(),
        }
    }

    /// The occupancy words.
    pub fn words(&self) -> &[u64] {
        match &self.store {
            Store::Owned(f) => {
                let g = Self::lock(f);
                let w = g.occupancy.words();
                // SAFETY: the words are never reallocated (see `Store::Owned`) and live as
                // long as `self`; nothing writes them.
                unsafe { std::slice::from_raw_parts(w.as_ptr(), w.len()) }
            }
            Store::Mapped { lay, map, .. } => {
                let a = (lay.data_start + lay.occ.offset) as usize;
                bytemuck::cast_slice(&map[a..a + lay.occ.bytes as usize])
            }
        }
    }

    /// The clearance values [mm], if any.
    pub fn clearance_values(&self) -> Option<&[f16]> {
        match &self.store {
            Store::Owned(f) => {
                let g = Self::lock(f);
                let c = g.clearance.as_deref()?;
                // SAFETY: as in `words`.
                Some(unsafe { std::slice::from_raw_parts(c.as_ptr(), c.len()) })
            }
            Store::Mapped { lay, map, .. } => {
                let s = lay.clr.as_ref()?;
                let a = (lay.data_start + s.offset) as usize;
                Some(bytemuck::cast_slice(&map[a..a + s.bytes as usize]))
            }
        }
    }

    pub fn bit(&self, i: usize) -> bool {
        self.words()[i / 64] >> (i % 64) & 1 == 1
    }

    /// Run `f` on the occupancy as a [`Bitmap`] (a mapped file's words are copied: the
    /// planners take an owned bitmap).
    pub fn with_bitmap<R>(&self, f: impl FnOnce(&Bitmap) -> R) -> confmap::Result<R> {
        match &self.store {
            Store::Owned(m) => Ok(f(&Self::lock(m).occupancy)),
            Store::Mapped { .. } => {
                let bm =
                    Bitmap::from_words(self.words().to_vec(), self.configs()).map_err(|e| {
                        Error::input(format!("{}: section `occupancy`: {e}", self.label))
                    })?;
                Ok(f(&bm))
            }
        }
    }

    /// Run `f` on the whole file (a mapped one is read again in full, with every check of
    /// [`CSpaceFile::read`], as `confmap verify` reads it).
    pub fn with_file<R>(&self, f: impl FnOnce(&CSpaceFile) -> R) -> confmap::Result<R> {
        match &self.store {
            Store::Owned(m) => Ok(f(&Self::lock(m))),
            Store::Mapped { path, .. } => Ok(f(&CSpaceFile::read(path)?)),
        }
    }

    /// A read-only NumPy view of `data` with `shape`, kept alive by `owner`.
    fn view<'py, T: numpy::Element>(
        owner: Bound<'py, CSpace>,
        data: &[T],
        shape: &[usize],
    ) -> PyResult<Bound<'py, PyArrayDyn<T>>> {
        let v = ArrayViewD::from_shape(IxDyn(shape), data)
            .map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))?;
        // SAFETY: `data` lives in `owner` (its words, clearance or mapping), which never moves
        // or frees them while alive, and the array holds a reference to `owner`.
        let a = unsafe { PyArrayDyn::borrow_from_array(&v, owner.into_any()) };
        a.getattr("flags")?.setattr("writeable", false)?;
        Ok(a)
    }

    /// Angles of one configuration to grid indices, with `confmap query`'s messages.
    fn snap(&self, angles: &[f64]) -> confmap::Result<Vec<usize>> {
        let grid = &self.grid;
        if angles.len() != grid.dims() {
            return Err(Error::input(format!(
                "--at: {} angles given, {} has {} axes ({})",
                angles.len(),
                self.label,
                grid.dims(),
                grid.axes
                    .iter()
                    .map(|x| x.name.as_str())
                    .collect::<Vec<_>>()
                    .join(",")
            )));
        }
        grid.snap(angles).map_err(|k| {
            let ax = &grid.axes[k];
            Error::input(format!(
                "--at: {} = {} is outside axis `{}` range [{}, {}]",
                ax.name,
                angles[k],
                ax.name,
                ax.min,
                ax.max()
            ))
        })
    }
}

#[pymethods]
impl CSpace {
    /// The grid axes: list of dicts ``name, min, step, count, wrap`` (degrees).
    #[getter]
    fn axes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        crate::pyjson::to_py(py, &serde_json::json!(self.grid.axes))
    }

    /// The axis counts, in axis order.
    #[getter]
    fn shape(&self) -> Vec<usize> {
        self.grid.axes.iter().map(|a| a.count).collect()
    }

    /// The file this C-space was opened from, or ``None`` for a build.
    #[getter]
    fn path(&self) -> Option<PathBuf> {
        self.source().map(Path::to_path_buf)
    }

    /// The header as a dict: ``scene, scene_sha256, safe_distance, point_spacing,
    /// clearance_cap, certified, axes, sections`` and further keys (``backend``, ``band``,
    /// ``bodies``, …). A build's ``sections`` (offsets, CRCs) are filled in by ``save``.
    #[getter(header)]
    fn header_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let v = serde_json::to_value(self.file_header()).expect("a header serializes");
        crate::pyjson::to_py(py, &v)
    }

    /// Number of colliding configurations (reads every word of a mapped file).
    #[getter]
    fn colliding(&self, py: Python<'_>) -> usize {
        let w = self.words();
        py.detach(|| w.iter().map(|x| x.count_ones() as usize).sum())
    }

    /// Whether the bits are certified (``build(certified=True)``: a free bit covers its cell).
    #[getter]
    fn certified(&self) -> bool {
        self.file_header().certified
    }

    /// The occupancy words, ``uint64``, zero-copy and read-only: bit ``i % 64`` of word
    /// ``i // 64`` is configuration ``i`` (``np.unpackbits(p.view(np.uint8),
    /// bitorder="little")``).
    #[getter]
    fn packed(slf: Bound<'_, Self>) -> PyResult<Bound<'_, PyArrayDyn<u64>>> {
        let this = slf.get();
        let w = this.words();
        let shape = [w.len()];
        Self::view(slf.clone(), w, &shape)
    }

    /// The clearance [mm] per configuration, ``float16`` of ``.shape``, zero-copy and
    /// read-only; ``None`` without a clearance section.
    #[getter]
    fn clearance(slf: Bound<'_, Self>) -> PyResult<Option<Bound<'_, PyArrayDyn<f16>>>> {
        let this = slf.get();
        let shape = this.shape();
        match this.clearance_values() {
            None => Ok(None),
            Some(c) => Self::view(slf.clone(), c, &shape).map(Some),
        }
    }

    /// The occupancy as a ``bool`` array of ``.shape`` (True = collision). A copy, one byte
    /// per configuration (refused with ``InputError`` when that exceeds the available memory);
    /// ``.packed`` is the zero-copy form.
    #[getter]
    fn occupancy<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<bool>>> {
        let n = self.configs();
        confmap::resources::check_memory(
            &format!(
                "{}: the occupancy of {n} configurations as a bool array",
                self.label
            ),
            n as u64,
        )
        .py_err()?;
        let words = self.words();
        let bits: Vec<bool> = py.detach(|| {
            let mut v = Vec::with_capacity(n);
            for (k, w) in words.iter().enumerate() {
                let m = (n - 64 * k).min(64);
                v.extend((0..m).map(|b| w >> b & 1 == 1));
            }
            v
        });
        PyArray1::from_vec(py, bits).reshape(self.shape())
    }

    /// Look configurations up, snapped to the nearest grid value (as ``confmap query``).
    ///
    /// ``angles``: one configuration (``n`` angles in degrees) → dict ``index, angles,
    /// collision, clearance_mm`` (``confmap query --json``); or an ``(N, n)`` array → the same
    /// keys holding arrays: ``index`` (N, n) int64, ``angles`` (N, n) float64, ``collision``
    /// (N,) bool, ``clearance_mm`` (N,) float32 or ``None``. An angle outside a non-wrapping
    /// axis raises ``InputError`` (for an array, naming its row).
    fn query<'py>(
        &self,
        py: Python<'py>,
        angles: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let np = py.import("numpy")?;
        let arr = np.call_method1("asarray", (angles, np.getattr("float64")?))?;
        let arr: PyReadonlyArrayDyn<f64> = arr.extract()?;
        let d = PyDict::new(py);
        match arr.ndim() {
            1 => {
                let a: Vec<f64> = arr.as_array().iter().copied().collect();
                let idx = self.snap(&a).py_err()?;
                let i = self.grid.index(&idx);
                d.set_item("index", idx.clone())?;
                d.set_item("angles", self.grid.angles(&idx))?;
                d.set_item("collision", self.bit(i))?;
                d.set_item(
                    "clearance_mm",
                    self.clearance_values().map(|c| c[i].to_f32()),
                )?;
            }
            2 => {
                let v = arr.as_array();
                let (rows, n) = (v.shape()[0], v.shape()[1]);
                let (mut index, mut snapped) =
                    (Vec::with_capacity(rows * n), Vec::with_capacity(rows * n));
                let (mut collision, mut clearance) = (Vec::with_capacity(rows), Vec::new());
                let clr = self.clearance_values();
                for (r, row) in v.outer_iter().enumerate() {
                    let a: Vec<f64> = row.iter().copied().collect();
                    let idx = self
                        .snap(&a)
                        .map_err(|e| to_py_as(e.context(format!("angles[{r}]")), Kind::Plain))?;
                    let i = self.grid.index(&idx);
                    collision.push(self.bit(i));
                    if let Some(c) = clr {
                        clearance.push(c[i].to_f32());
                    }
                    snapped.extend(self.grid.angles(&idx));
                    index.extend(idx.iter().map(|&x| x as i64));
                }
                d.set_item("index", PyArray1::from_vec(py, index).reshape([rows, n])?)?;
                d.set_item(
                    "angles",
                    PyArray1::from_vec(py, snapped).reshape([rows, n])?,
                )?;
                d.set_item("collision", PyArray1::from_vec(py, collision))?;
                match clr {
                    Some(_) => d.set_item("clearance_mm", PyArray1::from_vec(py, clearance))?,
                    None => d.set_item("clearance_mm", py.None())?,
                }
            }
            k => {
                return Err(InputError::new_err(format!(
                "query: angles must be one configuration or an (N, {}) array, not {k}-dimensional",
                self.grid.dims()
            )))
            }
        }
        Ok(d)
    }

    /// Write a ``.cspace`` file with the command line's atomic writer (a temporary file in the
    /// same folder, renamed when complete: never a half-written file under ``path``). Refused
    /// (``InputError``) for a folder, device, FIFO or symlink, and for the file this C-space
    /// was opened from; ``WriteError`` when writing fails. The GIL is released.
    fn save(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        let inputs: Vec<&Path> = self.source().into_iter().collect();
        confmap::output::check_output(&path, &inputs).py_err()?;
        let r = py.detach(|| match &self.store {
            Store::Owned(m) => Self::lock(m).write(&path),
            // The file's own bytes: header, sections and CRCs exactly as they are.
            Store::Mapped { map, .. } => confmap::error::write_atomic(&path, map),
        });
        r.map_err(|e| to_py_as(e, Kind::Write))
    }

    /// Read every section and check it as ``confmap inspect`` does (CRC-32s, trailing bits,
    /// clearance values); raises ``InputError`` on a corrupted file. ``open`` checks only the
    /// header, so that opening a large file reads nothing else.
    fn check(&self, py: Python<'_>) -> PyResult<()> {
        match &self.store {
            Store::Owned(_) => Ok(()),
            Store::Mapped { path, map, .. } => py
                .detach(|| {
                    CSpaceFile::from_bytes(map)
                        .map(drop)
                        .map_err(|e| e.context(confmap::term::shown(&path).to_string()))
                })
                .py_err(),
        }
    }

    /// Plan a collision-free path from ``start`` to ``target`` (angles in degrees, snapped to
    /// the grid), as ``confmap plan`` does on one file.
    ///
    /// ``method``: ``"full"`` (exact minimum-move search over the whole grid) or ``"rct"`` (the
    /// thesis's 2-D + 2-D method, Alg. 3.1/3.2, with ``converge`` ``"fast"``, ``"medium"`` or
    /// ``"optimum"``). Returns the path as a float64 array of shape ``(points, n)``: grid
    /// angles, start and target included, consecutive rows one grid step apart at most on each
    /// axis (wrap aware). Raises ``NoPath`` when there is none, ``InputError`` for an end in
    /// collision or off the grid (naming the nearest free cell). The GIL is released.
    #[pyo3(signature = (start, target, method = "full", converge = "optimum"))]
    fn plan<'py>(
        &self,
        py: Python<'py>,
        start: Vec<f64>,
        target: Vec<f64>,
        method: &str,
        converge: &str,
    ) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        crate::plan::plan(self, py, start, target, method, converge)
    }

    fn __len__(&self) -> usize {
        self.configs()
    }

    fn __repr__(&self) -> String {
        format!(
            "<confmap.CSpace {}: shape {:?}, {} configurations{}>",
            self.label,
            self.shape(),
            self.configs(),
            if self.clearance_values().is_some() {
                ", clearance"
            } else {
                ""
            }
        )
    }
}

/// Open a ``.cspace`` file, memory-mapped: only the prefix and the JSON header are read and
/// validated (magic, version, ``header_crc32``, section sizes within the file), so opening a
/// 1.3 GB file costs next to nothing; the sections are read by the OS as they are used.
///
/// With ``check=True`` every section is read and checked as well (CRC-32s, trailing bits,
/// clearance values), as ``CSpace.check()`` does. Bad files raise ``InputError`` with the
/// messages of ``confmap inspect``. The file must not be truncated while it is open.
#[pyfunction]
#[pyo3(signature = (path, *, check = false))]
pub fn open(py: Python<'_>, path: PathBuf, check: bool) -> PyResult<CSpace> {
    let label = confmap::term::shown(&path).to_string();
    if cfg!(target_endian = "big") {
        // The sections are little-endian: no view of them on this machine, read a copy.
        let f = py.detach(|| CSpaceFile::read(&path)).py_err()?;
        return Ok(CSpace::owned(f, label));
    }
    let (header, lay) = py.detach(|| CSpaceFile::read_header(&path)).py_err()?;
    // Sections at offsets a word view cannot start at (legal, though no writer makes them):
    // read a copy instead.
    if lay.occ.offset % 8 != 0 || lay.clr.as_ref().is_some_and(|c| c.offset % 2 != 0) {
        let f = py.detach(|| CSpaceFile::read(&path)).py_err()?;
        return Ok(CSpace::owned(f, label));
    }
    let (file, _) =
        confmap::input::open(&path, confmap::input::Kind::CSpace).map_err(crate::errors::to_py)?;
    // SAFETY: the mapping is read-only; a file truncated by another process while mapped makes
    // reads fault (documented above), as with any memory-mapped reader.
    let map = unsafe { memmap2::MmapOptions::new().map(&file) }
        .map_err(|e| crate::errors::to_py(Error::read(&path, e)))?;
    if (map.len() as u64) < lay.end {
        return Err(InputError::new_err(format!(
            "{label}: truncated while opening: {} bytes, the header needs {}",
            map.len(),
            lay.end
        )));
    }
    let grid = Grid::new(header.axes.clone());
    let cs = CSpace {
        store: Store::Mapped {
            path: path.clone(),
            header,
            lay,
            map,
        },
        grid,
        label,
    };
    if check {
        cs.check(py)?;
    }
    Ok(cs)
}
