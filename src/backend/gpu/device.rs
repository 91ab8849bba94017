//! Finding adapters and opening a device: built once per backend and reused.
//! Errors the driver reports asynchronously are collected, not panicked on.

use crate::ensemble::{BackendError, GpuError, Precision};
use std::sync::{Arc, Mutex};

/// What `fullcar info` shows of one adapter.
#[derive(Debug, Clone)]
pub struct AdapterReport {
    /// The adapter's name, as the driver gives it.
    pub name: String,
    /// The graphics API (Vulkan, Metal, Dx12).
    pub backend: String,
    /// Discrete, integrated, virtual or CPU.
    pub device_type: String,
    /// The driver and its version.
    pub driver: String,
    /// Whether shaders may compute in f64 (SHADER_F64).
    pub f64: bool,
    /// Largest storage-buffer binding (bytes).
    pub max_storage_binding: u64,
    /// Largest buffer (bytes).
    pub max_buffer: u64,
    /// Most workgroups one dispatch may have along a dimension.
    pub max_workgroups_per_dim: u32,
    /// Most invocations one workgroup may have.
    pub max_invocations_per_workgroup: u32,
    /// Software rasterisers (e.g. Mesa's lavapipe) run on the CPU.
    pub is_software: bool,
}

/// How this process reaches its GPUs. The library reads no environment
/// variable for it: a program that wants wgpu's (`WGPU_BACKEND`,
/// `WGPU_VALIDATION`…) passes them through [`GpuSetup::with_wgpu_env`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GpuSetup {
    /// The graphics APIs to look for adapters on.
    pub backends: wgpu::Backends,
    /// wgpu's instance flags (validation, debug labels).
    pub flags: wgpu::InstanceFlags,
    /// Send the process's stderr to /dev/null while adapters are enumerated
    /// (Unix): the Vulkan loader prints noise there.
    pub quiet_loader: bool,
}

impl Default for GpuSetup {
    fn default() -> GpuSetup {
        GpuSetup {
            backends: wgpu::Backends::all(),
            flags: wgpu::InstanceFlags::default(),
            quiet_loader: false,
        }
    }
}

impl GpuSetup {
    /// This setup as modified by wgpu's own environment variables, read now.
    pub fn with_wgpu_env(self) -> GpuSetup {
        GpuSetup {
            backends: self.backends.with_env(),
            flags: self.flags.with_env(),
            ..self
        }
    }
}

static SETUP: std::sync::OnceLock<GpuSetup> = std::sync::OnceLock::new();

/// Sets how the process reaches its GPUs; to take effect it must come before
/// the first adapter probe. Returns false (and changes nothing) if the setup
/// was already fixed.
pub fn configure(setup: GpuSetup) -> bool {
    SETUP.set(setup).is_ok()
}

fn setup() -> GpuSetup {
    *SETUP.get_or_init(GpuSetup::default)
}

fn instance() -> wgpu::Instance {
    let setup = setup();
    let mut descriptor = wgpu::InstanceDescriptor::new_without_display_handle();
    descriptor.backends = setup.backends;
    descriptor.flags = setup.flags;
    wgpu::Instance::new(descriptor)
}

fn report(adapter: &wgpu::Adapter) -> AdapterReport {
    let info = adapter.get_info();
    let limits = adapter.limits();
    AdapterReport {
        name: info.name.clone(),
        backend: format!("{:?}", info.backend),
        device_type: format!("{:?}", info.device_type),
        driver: format!("{} {}", info.driver, info.driver_info)
            .trim()
            .to_string(),
        f64: adapter.features().contains(wgpu::Features::SHADER_F64),
        max_storage_binding: limits.max_storage_buffer_binding_size,
        max_buffer: limits.max_buffer_size,
        max_workgroups_per_dim: limits.max_compute_workgroups_per_dimension,
        max_invocations_per_workgroup: limits.max_compute_invocations_per_workgroup,
        is_software: info.device_type == wgpu::DeviceType::Cpu,
    }
}

/// Preference among adapters: discrete, integrated, virtual, then software.
fn rank(adapter: &wgpu::Adapter) -> u8 {
    match adapter.get_info().device_type {
        wgpu::DeviceType::DiscreteGpu => 0,
        wgpu::DeviceType::IntegratedGpu => 1,
        wgpu::DeviceType::VirtualGpu => 2,
        wgpu::DeviceType::Other => 3,
        wgpu::DeviceType::Cpu => 4,
    }
}

