//! The renderer: turns a [`Scene`] into triangles and text and draws it into
//! any `wgpu::TextureView` (a window's surface, a canvas, an offscreen
//! texture). It never sees a surface.

use crate::images::ImageLayer;
use crate::scene::{Primitive, Rgba, Scene, BACKGROUND};
use crate::text::TextLayer;
use bytemuck::{Pod, Zeroable};

#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
struct Vertex {
    pos: [f32; 2],
    colour: [f32; 4],
}

const SHADER: &str = r#"
struct VOut {
    @builtin(position) pos: vec4<f32>,
    @location(0) colour: vec4<f32>,
};

@vertex
fn vs(@location(0) pos: vec2<f32>, @location(1) colour: vec4<f32>) -> VOut {
    var o: VOut;
    o.pos = vec4<f32>(pos, 0.0, 1.0);
    o.colour = colour;
    return o;
}

@fragment
fn fs(i: VOut) -> @location(0) vec4<f32> {
    return i.colour;
}
"#;

/// Segments per full circle when a disc is tessellated.
const DISC_SEGMENTS: usize = 28;

fn srgb_to_linear(c: u8) -> f32 {
    let c = f32::from(c) / 255.0;
    if c <= 0.040_45 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// The colour as the shader must output it for a target of this format:
/// sRGB targets encode on write, so they get linear values; plain targets
/// get the sRGB values as they are.
pub fn shader_colour(c: Rgba, srgb_target: bool) -> [f32; 4] {
    let [r, g, b, a] = c.0;
    let a = f32::from(a) / 255.0;
    if srgb_target {
        [srgb_to_linear(r), srgb_to_linear(g), srgb_to_linear(b), a]
    } else {
        [f32::from(r) / 255.0, f32::from(g) / 255.0, f32::from(b) / 255.0, a]
    }
}

/// Triangles in pixels for the scene (arena layer mapped into its viewport).
pub fn tessellate(scene: &Scene, srgb_target: bool) -> Vec<([f32; 2], [f32; 4])> {
    let mut tris = Vec::new();
    let (lo, hi) = scene.arena_bounds;
    let px_per_unit = scene.arena_viewport.w / (hi[0] - lo[0]);
    for p in &scene.arena {
        push_primitive(&mut tris, p, &|q| scene.to_pixels(q), px_per_unit, srgb_target);
    }
    for p in &scene.overlay {
        push_primitive(&mut tris, p, &|q| q, 1.0, srgb_target);
    }
    tris
}

fn push_primitive(
    out: &mut Vec<([f32; 2], [f32; 4])>,
    p: &Primitive,
    map: &dyn Fn([f32; 2]) -> [f32; 2],
    scale: f32,
    srgb: bool,
) {
    let mut tri = |a: [f32; 2], b: [f32; 2], c: [f32; 2], col: [f32; 4]| {
        out.push((a, col));
        out.push((b, col));
        out.push((c, col));
    };
    match p {
        Primitive::Disc { center, radius, colour } => {
            let c = map(*center);
            let r = radius * scale;
            let col = shader_colour(*colour, srgb);
            for k in 0..DISC_SEGMENTS {
                let a0 = k as f32 / DISC_SEGMENTS as f32 * std::f32::consts::TAU;
                let a1 = (k + 1) as f32 / DISC_SEGMENTS as f32 * std::f32::consts::TAU;
                tri(c, [c[0] + r * a0.cos(), c[1] + r * a0.sin()], [c[0] + r * a1.cos(), c[1] + r * a1.sin()], col);
            }
        }
        Primitive::Segment { a, b, width, colour } => {
            quad(&mut tri, map(*a), map(*b), width * scale, shader_colour(*colour, srgb));
        }
        Primitive::Polyline { points, width, colour } => {
            let col = shader_colour(*colour, srgb);
            for w in points.windows(2) {
                quad(&mut tri, map(w[0]), map(w[1]), width * scale, col);
            }
        }
        Primitive::Rect { min, max, colour } => {
            let (a, b) = (map(*min), map(*max));
            let col = shader_colour(*colour, srgb);
            tri([a[0], a[1]], [b[0], a[1]], [b[0], b[1]], col);
            tri([a[0], a[1]], [b[0], b[1]], [a[0], b[1]], col);
        }
        Primitive::Polygon { points, colour } => {
            let col = shader_colour(*colour, srgb);
            let pts: Vec<[f32; 2]> = points.iter().map(|q| map(*q)).collect();
            for k in 1..pts.len().saturating_sub(1) {
                tri(pts[0], pts[k], pts[k + 1], col);
            }
        }
    }
}

/// A segment as a quad of at least one pixel's width.
fn quad(
    tri: &mut impl FnMut([f32; 2], [f32; 2], [f32; 2], [f32; 4]),
    a: [f32; 2],
    b: [f32; 2],
    width: f32,
    col: [f32; 4],
) {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len = (dx * dx + dy * dy).sqrt();
    if len == 0.0 {
        return;
    }
    let h = width.max(1.0) / 2.0;
    let (nx, ny) = (-dy / len * h, dx / len * h);
    let p = [[a[0] + nx, a[1] + ny], [b[0] + nx, b[1] + ny], [b[0] - nx, b[1] - ny], [a[0] - nx, a[1] - ny]];
    tri(p[0], p[1], p[2], col);
    tri(p[0], p[2], p[3], col);
}

/// A triangle-list pipeline with alpha blending into `format`, from the
/// shader `module`'s `vs` and `fs` over one vertex buffer of `stride` bytes.
pub(crate) fn pipeline(
    device: &wgpu::Device,
    module: &wgpu::ShaderModule,
    layout: &wgpu::PipelineLayout,
    stride: usize,
    attributes: &[wgpu::VertexAttribute],
    format: wgpu::TextureFormat,
    label: &str,
) -> wgpu::RenderPipeline {
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(label),
        layout: Some(layout),
        vertex: wgpu::VertexState {
            module,
            entry_point: Some("vs"),
            compilation_options: Default::default(),
            buffers: &[Some(wgpu::VertexBufferLayout {
                array_stride: stride as u64,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes,
            })],
        },
        primitive: wgpu::PrimitiveState::default(),
        depth_stencil: None,
        multisample: wgpu::MultisampleState::default(),
        fragment: Some(wgpu::FragmentState {
            module,
            entry_point: Some("fs"),
            compilation_options: Default::default(),
            targets: &[Some(wgpu::ColorTargetState {
                format,
                blend: Some(wgpu::BlendState::ALPHA_BLENDING),
                write_mask: wgpu::ColorWrites::ALL,
            })],
        }),
        multiview_mask: None,
        cache: None,
    })
}

