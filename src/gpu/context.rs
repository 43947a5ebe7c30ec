//! Device setup, separate from the work (as wgpu's examples do): instance → adapter → device
//! → pipelines, built once. Kernels take a `&GpuContext`, so tests inject one made for a
//! chosen backend (`Backends::VULKAN` for lavapipe, `Backends::GL` for llvmpipe).

use std::sync::{Arc, Mutex};

use serde_json::{json, Value};

use crate::error::{Error, Result};

/// Which adapters are acceptable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Require {
    /// Any adapter, software ones (llvmpipe, lavapipe) included (`--backend gpu`).
    Any,
    /// A hardware adapter: device type not `Cpu` (`--backend auto`).
    Hardware,
}

/// The compute stages, each a file in `shaders/` with `common.wgsl` prepended.
pub const STAGES: &[(&str, &str)] =
    &[("pair_query", include_str!("../../shaders/pair_query.wgsl"))];

/// Shared structs and helpers, prepended to every stage.
pub const COMMON: &str = include_str!("../../shaders/common.wgsl");

/// The pipelines of the entry points `entries` of one stage's full source (auto layout: one
/// bind group per entry point).
fn compile(
    device: &wgpu::Device,
    stage: &str,
    src: &str,
    entries: &[&str],
) -> std::result::Result<Vec<wgpu::ComputePipeline>, String> {
    let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(stage),
        source: wgpu::ShaderSource::Wgsl(src.into()),
    });
    let pipelines = entries
        .iter()
        .map(|entry| {
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(entry),
                layout: None,
                module: &module,
                entry_point: Some(entry),
                compilation_options: Default::default(),
                cache: None,
            })
        })
        .collect();
    if let Some(e) = pollster::block_on(scope.pop()) {
        return Err(format!("shader {stage}.wgsl rejected: {e}"));
    }
    Ok(pipelines)
}

/// `pair_query`'s two entry points from `src`.
fn compile_query(
    device: &wgpu::Device,
    src: &str,
) -> std::result::Result<(wgpu::ComputePipeline, wgpu::ComputePipeline), String> {
    let mut p = compile(
        device,
        "pair_query",
        src,
        &["threshold_main", "min_distance_main"],
    )?;
    let m = p.pop().expect("two entry points");
    Ok((p.pop().expect("two entry points"), m))
}

/// One dispatch of `pipeline` that does nothing: zeroed parameters (`len` 0, `budget` 0, no
/// resume), so every lane leaves at once; tiny buffers for its bindings.
fn warm_up(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    pipeline: &wgpu::ComputePipeline,
    clearance: bool,
) {
    use wgpu::BufferUsages as U;
    let buf = |usage: U| {
        device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("warm-up"),
            size: std::mem::size_of::<super::structs::PairParams>() as u64,
            usage,
            mapped_at_creation: false,
        })
    };
    let bufs: Vec<(u32, wgpu::Buffer)> = [
        (0, U::UNIFORM),
        (1, U::STORAGE),
        (2, U::STORAGE),
        (3, U::STORAGE),
        (4, U::STORAGE),
        (5, U::STORAGE),
        (6, U::STORAGE),
    ]
    .into_iter()
    .filter(|&(b, _)| clearance || b != 5)
    .map(|(b, u)| (b, buf(u)))
    .collect();
    let entries: Vec<wgpu::BindGroupEntry> = bufs
        .iter()
        .map(|(b, buf)| wgpu::BindGroupEntry {
            binding: *b,
            resource: buf.as_entire_binding(),
        })
        .collect();
    let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("warm-up"),
        layout: &pipeline.get_bind_group_layout(0),
        entries: &entries,
    });
    let mut enc = device.create_command_encoder(&Default::default());
    {
        let mut pass = enc.begin_compute_pass(&Default::default());
        pass.set_pipeline(pipeline);
        pass.set_bind_group(0, &group, &[]);
        pass.dispatch_workgroups(1, 1, 1);
    }
    queue.submit([enc.finish()]);
}

/// The full WGSL source of a stage (WGSL has no includes).
pub fn shader_source(stage: &str) -> Option<String> {
    STAGES
        .iter()
        .find(|(n, _)| *n == stage)
        .map(|(_, s)| format!("{COMMON}\n{s}"))
}

