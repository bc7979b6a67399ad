//! Text from the embedded DejaVu Sans subset only (no system fonts), so
//! labels look the same on every machine and in screenshots.
//!
//! Glyphs are rasterised on the CPU by `ab_glyph` into one coverage atlas
//! (an `R8Unorm` texture, packed in shelves, uploaded when a glyph is
//! added), each at one of [`SUBPIXEL_BINS`] horizontal offsets. A label is
//! one line laid out left to right with the font's advances (and the pairs
//! of a legacy `kern` table, which the embedded subset does not carry: the
//! labels were never kerned, glyphon's basic shaping did not either); each glyph is a textured quad on whole pixels, tinted by the label's
//! colour. This is all the page's labels need (Latin text, three sizes),
//! and a fraction of the code of a shaping engine.

use crate::images::{nearest_sampler, texture_bind_group, texture_layouts};
use crate::render::shader_colour;
use crate::scene::{Label, Scene};
use ab_glyph::{Font, FontRef, GlyphId, PxScale, ScaleFont};
use bytemuck::{Pod, Zeroable};
use std::collections::HashMap;

static FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans-subset.ttf");

/// Side of the square atlas, in texels: three label sizes of the subset's
/// glyphs take a small part of it.
const ATLAS_SIDE: u32 = 512;

/// Horizontal subpixel positions a glyph is rasterised at.
const SUBPIXEL_BINS: u32 = 4;

/// Line height, as a multiple of the label's size (the em, in pixels).
const LINE_HEIGHT: f32 = 1.25;

#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
struct Vertex {
    pos: [f32; 2],
    uv: [f32; 2],
    colour: [f32; 4],
}

const SHADER: &str = r#"
struct VOut {
    @builtin(position) pos: vec4<f32>,
    @location(0) uv: vec2<f32>,
    @location(1) colour: vec4<f32>,
};

@group(0) @binding(0) var atlas: texture_2d<f32>;
@group(0) @binding(1) var atlas_sampler: sampler;

@vertex
fn vs(@location(0) pos: vec2<f32>, @location(1) uv: vec2<f32>, @location(2) colour: vec4<f32>) -> VOut {
    var o: VOut;
    o.pos = vec4<f32>(pos, 0.0, 1.0);
    o.uv = uv;
    o.colour = colour;
    return o;
}

@fragment
fn fs(i: VOut) -> @location(0) vec4<f32> {
    let coverage = textureSample(atlas, atlas_sampler, i.uv).r;
    return vec4<f32>(i.colour.rgb, i.colour.a * coverage);
}
"#;

/// Where a rasterised glyph lies in the atlas and how it sits on the pen.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Placed {
    /// Top-left texel in the atlas.
    pub atlas: [u32; 2],
    /// Size in pixels (zero for blank glyphs such as the space).
    pub size: [u32; 2],
    /// Offset of the top-left pixel from the pen's whole pixel on the baseline.
    pub offset: [i32; 2],
}

/// The glyph cache: a CPU copy of the atlas, packed in shelves.
pub struct Atlas {
    pixels: Vec<u8>,
    glyphs: HashMap<(GlyphId, u32, u32), Placed>,
    /// Next free column on the current shelf, its top row and its height.
    cursor: [u32; 3],
    dirty: bool,
}

impl Default for Atlas {
    fn default() -> Self {
        Atlas {
            pixels: vec![0; (ATLAS_SIDE * ATLAS_SIDE) as usize],
            glyphs: HashMap::new(),
            cursor: [0, 0, 0],
            dirty: true,
        }
    }
}

/// One glyph quad of a laid-out label, in pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GlyphQuad {
    pub min: [f32; 2],
    pub placed: Placed,
}

/// The embedded font.
pub fn font() -> FontRef<'static> {
    FontRef::try_from_slice(FONT).expect("the embedded subset font parses")
}

/// The `ab_glyph` scale whose em is `size` pixels (`PxScale` is the height
/// from descent to ascent).
fn em_scale(font: &FontRef<'static>, size: f32) -> PxScale {
    let units_per_em = font.units_per_em().unwrap_or(2048.0);
    PxScale::from(size * font.height_unscaled() / units_per_em)
}