/// Draws scenes with one pipeline for shapes, an image layer and a text
/// layer, in that order.
pub struct Renderer {
    pipeline: wgpu::RenderPipeline,
    vertices: wgpu::Buffer,
    capacity: u64,
    srgb: bool,
    images: ImageLayer,
    text: TextLayer,
}

impl Renderer {
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue, format: wgpu::TextureFormat) -> Renderer {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("recna shapes"),
            source: wgpu::ShaderSource::Wgsl(SHADER.into()),
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("recna shapes"),
            bind_group_layouts: &[],
            immediate_size: 0,
        });
        let attributes = wgpu::vertex_attr_array![0 => Float32x2, 1 => Float32x4];
        let pipeline =
            pipeline(device, &module, &layout, std::mem::size_of::<Vertex>(), &attributes, format, "recna shapes");
        let capacity = 1 << 20;
        let vertices = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("recna vertices"),
            size: capacity,
            usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Renderer {
            pipeline,
            vertices,
            capacity,
            srgb: format.is_srgb(),
            images: ImageLayer::new(device, format),
            text: TextLayer::new(device, queue, format),
        }
    }

    /// Draws `scene` into `view` (cleared first) and submits the work.
    pub fn render(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        view: &wgpu::TextureView,
        scene: &Scene,
    ) -> anyhow::Result<()> {
        let (w, h) = (scene.size.0 as f32, scene.size.1 as f32);
        let verts: Vec<Vertex> = tessellate(scene, self.srgb)
            .into_iter()
            .map(|(p, colour)| Vertex { pos: [2.0 * p[0] / w - 1.0, 1.0 - 2.0 * p[1] / h], colour })
            .collect();
        let bytes: &[u8] = bytemuck::cast_slice(&verts);
        if bytes.len() as u64 > self.capacity {
            self.capacity = (bytes.len() as u64).next_power_of_two();
            self.vertices = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("recna vertices"),
                size: self.capacity,
                usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
        }
        if !bytes.is_empty() {
            queue.write_buffer(&self.vertices, 0, bytes);
        }
        self.images.prepare(device, queue, scene);
        self.text.prepare(device, queue, scene)?;
        let bg = shader_colour(BACKGROUND, self.srgb);
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("recna frame") });
        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("recna frame"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color {
                            r: f64::from(bg[0]),
                            g: f64::from(bg[1]),
                            b: f64::from(bg[2]),
                            a: 1.0,
                        }),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: None,
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            if !verts.is_empty() {
                pass.set_pipeline(&self.pipeline);
                pass.set_vertex_buffer(0, self.vertices.slice(..bytes.len() as u64));
                pass.draw(0..verts.len() as u32, 0..1);
            }
            self.images.render(&mut pass);
            self.text.render(&mut pass)?;
        }
        queue.submit(Some(encoder.finish()));
        Ok(())
    }
}