/// Device, queue, pipelines and limits; the first fault (validation, out of memory, device
/// lost) reported asynchronously by wgpu is kept in `fault` and checked after every tile.
pub struct GpuContext {
    pub instance: wgpu::Instance,
    pub adapter: wgpu::Adapter,
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pub info: wgpu::AdapterInfo,
    /// Stage `pair_query`'s entry points.
    pub threshold_pipeline: wgpu::ComputePipeline,
    pub min_distance_pipeline: wgpu::ComputePipeline,
    /// Largest storage binding [bytes] (`max_storage_buffer_binding_size`, capped by
    /// `max_buffer_size`).
    pub max_binding: u64,
    /// Workgroups per dispatch dimension (65535 on every adapter); tests lower it to exercise
    /// the 2-D dispatch on small grids.
    pub max_groups_x: u32,
    /// Survivors per batch at most (`pair_query::max_tile`); tests lower it to exercise
    /// batching.
    pub tile_configs: usize,
    /// Poses one batch's window holds at most (`max_binding` of them; `pair_query::batches`);
    /// tests lower it so batches are cut by their windows.
    pub pose_window: usize,
    /// Node-pair steps a persistent lane of stage `pair_query` runs per dispatch
    /// (`pair_query::SOFTWARE_BUDGET`, `HARDWARE_BUDGET`), and lanes per round (`None`: by
    /// adapter kind); tests lower the first so traversals are saved and resumed over many
    /// rounds, and raise it so Mesa's loop limit cuts them short and the fault check fires.
    pub lane_budget: u32,
    pub lanes: Option<usize>,
    /// What making this context cost, before any build: a build's own `seconds` leave it out.
    pub setup: Setup,
    fault: Arc<Mutex<Option<String>>>,
}

/// Wall-clock seconds of a context's setup stages (issue 20 item 3: what a GPU build costs
/// a user besides its kernels).
#[derive(Clone, Copy, Debug, Default, serde::Serialize)]
pub struct Setup {
    /// Instance and adapter enumeration (loading the drivers).
    pub adapter_s: f64,
    /// `request_device`.
    pub device_s: f64,
    /// Shader modules and compute pipelines (the driver's shader compiler).
    pub pipelines_s: f64,
}

/// Default cap on a batch of survivors (one upload and read-back) on GPUs.
pub const DEFAULT_TILE: usize = 1 << 23;
/// The same on software adapters: smaller, so the host holds less (W1's gun–gun table has
/// 179 567 survivors, one batch).
pub const SOFTWARE_TILE: usize = 1 << 20;

impl GpuContext {
    /// An adapter from the backends `WGPU_BACKEND` names (all when unset).
    pub fn new(req: Require) -> Result<GpuContext> {
        let desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
        Self::with_instance(desc, req)
    }

    /// An adapter of the given backends only.
    pub fn with_backends(backends: wgpu::Backends, req: Require) -> Result<GpuContext> {
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
        desc.backends = backends;
        Self::with_instance(desc, req)
    }