impl Atlas {
    /// The glyph `id` at `size` and subpixel `bin`, rasterised on first use.
    /// `None` when the atlas is full (the caller clears it and retries).
    fn place(&mut self, font: &FontRef<'static>, id: GlyphId, size: f32, bin: u32) -> Option<Placed> {
        let key = (id, size.to_bits(), bin);
        if let Some(p) = self.glyphs.get(&key) {
            return Some(*p);
        }
        let x = bin as f32 / SUBPIXEL_BINS as f32;
        let glyph = id.with_scale_and_position(em_scale(font, size), ab_glyph::point(x, 0.0));
        let Some(outline) = font.outline_glyph(glyph) else {
            let blank = Placed { atlas: [0, 0], size: [0, 0], offset: [0, 0] };
            self.glyphs.insert(key, blank);
            return Some(blank);
        };
        let bounds = outline.px_bounds();
        let (w, h) = (bounds.width() as u32, bounds.height() as u32);
        // One texel of gap keeps neighbours out of each other's quads.
        let [mut cx, mut cy, mut row] = self.cursor;
        if cx + w + 1 > ATLAS_SIDE {
            (cx, cy, row) = (0, cy + row + 1, 0);
        }
        if w + 1 > ATLAS_SIDE || cy + h + 1 > ATLAS_SIDE {
            return None;
        }
        outline.draw(|px, py, c| {
            let i = ((cy + py) * ATLAS_SIDE + cx + px) as usize;
            self.pixels[i] = (c.clamp(0.0, 1.0) * 255.0).round() as u8;
        });
        self.cursor = [cx + w + 1, cy, row.max(h)];
        self.dirty = true;
        let placed = Placed { atlas: [cx, cy], size: [w, h], offset: [bounds.min.x as i32, bounds.min.y as i32] };
        self.glyphs.insert(key, placed);
        Some(placed)
    }

    /// Lays out `label` on one line: its glyph quads, left to right.
    fn layout(&mut self, font: &FontRef<'static>, label: &Label) -> Option<Vec<GlyphQuad>> {
        let scaled = font.as_scaled(em_scale(font, label.size));
        // The baseline of a line LINE_HEIGHT ems tall whose top is `y`,
        // with the font's ascent-to-descent centred in it.
        let baseline = (label.y + (label.size * LINE_HEIGHT - scaled.height()) / 2.0 + scaled.ascent()).round();
        let mut pen = label.x;
        let mut previous = None;
        let mut quads = Vec::new();
        for ch in label.text.chars() {
            let id = font.glyph_id(ch);
            if let Some(p) = previous {
                pen += scaled.kern(p, id);
            }
            previous = Some(id);
            let whole = pen.floor();
            let bin = (((pen - whole) * SUBPIXEL_BINS as f32).round() as u32).min(SUBPIXEL_BINS);
            let (whole, bin) = if bin == SUBPIXEL_BINS { (whole + 1.0, 0) } else { (whole, bin) };
            let placed = self.place(font, id, label.size, bin)?;
            if placed.size[0] > 0 && placed.size[1] > 0 {
                let min = [whole + placed.offset[0] as f32, baseline + placed.offset[1] as f32];
                quads.push(GlyphQuad { min, placed });
            }
            pen += scaled.h_advance(id);
        }
        Some(quads)
    }

    /// Forgets every glyph (when the atlas is full).
    fn clear(&mut self) {
        *self = Atlas::default();
    }

    /// The coverage of atlas texel (x, y).
    #[cfg(test)]
    fn coverage(&self, x: u32, y: u32) -> u8 {
        self.pixels[(y * ATLAS_SIDE + x) as usize]
    }
}

/// Lays out `labels` (each glyph quad with its label's index), clearing the atlas once if it fills.
fn layout_labels(atlas: &mut Atlas, font: &FontRef<'static>, labels: &[Label]) -> Vec<(GlyphQuad, usize)> {
    'retry: for attempt in 0..2 {
        let mut out = Vec::new();
        for (k, label) in labels.iter().enumerate() {
            match atlas.layout(font, label) {
                Some(quads) => out.extend(quads.into_iter().map(|q| (q, k))),
                None if attempt == 0 => {
                    atlas.clear();
                    continue 'retry;
                }
                // Even an empty atlas cannot hold this frame's glyphs: draw
                // what fitted.
                None => {}
            }
        }
        return out;
    }
    Vec::new()
}

