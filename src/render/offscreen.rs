//! Offscreen targets: a multisampled colour target resolved into an sRGB texture, a depth
//! buffer, the face-id target, and for a window a plain RGBA8 copy of the picture for egui to
//! show, with read-back into memory and PNG output.

use std::path::Path;

use super::gpu::DeviceQueue;
use super::held;
use super::renderer::{DEPTH_FORMAT, ID_FORMAT};
use super::{Camera, DrawSettings, RenderError, Renderer, Scene};

/// What one picture draws: the scene, from where and how, by which renderer.
#[derive(Clone, Copy)]
pub struct Shot<'a> {
    pub renderer: &'a Renderer,
    pub scene: &'a Scene,
    pub camera: &'a Camera,
    pub settings: &'a DrawSettings,
}

impl Shot<'_> {
    /// Writes the uniforms for a target of this aspect ratio.
    fn prepare(&self, gpu: DeviceQueue<'_>, aspect: f32) {
        self.renderer
            .prepare(gpu.queue, self.scene, self.camera, self.settings, aspect);
    }
}

/// An 8-bit sRGB RGBA picture, rows top to bottom.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Image {
    pub width: u32,
    pub height: u32,
    pub rgba: Vec<u8>,
}

impl Image {
    pub fn pixel(&self, x: u32, y: u32) -> [u8; 4] {
        let i = 4 * (y as usize * self.width as usize + x as usize);
        [
            self.rgba[i],
            self.rgba[i + 1],
            self.rgba[i + 2],
            self.rgba[i + 3],
        ]
    }

    /// Whether every pixel is the same colour (as a picture of the background alone is).
    pub fn is_uniform(&self) -> bool {
        let mut pixels = self.rgba.chunks_exact(4);
        let first = pixels.next();
        pixels.all(|p| Some(p) == first)
    }

    /// Writes the picture as a PNG file; one that could not be written whole is taken away
    /// again.
    pub fn write_png(&self, path: &Path) -> std::io::Result<()> {
        crate::io::write_or_remove(path, |w| self.write_png_to(w))
    }

    /// Encodes the picture as PNG into `w` (standard output, for `render --out -`).
    pub fn write_png_to(&self, w: &mut impl std::io::Write) -> std::io::Result<()> {
        let mut enc = png::Encoder::new(w, self.width, self.height);
        enc.set_color(png::ColorType::Rgba);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_source_srgb(png::SrgbRenderingIntent::Perceptual);
        let mut w = enc.write_header().map_err(io_error)?;
        w.write_image_data(&self.rgba).map_err(io_error)?;
        w.finish().map_err(io_error)
    }
}

/// The encoder's error as the I/O error it carries, where it is one (a closed pipe is told
/// apart by its kind), else as one of its own.
fn io_error(e: png::EncodingError) -> std::io::Error {
    match e {
        png::EncodingError::IoError(e) => e,
        e => std::io::Error::other(e),
    }
}

/// The display copy's format: [`Offscreen::FORMAT`]'s bytes, read without sRGB decoding.
const DISPLAY_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;

/// Render targets of one size.
pub struct Offscreen {
    pub width: u32,
    pub height: u32,
    samples: u32,
    msaa: Option<wgpu::TextureView>,
    resolve: wgpu::Texture,
    resolve_view: wgpu::TextureView,
    /// The copy egui shows ([`Offscreen::for_display`]); none for pictures that only go to
    /// memory or a file.
    display: Option<wgpu::Texture>,
    depth: wgpu::TextureView,
    ids: wgpu::Texture,
    ids_view: wgpu::TextureView,
    ids_depth: wgpu::TextureView,
}

/// The bytes of a read-back row of `width` RGBA8 (or R32) pixels: as many as wgpu's copies
/// align rows to.
fn padded_row(width: u32) -> u32 {
    (4 * width).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT
}

fn texture(
    device: &wgpu::Device,
    (width, height): (u32, u32),
    format: wgpu::TextureFormat,
    samples: u32,
    usage: wgpu::TextureUsages,
) -> wgpu::Texture {
    device.create_texture(&wgpu::TextureDescriptor {
        label: Some("offscreen"),
        size: wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: samples,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage,
        view_formats: &[],
    })
}

impl Offscreen {
    /// The colour format of the resolved picture.
    pub const FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;