    fn with_instance(desc: wgpu::InstanceDescriptor, req: Require) -> Result<GpuContext> {
        let backends = desc.backends;
        let t0 = std::time::Instant::now();
        // Instance: the entry point to wgpu, for the chosen backends.
        let instance = wgpu::Instance::new(desc);
        // Adapters: every one those backends expose; pick the most capable acceptable one.
        let adapters = pollster::block_on(instance.enumerate_adapters(backends));
        let tried: Vec<String> = adapters
            .iter()
            .map(|a| {
                let i = a.get_info();
                format!("{} ({:?}, {:?})", i.name, i.backend, i.device_type)
            })
            .collect();
        let rank = |t: wgpu::DeviceType| match t {
            wgpu::DeviceType::DiscreteGpu => 0,
            wgpu::DeviceType::IntegratedGpu => 1,
            wgpu::DeviceType::VirtualGpu => 2,
            wgpu::DeviceType::Other => 3,
            wgpu::DeviceType::Cpu => 4,
        };
        // Among software adapters prefer GL/llvmpipe (faster here than lavapipe, docs/gpu.md).
        let rank = |i: &wgpu::AdapterInfo| (rank(i.device_type), is_lavapipe(i) as u8);
        let adapter = adapters
            .into_iter()
            .filter(|a| req == Require::Any || !is_software(&a.get_info()))
            .min_by_key(|a| rank(&a.get_info()))
            .ok_or_else(|| {
                Error::runtime(format!(
                    "no {}GPU adapter: tried backends {} (WGPU_BACKEND selects them); found {}. \
                     Software adapters: Vulkan/lavapipe (apt-get install mesa-vulkan-drivers) or GL/llvmpipe (EGL, libegl-mesa0)",
                    if req == Require::Hardware { "hardware " } else { "" },
                    backend_names(backends),
                    if tried.is_empty() { "none".to_string() } else { tried.join(", ") }
                ))
            })?;
        let info = adapter.get_info();
        let limits = adapter.limits();
        if limits.max_storage_buffers_per_shader_stage < 6 {
            return Err(Error::runtime(format!(
                "GPU adapter {}: {} storage buffers per shader stage, the kernels need 6",
                info.name, limits.max_storage_buffers_per_shader_stage
            )));
        }
        let t_adapter = t0.elapsed().as_secs_f64();
        // Device and queue: ask for everything the adapter offers (its real binding limits).
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("confmap"),
            required_features: wgpu::Features::empty(),
            required_limits: limits.clone(),
            ..Default::default()
        }))
        .map_err(|e| Error::runtime(format!("GPU adapter {}: request_device: {e}", info.name)))?;
        let fault = Arc::new(Mutex::new(None::<String>));
        {
            let f = fault.clone();
            device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
                let mut g = f.lock().unwrap_or_else(|p| p.into_inner());
                g.get_or_insert_with(|| format!("GPU error: {e}"));
            }));
            let f = fault.clone();
            device.set_device_lost_callback(move |reason, msg| {
                let mut g = f.lock().unwrap_or_else(|p| p.into_inner());
                g.get_or_insert_with(|| format!("GPU device lost ({reason:?}): {msg}"));
            });
        }
        let t_device = t0.elapsed().as_secs_f64();
        let rejected = |e: String| Error::runtime(format!("GPU adapter {}: {e}", info.name));
        let src = shader_source("pair_query").expect("stage exists");
        let (threshold_pipeline, min_distance_pipeline) =
            compile_query(&device, &src).map_err(rejected)?;
        // Drivers may compile a pipeline on its first dispatch (llvmpipe does: 0.6 s on W1's
        // first traversal round, counted as a dispatch); an empty dispatch of each now puts
        // that into `pipelines_s`, where `build --json` reports it (issue 20 item 3).
        for (p, clearance) in [(&threshold_pipeline, false), (&min_distance_pipeline, true)] {
            warm_up(&device, &queue, p, clearance);
        }
        device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| rejected(format!("poll: {e}")))?;
        let setup = Setup {
            adapter_s: t_adapter,
            device_s: t_device - t_adapter,
            pipelines_s: t0.elapsed().as_secs_f64() - t_device,
        };
        let max_binding =
            (limits.max_storage_buffer_binding_size as u64).min(limits.max_buffer_size);
        let software = is_software(&info);
        Ok(GpuContext {
            instance,
            adapter,
            device,
            queue,
            max_groups_x: limits.max_compute_workgroups_per_dimension,
            info,
            threshold_pipeline,
            min_distance_pipeline,
            max_binding,
            pose_window: (max_binding / std::mem::size_of::<super::structs::GpuPose>() as u64)
                as usize,
            tile_configs: if software {
                SOFTWARE_TILE
            } else {
                DEFAULT_TILE
            },
            lane_budget: if software {
                super::pair_query::SOFTWARE_BUDGET
            } else {
                super::pair_query::HARDWARE_BUDGET
            },
            lanes: None,
            setup,
            fault,
        })
    }

    /// Replace stage `pair_query`'s kernels with ones compiled from `src` (the whole stage,
    /// `common.wgsl` included): for driver experiments (`examples/kernel_probe.rs`).
    pub fn recompile(&mut self, src: &str) -> Result<()> {
        let (t, m) = compile_query(&self.device, src)
            .map_err(|e| Error::runtime(format!("GPU adapter {}: {e}", self.info.name)))?;
        self.threshold_pipeline = t;
        self.min_distance_pipeline = m;
        Ok(())
    }

    /// True for software rasterisers (llvmpipe, lavapipe, SwiftShader).
    pub fn is_software(&self) -> bool {
        is_software(&self.info)
    }

    /// The adapter for `build --json` (`adapter`): name, backend, device type, driver, and the
    /// context's setup (`setup_s`: adapter, device, pipelines; paid once per process).
    pub fn adapter_json(&self) -> Value {
        json!({
            "name": self.info.name,
            "backend": format!("{:?}", self.info.backend).to_lowercase(),
            "device_type": format!("{:?}", self.info.device_type),
            "driver": self.info.driver,
            "driver_info": self.info.driver_info,
            "setup_s": self.setup,
        })
    }

    /// One line for stderr.
    pub fn describe(&self) -> String {
        format!(
            "{} ({:?}, {:?})",
            self.info.name, self.info.backend, self.info.device_type
        )
    }

    /// What the setup cost, for stderr.
    pub fn describe_setup(&self) -> String {
        format!(
            "setup: adapter {:.2} s, device {:.2} s, shaders {:.2} s",
            self.setup.adapter_s, self.setup.device_s, self.setup.pipelines_s
        )
    }

    /// The first asynchronous fault since the context was made, as a runtime error.
    pub fn check(&self) -> Result<()> {
        let g = self.fault.lock().unwrap_or_else(|p| p.into_inner());
        match g.as_ref() {
            Some(m) => Err(Error::runtime(format!("{m} (adapter {})", self.info.name))),
            None => Ok(()),
        }
    }

    /// Wait for all submitted work; device loss and timeouts become runtime errors.
    pub fn wait(&self) -> Result<()> {
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| Error::runtime(format!("GPU {}: poll: {e}", self.info.name)))?;
        self.check()
    }

    /// Create a buffer, turning an out-of-memory or validation failure into a runtime error.
    pub fn buffer(
        &self,
        label: &str,
        size: u64,
        usage: wgpu::BufferUsages,
    ) -> Result<wgpu::Buffer> {
        let oom = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let val = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let b = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: size.max(16).next_multiple_of(16),
            usage,
            mapped_at_creation: false,
        });
        let v = pollster::block_on(val.pop());
        let o = pollster::block_on(oom.pop());
        if let Some(e) = o.or(v) {
            return Err(Error::runtime(format!(
                "GPU {}: cannot allocate {label} ({size} bytes): {e}",
                self.info.name
            )));
        }
        Ok(b)
    }

    /// A storage buffer holding `data`.
    pub fn upload(&self, label: &str, data: &[u8]) -> Result<wgpu::Buffer> {
        let b = self.buffer(
            label,
            data.len() as u64,
            wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
        )?;
        self.queue.write_buffer(&b, 0, data);
        Ok(b)
    }

    /// Copy `size` bytes of `src` back to the host.
    pub fn read_back(
        &self,
        src: &wgpu::Buffer,
        staging: &wgpu::Buffer,
        size: u64,
    ) -> Result<Vec<u8>> {
        let size = size.next_multiple_of(4);
        let mut enc = self.device.create_command_encoder(&Default::default());
        enc.copy_buffer_to_buffer(src, 0, staging, 0, Some(size));
        self.queue.submit([enc.finish()]);
        let slot = Arc::new(Mutex::new(None));
        let s2 = slot.clone();
        staging.map_async(wgpu::MapMode::Read, 0..size, move |r| {
            *s2.lock().unwrap_or_else(|p| p.into_inner()) = Some(r);
        });
        self.wait()?;
        let r = slot.lock().unwrap_or_else(|p| p.into_inner()).take();
        match r {
            Some(Ok(())) => {}
            Some(Err(e)) => {
                return Err(Error::runtime(format!("GPU {}: map: {e}", self.info.name)))
            }
            None => {
                return Err(Error::runtime(format!(
                    "GPU {}: map did not complete",
                    self.info.name
                )))
            }
        }
        let out = {
            let view = staging.get_mapped_range(0..size).map_err(|e| {
                Error::runtime(format!("GPU {}: mapped range: {e}", self.info.name))
            })?;
            view.to_vec()
        };
        staging.unmap();
        Ok(out)
    }
}

