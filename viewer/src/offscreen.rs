//! Offscreen rendering on whatever adapter exists (the CPU adapter,
//! llvmpipe/lavapipe, on a machine without GPU): render a scene into a
//! texture and read it back as RGBA rows.

use crate::render::Renderer;
use crate::scene::Scene;
use anyhow::{anyhow, Context, Result};

/// The texture format of screenshots: plain RGBA8, so the PNG holds the
/// scene's sRGB values as they are.
pub const FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;

pub struct Offscreen {
    device: wgpu::Device,
    queue: wgpu::Queue,
    renderer: Renderer,
    pub adapter: wgpu::AdapterInfo,
}

impl Offscreen {
    /// Opens the CPU (fallback) adapter on Vulkan, the backend the goldens
    /// were made with; falls back to any adapter if there is none.
    pub fn new() -> Result<Offscreen> {
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
        desc.backends = wgpu::Backends::VULKAN;
        let instance = wgpu::Instance::new(desc);
        let opts = wgpu::RequestAdapterOptions { force_fallback_adapter: true, ..Default::default() };
        let adapter = match pollster::block_on(instance.request_adapter(&opts)) {
            Ok(a) => a,
            Err(_) => {
                let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle());
                pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions::default()))
                    .map_err(|e| anyhow!("no graphics adapter found ({e}); on a machine without GPU install mesa-vulkan-drivers (lavapipe)"))?
            }
        };
        let info = adapter.get_info();
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor::default()))
            .with_context(|| format!("opening a device on {}", info.name))?;
        let renderer = Renderer::new(&device, &queue, FORMAT);
        Ok(Offscreen { device, queue, renderer, adapter: info })
    }

    /// Renders `scene` and returns its pixels, RGBA8, rows top to bottom.
    pub fn render(&mut self, scene: &Scene) -> Result<Vec<u8>> {
        let (w, h) = scene.size;
        anyhow::ensure!(w > 0 && h > 0 && w <= 8192 && h <= 8192, "image size {w}x{h} must be 1..8192 each way");
        let texture = self.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("recna offscreen"),
            size: wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
        self.renderer.render(&self.device, &self.queue, &view, scene)?;
        let align = wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let row = 4 * w;
        let padded = row.div_ceil(align) * align;
        let buffer = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("recna readback"),
            size: u64::from(padded) * u64::from(h),
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        let mut encoder =
            self.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("recna readback") });
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: &texture,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &buffer,
                layout: wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(padded), rows_per_image: Some(h) },
            },
            wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
        );
        self.queue.submit(Some(encoder.finish()));
        let slice = buffer.slice(..);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        self.device.poll(wgpu::PollType::wait_indefinitely()).map_err(|e| anyhow!("waiting for the GPU: {e}"))?;
        rx.recv().context("readback callback")?.map_err(|e| anyhow!("mapping the readback buffer: {e}"))?;
        let data = slice.get_mapped_range().map_err(|e| anyhow!("reading the readback buffer: {e:?}"))?;
        let mut out = Vec::with_capacity((row * h) as usize);
        for r in 0..h as usize {
            let start = r * padded as usize;
            out.extend_from_slice(&data[start..start + row as usize]);
        }
        drop(data);
        buffer.unmap();
        Ok(out)
    }
}

/// Writes RGBA8 pixels as a PNG (atomically).
pub fn write_png(path: &std::path::Path, size: (u32, u32), rgba: &[u8]) -> Result<()> {
    let mut bytes = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut bytes, size.0, size.1);
        enc.set_color(png::ColorType::Rgba);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_compression(png::Compression::Balanced);
        let mut w = enc.write_header()?;
        w.write_image_data(rgba)?;
    }
    recna::model::write_atomic(path, &bytes).with_context(|| format!("writing {}", path.display()))
}

/// Reads a PNG as RGBA8 pixels and its size.
pub fn read_png(path: &std::path::Path) -> Result<((u32, u32), Vec<u8>)> {
    let file = std::fs::File::open(path).with_context(|| format!("opening {}", path.display()))?;
    let mut dec = png::Decoder::new(std::io::BufReader::new(file));
    dec.set_transformations(png::Transformations::EXPAND);
    let mut reader = dec.read_info().with_context(|| format!("reading {}", path.display()))?;
    let mut buf = vec![0; reader.output_buffer_size().context("PNG too large")?];
    let info = reader.next_frame(&mut buf)?;
    anyhow::ensure!(
        info.color_type == png::ColorType::Rgba && info.bit_depth == png::BitDepth::Eight,
        "{}: expected 8-bit RGBA",
        path.display()
    );
    buf.truncate(info.buffer_size());
    Ok(((info.width, info.height), buf))
}
