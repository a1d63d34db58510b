//! Choosing the device the networks run on, by name, at start-up.

use burn::tensor::Device;

/// A device name that this build cannot run.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum DeviceError {
    /// The name is not a known backend.
    #[error("unknown device '{0}': this build runs on 'flex' (burn's CPU backend)")]
    Unknown(String),
}

/// The device called `name`: `flex` (burn's CPU backend, multi-threaded, SIMD); `cpu` is
/// the same.
pub fn select_device(name: &str) -> Result<Device, DeviceError> {
    match name {
        "flex" | "cpu" => Ok(Device::flex()),
        other => Err(DeviceError::Unknown(other.to_string())),
    }
}
