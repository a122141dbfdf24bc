//! The GPU backend: WGSL compute passes through wgpu on a host-owned device.