    /// Targets of `width × height` for a renderer made with `samples` samples.
    pub fn new(
        gpu: DeviceQueue<'_>,
        width: u32,
        height: u32,
        samples: u32,
    ) -> Result<Offscreen, RenderError> {
        let max = gpu.device.limits().max_texture_dimension_2d;
        if width == 0 || height == 0 || width > max || height > max {
            return Err(RenderError::Size(width, height, max));
        }
        let device = &gpu.device;
        let size = (width, height);
        let attach = wgpu::TextureUsages::RENDER_ATTACHMENT;
        let copy = wgpu::TextureUsages::COPY_SRC | attach;
        // 4 bytes a sample of depth, and of colour where it is multisampled, and 4 a pixel of
        // resolved colour, of ids and of their depth.
        let s = u64::from(samples);
        let per_pixel = 4 * (if samples > 1 { s } else { 0 } + s + 3);
        let bytes = per_pixel * u64::from(width) * u64::from(height);
        held(device, "the picture's targets", bytes, || {
            let msaa = (samples > 1).then(|| {
                texture(device, size, Self::FORMAT, samples, attach)
                    .create_view(&Default::default())
            });
            let resolve = texture(device, size, Self::FORMAT, 1, copy);
            let ids = texture(device, size, ID_FORMAT, 1, copy);
            Offscreen {
                width,
                height,
                samples,
                msaa,
                resolve_view: resolve.create_view(&Default::default()),
                resolve,
                display: None,
                depth: texture(device, size, DEPTH_FORMAT, samples, attach)
                    .create_view(&Default::default()),
                ids_view: ids.create_view(&Default::default()),
                ids,
                ids_depth: texture(device, size, DEPTH_FORMAT, 1, attach)
                    .create_view(&Default::default()),
            }
        })
    }

    /// Targets as [`Offscreen::new`] makes them, and the copy of the picture that a window's
    /// egui shows ([`Offscreen::display_view`]).
    pub fn for_display(
        gpu: DeviceQueue<'_>,
        width: u32,
        height: u32,
        samples: u32,
    ) -> Result<Offscreen, RenderError> {
        let mut target = Offscreen::new(gpu, width, height, samples)?;
        // A copy, not a second view of `resolve` in the other format: such views need a
        // capability (VIEW_FORMATS) that GL devices such as Mesa's llvmpipe lack.
        let bytes = 4 * u64::from(width) * u64::from(height);
        let display = held(
            gpu.device,
            "the picture's copy for the window",
            bytes,
            || {
                texture(
                    gpu.device,
                    (width, height),
                    DISPLAY_FORMAT,
                    1,
                    wgpu::TextureUsages::COPY_DST
                        | wgpu::TextureUsages::TEXTURE_BINDING
                        | wgpu::TextureUsages::COPY_SRC,
                )
            },
        )?;
        target.display = Some(display);
        Ok(target)
    }

    /// The picture that [`Offscreen::submit`] draws, as plain RGBA8 (its bytes are
    /// sRGB-encoded, which is what egui expects of a texture it shows); `None` for targets
    /// made without it.
    pub fn display_view(&self) -> Option<wgpu::TextureView> {
        self.display
            .as_ref()
            .map(|d| d.create_view(&Default::default()))
    }

    /// The picture as [`Offscreen::submit`] last left it for the window, read back: the display
    /// copy's bytes, or the target's where there is no copy.
    pub fn displayed(&self, gpu: DeviceQueue<'_>) -> Result<Image, RenderError> {
        let enc = gpu.device.create_command_encoder(&Default::default());
        let rgba = self.read(gpu, enc, self.display.as_ref().unwrap_or(&self.resolve))?;
        Ok(Image {
            width: self.width,
            height: self.height,
            rgba,
        })
    }

    /// Records the colour pass and the copy into the display texture (if any), and submits them
    /// without waiting: the caller's own submission (a window's frame) comes after it on the
    /// same queue.
    pub fn submit(&self, gpu: DeviceQueue<'_>, shot: &Shot<'_>) {
        let mut enc = self.encode(gpu, shot);
        if let Some(display) = &self.display {
            // Formats that differ only in sRGB copy byte for byte.
            enc.copy_texture_to_texture(
                self.resolve.as_image_copy(),
                display.as_image_copy(),
                self.resolve.size(),
            );
        }
        gpu.queue.submit([enc.finish()]);
    }

    pub fn aspect(&self) -> f32 {
        self.width as f32 / self.height as f32
    }

    /// Draws the shot's scene and reads the picture back.
    pub fn render(&self, gpu: DeviceQueue<'_>, shot: &Shot<'_>) -> Result<Image, RenderError> {
        let enc = self.encode(gpu, shot);
        let rgba = self.read(gpu, enc, &self.resolve)?;
        // The pass clears to opaque and draws opaque. GL gives no error for targets it cannot
        // make (llvmpipe's past 2 GiB: 4 samples of 16384x8200) and reads back zeros.
        if rgba.chunks_exact(4).any(|p| p[3] == 0) {
            return Err(RenderError::Undrawn(self.width, self.height));
        }
        Ok(Image {
            width: self.width,
            height: self.height,
            rgba,
        })
    }

    /// Draws the shot's scene and waits until the GPU has finished, without reading anything back: one
    /// frame, as the benchmark times it (a window's frame copies it for egui too).
    pub fn draw(&self, gpu: DeviceQueue<'_>, shot: &Shot<'_>) -> Result<(), RenderError> {
        let enc = self.encode(gpu, shot);
        gpu.queue.submit([enc.finish()]);
        gpu.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map(|_| ())
            .map_err(|e| RenderError::Readback(e.to_string()))
    }

