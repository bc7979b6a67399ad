//! Text with glyphon, from the embedded DejaVu Sans only (no system fonts),
//! so labels look the same on every machine and in screenshots.

use crate::scene::Scene;
use glyphon::{
    Attrs, Buffer, Cache, Color, Family, FontSystem, Metrics, Resolution, Shaping, SwashCache, TextArea, TextAtlas,
    TextBounds, TextRenderer, Viewport,
};

static FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans-subset.ttf");

pub struct TextLayer {
    font_system: FontSystem,
    swash: SwashCache,
    viewport: Viewport,
    atlas: TextAtlas,
    renderer: TextRenderer,
    buffers: Vec<(Buffer, f32, f32, Color)>,
}

impl TextLayer {
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue, format: wgpu::TextureFormat) -> TextLayer {
        let mut db = glyphon::fontdb::Database::new();
        db.load_font_data(FONT.to_vec());
        let font_system = FontSystem::new_with_locale_and_db("en-US".into(), db);
        let cache = Cache::new(device);
        let viewport = Viewport::new(device, &cache);
        let mut atlas = TextAtlas::new(device, queue, &cache, format);
        let renderer = TextRenderer::new(&mut atlas, device, wgpu::MultisampleState::default(), None);
        TextLayer { font_system, swash: SwashCache::new(), viewport, atlas, renderer, buffers: Vec::new() }
    }

    pub fn prepare(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, scene: &Scene) -> anyhow::Result<()> {
        self.viewport.update(queue, Resolution { width: scene.size.0, height: scene.size.1 });
        self.buffers.clear();
        for l in &scene.labels {
            let mut b = Buffer::new(&mut self.font_system, Metrics::new(l.size, l.size * 1.25));
            b.set_size(Some(scene.size.0 as f32), Some(l.size * 1.6));
            b.set_text(&l.text, &Attrs::new().family(Family::SansSerif), Shaping::Basic, None);
            b.shape_until_scroll(&mut self.font_system, false);
            let [r, g, bl, a] = l.colour.0;
            self.buffers.push((b, l.x, l.y, Color::rgba(r, g, bl, a)));
        }
        let (w, h) = (scene.size.0 as i32, scene.size.1 as i32);
        let areas = self.buffers.iter().map(|(b, x, y, c)| TextArea {
            buffer: b,
            left: *x,
            top: *y,
            scale: 1.0,
            bounds: TextBounds { left: 0, top: 0, right: w, bottom: h },
            default_color: *c,
            custom_glyphs: &[],
        });
        self.renderer
            .prepare(device, queue, &mut self.font_system, &mut self.atlas, &self.viewport, areas, &mut self.swash)
            .map_err(|e| anyhow::anyhow!("preparing text: {e}"))
    }

    pub fn render(&self, pass: &mut wgpu::RenderPass<'_>) -> anyhow::Result<()> {
        self.renderer.render(&self.atlas, &self.viewport, pass).map_err(|e| anyhow::anyhow!("drawing text: {e}"))
    }

    pub fn trim(&mut self) {
        self.atlas.trim();
    }
}
