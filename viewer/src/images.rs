//! The image layer: draws a scene's [`Image`]s (the heatmap) as textured
//! quads, one texture a slot, kept while the image's size stays the same.
//! The texture is sRGB when the target is, so the image's sRGB bytes reach
//! the screen unchanged either way (as the shapes' colours do).

use crate::scene::{Image, Scene};
use bytemuck::{Pod, Zeroable};

#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
struct Vertex {
    pos: [f32; 2],
    uv: [f32; 2],
}

const SHADER: &str = r#"
struct VOut {
    @builtin(position) pos: vec4<f32>,
    @location(0) uv: vec2<f32>,
};

@group(0) @binding(0) var image: texture_2d<f32>;
@group(0) @binding(1) var image_sampler: sampler;

@vertex
fn vs(@location(0) pos: vec2<f32>, @location(1) uv: vec2<f32>) -> VOut {
    var o: VOut;
    o.pos = vec4<f32>(pos, 0.0, 1.0);
    o.uv = uv;
    return o;
}

@fragment
fn fs(i: VOut) -> @location(0) vec4<f32> {
    return textureSample(image, image_sampler, i.uv);
}
"#;

/// One image's texture, bind group and quad.
struct Slot {
    size: (u32, u32),
    texture: wgpu::Texture,
    bind_group: wgpu::BindGroup,
    quad: wgpu::Buffer,
}

/// Draws images; see the module docs.
pub struct ImageLayer {
    pipeline: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    sampler: wgpu::Sampler,
    texture_format: wgpu::TextureFormat,
    slots: Vec<Slot>,
    prepared: usize,
}

impl ImageLayer {
    pub fn new(device: &wgpu::Device, target: wgpu::TextureFormat) -> ImageLayer {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("recna images"),
            source: wgpu::ShaderSource::Wgsl(SHADER.into()),
        });
        let (layout, pipeline_layout) = texture_layouts(device, "recna images");
        let attributes = wgpu::vertex_attr_array![0 => Float32x2, 1 => Float32x2];
        let stride = std::mem::size_of::<Vertex>();
        let pipeline =
            crate::render::pipeline(device, &module, &pipeline_layout, stride, &attributes, target, "recna images");
        // Nearest texels: every pixel shows one unit at one step, never a
        // blend that no unit had (with more units than pixel rows, rows are
        // sampled evenly).
        let sampler = nearest_sampler(device, "recna image");
        let texture_format =
            if target.is_srgb() { wgpu::TextureFormat::Rgba8UnormSrgb } else { wgpu::TextureFormat::Rgba8Unorm };
        ImageLayer { pipeline, layout, sampler, texture_format, slots: Vec::new(), prepared: 0 }
    }

    fn slot(&self, device: &wgpu::Device, size: (u32, u32)) -> Slot {
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("recna image"),
            size: wgpu::Extent3d { width: size.0, height: size.1, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: self.texture_format,
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        });
        let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
        let bind_group = texture_bind_group(device, &self.layout, &view, &self.sampler, "recna image");
        let quad = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("recna image quad"),
            size: (6 * std::mem::size_of::<Vertex>()) as u64,
            usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Slot { size, texture, bind_group, quad }
    }

    /// Uploads the scene's images and their quads.
    pub fn prepare(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, scene: &Scene) {
        let (w, h) = (scene.size.0 as f32, scene.size.1 as f32);
        let mut k = 0;
        for image in scene.images.iter().filter(|i| i.width > 0 && i.height > 0) {
            let Image { min, max, width, height, rgba } = image;
            assert_eq!(
                rgba.len(),
                (*width as usize) * (*height as usize) * 4,
                "an image's bytes are width x height x 4"
            );
            if self.slots.get(k).is_none_or(|s| s.size != (*width, *height)) {
                let slot = self.slot(device, (*width, *height));
                if k < self.slots.len() {
                    self.slots[k] = slot;
                } else {
                    self.slots.push(slot);
                }
            }
            let slot = &self.slots[k];
            queue.write_texture(
                wgpu::TexelCopyTextureInfo {
                    texture: &slot.texture,
                    mip_level: 0,
                    origin: wgpu::Origin3d::ZERO,
                    aspect: wgpu::TextureAspect::All,
                },
                rgba,
                wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(width * 4), rows_per_image: None },
                wgpu::Extent3d { width: *width, height: *height, depth_or_array_layers: 1 },
            );
            let ndc = |p: [f32; 2]| [2.0 * p[0] / w - 1.0, 1.0 - 2.0 * p[1] / h];
            let (a, b) = (ndc(*min), ndc(*max));
            let v = |pos: [f32; 2], uv: [f32; 2]| Vertex { pos, uv };
            let quad = [
                v([a[0], a[1]], [0.0, 0.0]),
                v([b[0], a[1]], [1.0, 0.0]),
                v([b[0], b[1]], [1.0, 1.0]),
                v([a[0], a[1]], [0.0, 0.0]),
                v([b[0], b[1]], [1.0, 1.0]),
                v([a[0], b[1]], [0.0, 1.0]),
            ];
            queue.write_buffer(&slot.quad, 0, bytemuck::cast_slice(&quad));
            k += 1;
        }
        self.prepared = k;
    }

    /// Draws what [`ImageLayer::prepare`] uploaded.
    pub fn render(&self, pass: &mut wgpu::RenderPass<'_>) {
        for slot in &self.slots[..self.prepared] {
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, &slot.bind_group, &[]);
            pass.set_vertex_buffer(0, slot.quad.slice(..));
            pass.draw(0..6, 0..1);
        }
    }
}

/// The bind group layout of one filterable 2D texture (binding 0) and its
/// sampler (binding 1) for the fragment stage, and a pipeline layout of it
/// alone: the image and text layers'.
pub(crate) fn texture_layouts(device: &wgpu::Device, label: &str) -> (wgpu::BindGroupLayout, wgpu::PipelineLayout) {
    let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some(label),
        entries: &[
            wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Texture {
                    multisampled: false,
                    view_dimension: wgpu::TextureViewDimension::D2,
                    sample_type: wgpu::TextureSampleType::Float { filterable: true },
                },
                count: None,
            },
            wgpu::BindGroupLayoutEntry {
                binding: 1,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                count: None,
            },
        ],
    });
    let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some(label),
        bind_group_layouts: &[Some(&layout)],
        immediate_size: 0,
    });
    (layout, pipeline_layout)
}

/// A sampler of the nearest texel.
pub(crate) fn nearest_sampler(device: &wgpu::Device, label: &str) -> wgpu::Sampler {
    device.create_sampler(&wgpu::SamplerDescriptor {
        label: Some(label),
        mag_filter: wgpu::FilterMode::Nearest,
        min_filter: wgpu::FilterMode::Nearest,
        mipmap_filter: wgpu::MipmapFilterMode::Nearest,
        ..Default::default()
    })
}

/// A bind group of `view` and `sampler` in a [`texture_layouts`] layout.
pub(crate) fn texture_bind_group(
    device: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
    view: &wgpu::TextureView,
    sampler: &wgpu::Sampler,
    label: &str,
) -> wgpu::BindGroup {
    device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some(label),
        layout,
        entries: &[
            wgpu::BindGroupEntry { binding: 0, resource: wgpu::BindingResource::TextureView(view) },
            wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::Sampler(sampler) },
        ],
    })
}