    /// Prepares the uniforms and records the colour pass.
    fn encode(&self, gpu: DeviceQueue<'_>, shot: &Shot<'_>) -> wgpu::CommandEncoder {
        shot.prepare(gpu, self.aspect());
        let mut enc = gpu.device.create_command_encoder(&Default::default());
        {
            let [r, g, b] = super::colormap::to_linear(shot.settings.background);
            let (view, resolve_target) = match &self.msaa {
                Some(msaa) => (msaa, Some(&self.resolve_view)),
                None => (&self.resolve_view, None),
            };
            let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("colour"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view,
                    depth_slice: None,
                    resolve_target,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color {
                            r: r as f64,
                            g: g as f64,
                            b: b as f64,
                            a: 1.0,
                        }),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: Some(depth_attachment(&self.depth)),
                ..Default::default()
            });
            shot.renderer.paint(&mut pass, shot.scene, shot.settings);
        }
        enc
    }

    /// Draws the face-id target and reads it back: per pixel, row by row, the face index, or
    /// `None` where no face is.
    pub fn render_ids(
        &self,
        gpu: DeviceQueue<'_>,
        shot: &Shot<'_>,
    ) -> Result<Vec<Option<u32>>, RenderError> {
        let bytes = self.id_bytes(gpu, shot)?;
        Ok(bytes
            .chunks_exact(4)
            .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]).checked_sub(1))
            .collect())
    }

    /// Whether any face covers a pixel, from the face ids as read back: no second copy of
    /// twice their size, which a large picture has no memory for.
    pub fn covers_any(&self, gpu: DeviceQueue<'_>, shot: &Shot<'_>) -> Result<bool, RenderError> {
        let bytes = self.id_bytes(gpu, shot)?;
        Ok(bytes.iter().any(|&b| b != 0))
    }

    /// The face-id target drawn and read back, 4 bytes a pixel: the face index plus one, 0
    /// where no face is.
    fn id_bytes(&self, gpu: DeviceQueue<'_>, shot: &Shot<'_>) -> Result<Vec<u8>, RenderError> {
        shot.prepare(gpu, self.aspect());
        let mut enc = gpu.device.create_command_encoder(&Default::default());
        {
            let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("face ids"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &self.ids_view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: Some(depth_attachment(&self.ids_depth)),
                ..Default::default()
            });
            shot.renderer.paint_ids(&mut pass, shot.scene);
        }
        self.read(gpu, enc, &self.ids)
    }

    /// The number of samples the colour target has.
    pub fn samples(&self) -> u32 {
        self.samples
    }

    /// Finishes `enc` with a copy of `tex` (4 bytes a texel) into a buffer and maps it.
    fn read(
        &self,
        gpu: DeviceQueue<'_>,
        mut enc: wgpu::CommandEncoder,
        tex: &wgpu::Texture,
    ) -> Result<Vec<u8>, RenderError> {
        let (row, padded) = (4 * self.width, padded_row(self.width));
        // Checked here rather than where wgpu would panic on it; the window's picture, which is
        // not read back, is drawn whatever this allows.
        let (bytes, limit) = (
            u64::from(padded) * u64::from(self.height),
            gpu.device.limits().max_buffer_size,
        );
        if bytes > limit {
            let what = "the picture's read-back";
            return Err(RenderError::TooLarge { what, bytes, limit });
        }
        let buffer = held(gpu.device, "the picture's read-back", bytes, || {
            gpu.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("read-back"),
                size: bytes,
                usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
                mapped_at_creation: false,
            })
        })?;
        enc.copy_texture_to_buffer(
            tex.as_image_copy(),
            wgpu::TexelCopyBufferInfo {
                buffer: &buffer,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(padded),
                    rows_per_image: Some(self.height),
                },
            },
            tex.size(),
        );
        gpu.queue.submit([enc.finish()]);
        let slice = buffer.slice(..);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        gpu.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| RenderError::Readback(e.to_string()))?;
        // GL's device has no memory error to give for the buffer it could not make, and fails
        // only here, where it maps it.
        rx.recv()
            .map_err(|e| RenderError::Readback(e.to_string()))?
            .map_err(|e| {
                RenderError::Readback(format!(
                    "{e} ({bytes} bytes; a device out of memory fails so: try a smaller picture)"
                ))
            })?;
        let data = slice
            .get_mapped_range()
            .map_err(|e| RenderError::Readback(e.to_string()))?;
        // In usize: 4 bytes × 32768² (a large device's most) is 2^32. A picture this machine
        // has no memory for is an error, not an abort.
        let size = row as usize * self.height as usize;
        let mut out = Vec::new();
        out.try_reserve_exact(size)
            .map_err(|_| RenderError::PictureMemory(size as u64))?;
        for y in 0..self.height as usize {
            out.extend_from_slice(&data[y * padded as usize..y * padded as usize + row as usize]);
        }
        drop(data);
        buffer.unmap();
        Ok(out)
    }
}

fn depth_attachment(view: &wgpu::TextureView) -> wgpu::RenderPassDepthStencilAttachment<'_> {
    wgpu::RenderPassDepthStencilAttachment {
        view,
        depth_ops: Some(wgpu::Operations {
            // Reversed depth (the camera's projection): 0 is the far plane.
            load: wgpu::LoadOp::Clear(0.0),
            store: wgpu::StoreOp::Store,
        }),
        stencil_ops: None,
    }
}