fn sorted_adapters() -> Vec<wgpu::Adapter> {
    let mut adapters =
        quiet_stderr(|| pollster::block_on(instance().enumerate_adapters(wgpu::Backends::all())));
    adapters.retain(|a| a.get_info().backend != wgpu::Backend::Noop);
    adapters.sort_by_key(rank);
    adapters
}

/// Runs `f` with the process's stderr sent to /dev/null: the Vulkan loader
/// and its layers print to it while adapters are enumerated (e.g. "error:
/// XDG_RUNTIME_DIR is invalid" from a window-system layer with no display),
/// which is noise to a user and says nothing about the run. Errors that
/// matter come back as values. Only when [`GpuSetup::quiet_loader`] asks.
#[cfg(not(unix))]
fn quiet_stderr<T>(f: impl FnOnce() -> T) -> T {
    f()
}

#[cfg(unix)]
fn quiet_stderr<T>(f: impl FnOnce() -> T) -> T {
    if !setup().quiet_loader {
        return f();
    }
    use std::os::fd::AsRawFd;
    let Ok(null) = std::fs::OpenOptions::new().write(true).open("/dev/null") else {
        return f();
    };
    // SAFETY: dup/dup2 on the process's own stderr and an open file; the
    // saved descriptor is put back and closed before returning.
    let saved = unsafe { libc::dup(2) };
    if saved < 0 {
        return f();
    }
    unsafe { libc::dup2(null.as_raw_fd(), 2) };
    let out = f();
    unsafe {
        libc::dup2(saved, 2);
        libc::close(saved);
    }
    out
}

/// Every adapter found, best first (the one the GPU backend would use first);
/// probed once per process.
pub fn discover() -> Vec<AdapterReport> {
    static FOUND: std::sync::OnceLock<Vec<AdapterReport>> = std::sync::OnceLock::new();
    FOUND
        .get_or_init(|| sorted_adapters().iter().map(report).collect())
        .clone()
}

/// An open device and queue with the adapter's limits, and a sink for errors
/// the driver raises outside any error scope.
pub struct GpuContext {
    /// The open device.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
    /// What the adapter is.
    pub report: AdapterReport,
    /// The limits the device was opened with.
    pub limits: wgpu::Limits,
    errors: Arc<Mutex<Vec<GpuError>>>,
}

/// The error kind of what the driver raised.
fn classify(e: &wgpu::Error) -> GpuError {
    match e {
        wgpu::Error::OutOfMemory { .. } => GpuError::OutOfMemory(e.to_string()),
        wgpu::Error::Validation { .. } => GpuError::Validation(e.to_string()),
        wgpu::Error::Internal { .. } => GpuError::Lost(e.to_string()),
    }
}

impl GpuContext {
    /// Opens the best adapter; `f64` requires SHADER_F64.
    pub fn open(precision: Precision) -> Result<GpuContext, BackendError> {
        let adapters = sorted_adapters();
        let adapter = adapters.first().ok_or(GpuError::NoAdapter)?;
        let report = report(adapter);
        let mut features = wgpu::Features::empty();
        if precision == Precision::F64 {
            if !report.f64 {
                return Err(GpuError::NoF64 {
                    adapter: report.name,
                }
                .into());
            }
            features |= wgpu::Features::SHADER_F64;
        }
        let limits = adapter.limits();
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("fullcar"),
            required_features: features,
            required_limits: limits.clone(),
            experimental_features: wgpu::ExperimentalFeatures::disabled(),
            memory_hints: wgpu::MemoryHints::Performance,
            trace: wgpu::Trace::Off,
        }))
        .map_err(|e| GpuError::Open {
            adapter: report.name.clone(),
            message: e.to_string(),
        })?;
        let errors = Arc::new(Mutex::new(Vec::new()));
        let sink = errors.clone();
        device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
            sink.lock().unwrap().push(classify(&e));
        }));
        Ok(GpuContext {
            device,
            queue,
            report,
            limits,
            errors,
        })
    }

    /// The first error the driver reported since the last check, if any.
    pub fn take_error(&self) -> Result<(), BackendError> {
        let first = self.errors.lock().unwrap().drain(..).next();
        match first {
            Some(e) => Err(e.into()),
            None => Ok(()),
        }
    }

    /// Blocks until all submitted work is done.
    pub fn wait(&self) -> Result<(), BackendError> {
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| GpuError::Lost(format!("waiting for the device failed: {e}")))?;
        self.take_error()
    }
}