/// A software adapter (llvmpipe, lavapipe): wgpu reports its device type as `Cpu`.
fn is_software(info: &wgpu::AdapterInfo) -> bool {
    info.device_type == wgpu::DeviceType::Cpu
}

/// Mesa's lavapipe: the Vulkan driver on llvmpipe.
pub fn is_lavapipe(i: &wgpu::AdapterInfo) -> bool {
    i.backend == wgpu::Backend::Vulkan
        && i.device_type == wgpu::DeviceType::Cpu
        && (i.name.contains("llvmpipe") || i.driver.contains("llvmpipe"))
}

/// `vulkan, gl` for people, not `Backends(VULKAN | GL)`.
pub fn backend_names(b: wgpu::Backends) -> String {
    let names: Vec<&str> = [
        (wgpu::Backends::VULKAN, "vulkan"),
        (wgpu::Backends::GL, "gl"),
        (wgpu::Backends::METAL, "metal"),
        (wgpu::Backends::DX12, "dx12"),
        (wgpu::Backends::BROWSER_WEBGPU, "webgpu"),
    ]
    .iter()
    .filter(|(f, _)| b.contains(*f))
    .map(|(_, n)| *n)
    .collect();
    if names.is_empty() {
        "none".into()
    } else {
        names.join(", ")
    }
}
