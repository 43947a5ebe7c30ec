//! GPU backend: WGSL compute kernels through wgpu (issue 3).
