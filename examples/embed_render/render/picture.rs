//! The rendered image: its texture, the copy into a mappable buffer (after the drawing, in
//! the frame's encoder) and the wait for it, rows unpadded into tightly packed RGBA8.

use std::sync::mpsc;
use std::time::Duration;

use inhand::{Error, Result};

/// An RGBA8 image, rows from the top, 4 bytes per pixel.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Picture {
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
    /// `width * height * 4` bytes.
    pub rgba: Vec<u8>,
}

impl Picture {
    /// The pixel at column `x`, row `y`.
    pub fn pixel(&self, x: u32, y: u32) -> [u8; 4] {
        let i = 4 * (y as usize * self.width as usize + x as usize);
        [
            self.rgba[i],
            self.rgba[i + 1],
            self.rgba[i + 2],
            self.rgba[i + 3],
        ]
    }
}

/// The resolved colour target and its readback buffer.
pub struct Readback {
    width: u32,
    height: u32,
    padded_row: u32,
    buffer: wgpu::Buffer,
}

impl Readback {
    /// A readback buffer for a `width` x `height` RGBA8 texture.
    pub fn new(device: &wgpu::Device, width: u32, height: u32) -> Self {
        let padded_row = (width * 4).next_multiple_of(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT);
        let buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("embed_render picture readback"),
            size: padded_row as u64 * height as u64,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Self {
            width,
            height,
            padded_row,
            buffer,
        }
    }

    /// Records the copy of `texture` (the resolved picture) into the readback buffer.
    pub fn record_copy(&self, encoder: &mut wgpu::CommandEncoder, texture: &wgpu::Texture) {
        encoder.copy_texture_to_buffer(
            texture.as_image_copy(),
            wgpu::TexelCopyBufferInfo {
                buffer: &self.buffer,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(self.padded_row),
                    rows_per_image: Some(self.height),
                },
            },
            wgpu::Extent3d {
                width: self.width,
                height: self.height,
                depth_or_array_layers: 1,
            },
        );
    }

    /// Waits for `submission` (at most `timeout`) and returns the picture.
    pub fn read(
        &self,
        device: &wgpu::Device,
        submission: wgpu::SubmissionIndex,
        timeout: Duration,
    ) -> Result<Picture> {
        let (sender, receiver) = mpsc::channel();
        self.buffer
            .slice(..)
            .map_async(wgpu::MapMode::Read, move |r| {
                // The receiver waits below; a send error means it gave up.
                let _ = sender.send(r);
            });
        device
            .poll(wgpu::PollType::Wait {
                submission_index: Some(submission),
                timeout: Some(timeout),
            })
            .map_err(|e| Error::Gpu(format!("waiting for the frame failed: {e}")))?;
        receiver
            .recv_timeout(timeout)
            .map_err(|_| Error::Gpu("the picture readback was never mapped".to_owned()))?
            .map_err(|e| Error::Gpu(format!("mapping the picture failed: {e}")))?;
        let row = self.width as usize * 4;
        let mut rgba = Vec::with_capacity(row * self.height as usize);
        {
            let view = self
                .buffer
                .slice(..)
                .get_mapped_range()
                .map_err(|e| Error::Gpu(format!("reading the picture failed: {e}")))?;
            for y in 0..self.height as usize {
                let start = y * self.padded_row as usize;
                rgba.extend_from_slice(&view[start..start + row]);
            }
        }
        self.buffer.unmap();
        Ok(Picture {
            width: self.width,
            height: self.height,
            rgba,
        })
    }
}
