//! Choosing the device the networks run on, by name, at start-up.

use burn::tensor::Device;

/// A device name that cannot run here.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum DeviceError {
    /// The name is not a known backend.
    #[error("unknown device '{0}': give auto, flex (or cpu) or wgpu")]
    Unknown(String),
    /// `wgpu` was asked for, but this build has no GPU backend.
    #[error(
        "device 'wgpu': this build has no GPU backend (built without the sacnav-learner \
         feature 'gpu'); use 'flex' or 'auto', or rebuild with the default features"
    )]
    NotBuilt,
    /// `wgpu` was asked for, but no graphics adapter answered.
    #[error("device 'wgpu': no Vulkan, Metal or DX12 adapter found; use 'flex' or 'auto'")]
    NoAdapter,
}

/// The device chosen, and what it is, for the start-up message.
#[derive(Debug, Clone)]
pub struct ChosenDevice {
    /// The device.
    pub device: Device,
    /// The backend: "flex" or "wgpu".
    pub backend: &'static str,
    /// The adapter behind a wgpu device (name and kind), or how the CPU backend runs.
    pub detail: String,
}

impl std::fmt::Display for ChosenDevice {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} ({})", self.backend, self.detail)
    }
}

/// The device called `name`:
/// - `flex` (or `cpu`): burn's CPU backend, multi-threaded with SIMD;
/// - `wgpu`: burn's GPU backend on wgpu's preferred adapter (a real GPU where there is one;
///   on a machine with only a software rasteriser such as lavapipe, that one, very slowly);
/// - `auto`: `wgpu` where a discrete, integrated or virtual GPU is present, else `flex`.
pub fn choose_device(name: &str) -> Result<ChosenDevice, DeviceError> {
    let flex = || ChosenDevice {
        device: Device::flex(),
        backend: "flex",
        detail: format!(
            "burn's CPU backend, {} threads",
            std::thread::available_parallelism().map_or(1, |n| n.get())
        ),
    };
    match name {
        "flex" | "cpu" => Ok(flex()),
        "wgpu" => gpu::wgpu(false)?.ok_or(DeviceError::NoAdapter),
        "auto" => Ok(gpu::wgpu(true).ok().flatten().unwrap_or_else(flex)),
        other => Err(DeviceError::Unknown(other.to_string())),
    }
}

/// The device called `name` ([`choose_device`]).
pub fn select_device(name: &str) -> Result<Device, DeviceError> {
    choose_device(name).map(|c| c.device)
}

#[cfg(feature = "gpu")]
mod gpu {
    use burn::tensor::{Device, DeviceKind};

    use super::{ChosenDevice, DeviceError};

    /// A wgpu device on the adapter wgpu prefers; `None` where no adapter answers, or where
    /// `real_gpu_only` and the best adapter is a CPU rasteriser. (Never an error here: the
    /// signature is that of the build without a GPU backend.)
    pub(super) fn wgpu(real_gpu_only: bool) -> Result<Option<ChosenDevice>, DeviceError> {
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor {
            backends: wgpu::Backends::VULKAN | wgpu::Backends::METAL | wgpu::Backends::DX12,
            ..wgpu::InstanceDescriptor::new_without_display_handle()
        });
        let adapters = pollster::block_on(instance.enumerate_adapters(wgpu::Backends::all()));
        let rank = |t: wgpu::DeviceType| match t {
            wgpu::DeviceType::DiscreteGpu => 0,
            wgpu::DeviceType::IntegratedGpu => 1,
            wgpu::DeviceType::VirtualGpu => 2,
            wgpu::DeviceType::Other => 3,
            wgpu::DeviceType::Cpu => 4,
        };
        let Some(info) = adapters
            .iter()
            .map(wgpu::Adapter::get_info)
            .min_by_key(|i| rank(i.device_type))
        else {
            return Ok(None);
        };
        let kind = match info.device_type {
            wgpu::DeviceType::DiscreteGpu => DeviceKind::DiscreteGpu(0),
            wgpu::DeviceType::IntegratedGpu => DeviceKind::IntegratedGpu(0),
            wgpu::DeviceType::VirtualGpu => DeviceKind::VirtualGpu(0),
            wgpu::DeviceType::Cpu if !real_gpu_only => DeviceKind::Cpu,
            wgpu::DeviceType::Other if !real_gpu_only => DeviceKind::DefaultDevice,
            _ => return Ok(None),
        };
        Ok(Some(ChosenDevice {
            device: Device::wgpu(kind),
            backend: "wgpu",
            detail: format!(
                "{} on {:?}, {:?}",
                info.name, info.backend, info.device_type
            ),
        }))
    }
}

#[cfg(not(feature = "gpu"))]
mod gpu {
    use super::{ChosenDevice, DeviceError};

    /// No GPU backend in this build.
    pub(super) fn wgpu(_real_gpu_only: bool) -> Result<Option<ChosenDevice>, DeviceError> {
        Err(DeviceError::NotBuilt)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn devices_are_chosen_by_name_and_unknown_names_are_refused() {
        assert_eq!(choose_device("flex").unwrap().backend, "flex");
        assert_eq!(choose_device("cpu").unwrap().backend, "flex");
        assert_eq!(
            choose_device("tpu").unwrap_err(),
            DeviceError::Unknown("tpu".into())
        );
        // `auto` always gives a device: the GPU backend only on a real GPU.
        let auto = choose_device("auto").unwrap();
        assert!(["flex", "wgpu"].contains(&auto.backend), "{auto}");
        if auto.backend == "wgpu" {
            assert!(!auto.detail.contains("Cpu"), "{auto}");
        }
    }
}
