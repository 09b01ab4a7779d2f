//! The GPU device: a host's, for embedding, or one made here for tools and tests.

use std::fmt;

use thiserror::Error;

/// Why no GPU device could be made.
#[derive(Debug, Error)]
pub enum GpuError {
    /// No adapter matched. On a machine without a GPU, Mesa's llvmpipe (GL) or lavapipe
    /// (Vulkan, package `mesa-vulkan-drivers`) provide one.
    #[error("no GPU adapter found (backends: {backends}): {reason}")]
    NoAdapter {
        /// The backends that were searched.
        backends: String,
        /// wgpu's explanation.
        reason: String,
    },
    /// The adapter refused to create a device.
    #[error("the adapter {adapter} could not create a device: {reason}")]
    RequestDevice {
        /// The adapter's name.
        adapter: String,
        /// wgpu's explanation.
        reason: String,
    },
}

/// What the renderer runs on.
#[derive(Clone, Debug)]
pub struct AdapterSummary {
    /// The adapter's name, e.g. "llvmpipe (LLVM 15.0.6, 256 bits)".
    pub name: String,
    /// The backend, e.g. "Vulkan" or "Gl".
    pub backend: String,
    /// Integrated, discrete, virtual, CPU or other.
    pub device_type: String,
    /// The driver and its version.
    pub driver: String,
    /// Whether the renderer times its passes with GPU timestamps (otherwise, CPU wall clock).
    pub timestamps: bool,
}

impl fmt::Display for AdapterSummary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} ({}, {}, driver {}; pass timing: {})",
            self.name,
            self.backend,
            self.device_type,
            if self.driver.is_empty() {
                "unknown"
            } else {
                &self.driver
            },
            if self.timestamps {
                "GPU timestamps"
            } else {
                "CPU clock"
            }
        )
    }
}

/// A device and its queue, and what they can do.
#[derive(Clone, Debug)]
pub struct GpuContext {
    /// The device.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
    /// What it runs on.
    pub adapter: AdapterSummary,
    /// The adapter's capabilities below full WebGPU (relevant on GL).
    pub downlevel: wgpu::DownlevelCapabilities,
    /// Whether the HDR colour and depth formats can be 4× multisampled.
    pub msaa4: bool,
}

impl GpuContext {
    /// Wraps a host's device and queue, created from `adapter`. The renderer uses GPU
    /// timestamps if the device was created with `Features::TIMESTAMP_QUERY`.
    pub fn from_device(adapter: &wgpu::Adapter, device: wgpu::Device, queue: wgpu::Queue) -> Self {
        let timestamps = device.features().contains(wgpu::Features::TIMESTAMP_QUERY);
        let can = |f| {
            adapter
                .get_texture_format_features(f)
                .flags
                .sample_count_supported(4)
        };
        Self {
            adapter: summarize(&adapter.get_info(), timestamps),
            downlevel: adapter.get_downlevel_capabilities(),
            msaa4: can(crate::passes::HDR_FORMAT) && can(crate::passes::DEPTH_FORMAT),
            device,
            queue,
        }
    }

    /// Creates a device of its own, on the adapter wgpu picks. The `WGPU_BACKEND` environment
    /// variable (`vulkan`, `gl`, …) restricts the backends searched, and `WGPU_ADAPTER_NAME`
    /// picks an adapter by name.
    pub fn headless() -> Result<Self, GpuError> {
        pollster::block_on(Self::headless_async())
    }

    async fn headless_async() -> Result<Self, GpuError> {
        let desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
        let backends = format!("{:?}", desc.backends);
        let instance = wgpu::Instance::new(desc);
        let adapter = match wgpu::util::initialize_adapter_from_env(&instance, None).await {
            Ok(a) => a,
            Err(_) => instance
                .request_adapter(&wgpu::RequestAdapterOptions {
                    power_preference: wgpu::PowerPreference::HighPerformance,
                    force_fallback_adapter: false,
                    compatible_surface: None,
                    apply_limit_buckets: false,
                })
                .await
                .map_err(|e| GpuError::NoAdapter {
                    backends,
                    reason: e.to_string(),
                })?,
        };
        let info = adapter.get_info();
        let wanted = wgpu::Features::TIMESTAMP_QUERY;
        let features = adapter.features() & wanted;
        let (device, queue) = adapter
            .request_device(&wgpu::DeviceDescriptor {
                label: Some("radiant"),
                required_features: features,
                required_limits: adapter.limits(),
                experimental_features: wgpu::ExperimentalFeatures::disabled(),
                memory_hints: wgpu::MemoryHints::Performance,
                trace: wgpu::Trace::Off,
            })
            .await
            .map_err(|e| GpuError::RequestDevice {
                adapter: info.name.clone(),
                reason: e.to_string(),
            })?;
        Ok(Self::from_device(&adapter, device, queue))
    }
}

/// Every adapter wgpu can see (honouring `WGPU_BACKEND`), for diagnostics.
pub fn list_adapters() -> Vec<AdapterSummary> {
    let desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
    let backends = desc.backends;
    let instance = wgpu::Instance::new(desc);
    pollster::block_on(instance.enumerate_adapters(backends))
        .iter()
        .map(|a| {
            summarize(
                &a.get_info(),
                a.features().contains(wgpu::Features::TIMESTAMP_QUERY),
            )
        })
        .collect()
}

fn summarize(info: &wgpu::AdapterInfo, timestamps: bool) -> AdapterSummary {
    AdapterSummary {
        name: info.name.clone(),
        backend: format!("{:?}", info.backend),
        device_type: format!("{:?}", info.device_type),
        driver: format!("{} {}", info.driver, info.driver_info)
            .trim()
            .to_string(),
        timestamps,
    }
}