/// Draws a scene's labels; see the module docs.
pub struct TextLayer {
    font: FontRef<'static>,
    atlas: Atlas,
    texture: wgpu::Texture,
    bind_group: wgpu::BindGroup,
    pipeline: wgpu::RenderPipeline,
    vertices: Option<wgpu::Buffer>,
    count: u32,
    srgb: bool,
}

impl TextLayer {
    pub fn new(device: &wgpu::Device, _queue: &wgpu::Queue, format: wgpu::TextureFormat) -> TextLayer {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("recna text"),
            source: wgpu::ShaderSource::Wgsl(SHADER.into()),
        });
        let (layout, pipeline_layout) = texture_layouts(device, "recna text");
        let attributes = wgpu::vertex_attr_array![0 => Float32x2, 1 => Float32x2, 2 => Float32x4];
        let stride = std::mem::size_of::<Vertex>();
        let pipeline =
            crate::render::pipeline(device, &module, &pipeline_layout, stride, &attributes, format, "recna text");
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("recna glyph atlas"),
            size: wgpu::Extent3d { width: ATLAS_SIDE, height: ATLAS_SIDE, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::R8Unorm,
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        });
        let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
        // Quads lie on whole pixels over texels one to one: nearest texels
        // give each pixel its coverage exactly.
        let sampler = nearest_sampler(device, "recna glyph atlas");
        let bind_group = texture_bind_group(device, &layout, &view, &sampler, "recna text");
        TextLayer {
            font: font(),
            atlas: Atlas::default(),
            texture,
            bind_group,
            pipeline,
            vertices: None,
            count: 0,
            srgb: format.is_srgb(),
        }
    }

    /// Lays out the scene's labels, uploads new glyphs and the quads.
    pub fn prepare(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, scene: &Scene) -> anyhow::Result<()> {
        let quads = layout_labels(&mut self.atlas, &self.font, &scene.labels);
        if self.atlas.dirty {
            queue.write_texture(
                wgpu::TexelCopyTextureInfo {
                    texture: &self.texture,
                    mip_level: 0,
                    origin: wgpu::Origin3d::ZERO,
                    aspect: wgpu::TextureAspect::All,
                },
                &self.atlas.pixels,
                wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(ATLAS_SIDE), rows_per_image: None },
                wgpu::Extent3d { width: ATLAS_SIDE, height: ATLAS_SIDE, depth_or_array_layers: 1 },
            );
            self.atlas.dirty = false;
        }
        let (w, h) = (scene.size.0 as f32, scene.size.1 as f32);
        let ndc = |p: [f32; 2]| [2.0 * p[0] / w - 1.0, 1.0 - 2.0 * p[1] / h];
        let texel = 1.0 / ATLAS_SIDE as f32;
        let mut verts = Vec::with_capacity(quads.len() * 6);
        for (q, k) in &quads {
            let colour = shader_colour(scene.labels[*k].colour, self.srgb);
            let [gw, gh] = q.placed.size.map(|s| s as f32);
            let [ax, ay] = q.placed.atlas.map(|a| a as f32);
            let (a, b) = (ndc(q.min), ndc([q.min[0] + gw, q.min[1] + gh]));
            let (ua, ub) = ([ax * texel, ay * texel], [(ax + gw) * texel, (ay + gh) * texel]);
            let v = |pos: [f32; 2], uv: [f32; 2]| Vertex { pos, uv, colour };
            verts.extend([
                v([a[0], a[1]], [ua[0], ua[1]]),
                v([b[0], a[1]], [ub[0], ua[1]]),
                v([b[0], b[1]], [ub[0], ub[1]]),
                v([a[0], a[1]], [ua[0], ua[1]]),
                v([b[0], b[1]], [ub[0], ub[1]]),
                v([a[0], b[1]], [ua[0], ub[1]]),
            ]);
        }
        let bytes: &[u8] = bytemuck::cast_slice(&verts);
        if self.vertices.as_ref().is_none_or(|b| b.size() < bytes.len() as u64) {
            self.vertices = Some(device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("recna text quads"),
                size: (bytes.len() as u64).next_power_of_two().max(4096),
                usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }));
        }
        if let Some(buffer) = &self.vertices {
            if !bytes.is_empty() {
                queue.write_buffer(buffer, 0, bytes);
            }
        }
        self.count = verts.len() as u32;
        Ok(())
    }

    pub fn render(&self, pass: &mut wgpu::RenderPass<'_>) -> anyhow::Result<()> {
        if let (Some(buffer), true) = (&self.vertices, self.count > 0) {
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, &self.bind_group, &[]);
            pass.set_vertex_buffer(0, buffer.slice(..u64::from(self.count) * std::mem::size_of::<Vertex>() as u64));
            pass.draw(0..self.count, 0..1);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Rgba;

    fn label(text: &str, size: f32) -> Label {
        Label { text: text.into(), x: 10.25, y: 5.0, size, colour: Rgba([0, 0, 0, 255]) }
    }

    /// A label's glyphs advance left to right inside its line, are inked
    /// where the font has ink, and repeat from the cache.
    #[test]
    fn a_label_is_laid_out_on_one_line_and_cached() {
        let font = font();
        let mut atlas = Atlas::default();
        let l = label("RECNA: 600 units, seed 1", 14.0);
        let quads = atlas.layout(&font, &l).expect("fits");
        // 20 inked glyphs: the spaces are blank.
        assert_eq!(quads.len(), l.text.chars().filter(|c| !c.is_whitespace()).count());
        for pair in quads.windows(2) {
            assert!(pair[1].min[0] > pair[0].min[0], "left to right: {pair:?}");
        }
        let line = 14.0 * LINE_HEIGHT;
        for q in &quads {
            assert!(q.min[1] >= l.y - 1.0 && q.min[1] + q.placed.size[1] as f32 <= l.y + line + 1.0, "{q:?}");
            let [x, y] = q.placed.atlas;
            let [w, h] = q.placed.size;
            let ink: u32 = (y..y + h)
                .flat_map(|yy| (x..x + w).map(move |xx| (xx, yy)))
                .map(|(xx, yy)| u32::from(atlas.coverage(xx, yy)))
                .sum();
            assert!(ink > 0, "a glyph's quad has ink");
        }
        let glyphs = atlas.glyphs.len();
        assert_eq!(atlas.layout(&font, &l), Some(quads), "the same label, the same quads");
        assert_eq!(atlas.glyphs.len(), glyphs, "from the cache");
        // Wider text at a larger size.
        let small = atlas.layout(&font, &label("state", 11.0)).unwrap();
        let large = atlas.layout(&font, &label("state", 14.0)).unwrap();
        let right = |q: &[GlyphQuad]| q.last().map(|g| g.min[0] + g.placed.size[0] as f32).unwrap();
        assert!(right(&large) > right(&small));
    }

    /// A character the subset lacks draws as the missing-glyph box, not as
    /// nothing.
    #[test]
    fn a_missing_character_draws_a_box() {
        let font = font();
        assert_eq!(font.glyph_id('中'), GlyphId(0), "not in the subset");
        let mut atlas = Atlas::default();
        let quads = atlas.layout(&font, &label("中", 14.0)).expect("fits");
        assert_eq!(quads.len(), 1, "the .notdef outline is inked");
        assert!(quads[0].placed.size[0] >= 4 && quads[0].placed.size[1] >= 8, "{:?}", quads[0]);
    }

    /// When the atlas fills, it is cleared and the frame laid out again.
    #[test]
    fn a_full_atlas_starts_over() {
        let font = font();
        let mut atlas = Atlas::default();
        let text: String = (b'!'..=b'~').map(char::from).collect();
        let sizes: Vec<f32> = (0..40).map(|k| 11.0 + k as f32).collect();
        let mut filled = false;
        for &s in &sizes {
            if atlas.layout(&font, &label(&text, s)).is_none() {
                filled = true;
                break;
            }
        }
        assert!(filled, "40 sizes of 94 glyphs overflow a {ATLAS_SIDE}² atlas");
        let quads = layout_labels(&mut atlas, &font, &[label("after", 12.0)]);
        assert_eq!(quads.len(), 5, "laid out in the cleared atlas");
        assert_eq!(atlas.glyphs.len(), 5);
    }
}
