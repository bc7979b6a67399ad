// The arena editor: with "edit arena" ticked, the pointer on the canvas picks
// and drags obstacles, targets and the start pose; the wheel resizes the
// picked shape (or turns the start pose); Delete removes it; the buttons add
// a box, a triangle or a target where you last clicked. Every edit goes
// through the core's arena loader: a valid arena replaces the run's (which
// restarts), an invalid one leaves the run alone and its message is shown.
// The arena stays in the arena file format (Download arena gives it).

const round = (v) => Math.round(v * 10) / 10;
const add = (p, d) => [round(p[0] + d[0]), round(p[1] + d[1])];
const scaleAbout = (p, c, f) => [round(c[0] + (p[0] - c[0]) * f), round(c[1] + (p[1] - c[1]) * f)];

// The points of a shape that move with it, and its centre.
function points(shape) {
  if (shape.box) return [shape.box.min, shape.box.max];
  if (shape.polygon) return shape.polygon;
  if (shape.segment) return shape.segment;
  if (shape.disc) return [shape.disc.center];
  return [];
}

function centre(shape) {
  const ps = points(shape);
  return [ps.reduce((a, p) => a + p[0], 0) / ps.length, ps.reduce((a, p) => a + p[1], 0) / ps.length];
}

function translated(shape, d) {
  if (shape.box) return { box: { min: add(shape.box.min, d), max: add(shape.box.max, d) } };
  if (shape.polygon) return { polygon: shape.polygon.map((p) => add(p, d)) };
  if (shape.segment) return { segment: shape.segment.map((p) => add(p, d)) };
  if (shape.disc) return { disc: { center: add(shape.disc.center, d), radius: shape.disc.radius } };
  return shape;
}

function scaled(shape, f) {
  const c = centre(shape);
  if (shape.box) return { box: { min: scaleAbout(shape.box.min, c, f), max: scaleAbout(shape.box.max, c, f) } };
  if (shape.polygon) return { polygon: shape.polygon.map((p) => scaleAbout(p, c, f)) };
  if (shape.segment) return { segment: shape.segment.map((p) => scaleAbout(p, c, f)) };
  if (shape.disc) return { disc: { center: shape.disc.center, radius: Math.max(0.5, round(shape.disc.radius * f)) } };
  return shape;
}

function inPolygon(p, poly) {
  let inside = false;
  for (let i = 0, j = poly.length - 1; i < poly.length; j = i++) {
    const [a, b] = [poly[i], poly[j]];
    if ((a[1] > p[1]) !== (b[1] > p[1]) && p[0] < ((b[0] - a[0]) * (p[1] - a[1])) / (b[1] - a[1]) + a[0]) inside = !inside;
  }
  return inside;
}

function segmentDistance(p, [a, b]) {
  const [dx, dy] = [b[0] - a[0], b[1] - a[1]];
  const t = Math.max(0, Math.min(1, ((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / (dx * dx + dy * dy || 1)));
  return Math.hypot(p[0] - a[0] - t * dx, p[1] - a[1] - t * dy);
}

function hits(shape, p) {
  if (shape.box) return p[0] >= shape.box.min[0] - 1 && p[0] <= shape.box.max[0] + 1 && p[1] >= shape.box.min[1] - 1 && p[1] <= shape.box.max[1] + 1;
  if (shape.polygon) return inPolygon(p, shape.polygon);
  if (shape.segment) return segmentDistance(p, shape.segment) <= 2;
  if (shape.disc) return Math.hypot(p[0] - shape.disc.center[0], p[1] - shape.disc.center[1]) <= shape.disc.radius + 1;
  return false;
}

// Where a pointer event on `element` (drawn over `canvas`, scaled by CSS)
// falls in the arena, arena units, given the handle's `arena_view()`.
export function pointerToArena(e, element, canvas, { lo, hi, viewport: v }) {
  const r = element.getBoundingClientRect();
  const [px, py] = [((e.clientX - r.left) * canvas.width) / r.width, ((e.clientY - r.top) * canvas.height) / r.height];
  return [lo[0] + ((px - v.x) / v.w) * (hi[0] - lo[0]), hi[1] - ((py - v.y) / v.h) * (hi[1] - lo[1])];
}

export function createEditor({ canvas, overlay, handle, getArena, setArena, status }) {
  let spec = null;
  let selected = null; // {kind: "start" | "targets" | "obstacles", index}
  let drag = null;
  let last = null; // the last point clicked, arena units
  let on = false;
  let pending = false;

  const view = () => JSON.parse(handle().arena_view());
  const toArena = (e) => pointerToArena(e, overlay, canvas, view());
  const toPixels = (p, vw) => {
    const { lo, hi, viewport: v } = vw;
    return [v.x + ((p[0] - lo[0]) / (hi[0] - lo[0])) * v.w, v.y + ((hi[1] - p[1]) / (hi[1] - lo[1])) * v.h];
  };

  function reload() {
    spec = JSON.parse(getArena());
    selected = null;
    draw();
  }

  function say(text, ok) {
    status.textContent = text;
    status.classList.toggle("invalid", !ok);
    window.recnaEditor = { valid: ok, message: text, spec, selected };
  }

  // Loads the edited arena into the run, or shows why the loader refuses it.
  function apply() {
    pending = false;
    if (!spec.name.endsWith(" (edited)")) spec.name += " (edited)";
    const text = JSON.stringify(spec, null, 2) + "\n";
    try {
      handle().load("", text);
      setArena(text);
      say(`✓ valid: ${spec.obstacles.length} obstacles, ${spec.targets.length} targets; the run restarted in the edited arena`, true);
    } catch (e) {
      say(`✗ ${String(e.message || e)} (the run keeps the last valid arena)`, false);
    }
    draw();
  }

  function applySoon() {
    if (pending) return;
    pending = true;
    requestAnimationFrame(apply);
  }

  function shapeOf(sel) {
    if (sel.kind === "start") return { disc: { center: [spec.start.x, spec.start.y], radius: 4 } };
    return spec[sel.kind][sel.index];
  }

  function pick(p) {
    if (Math.hypot(p[0] - spec.start.x, p[1] - spec.start.y) <= 5) return { kind: "start" };
    for (const kind of ["targets", "obstacles"]) {
      for (let i = spec[kind].length - 1; i >= 0; i--) if (hits(spec[kind][i], p)) return { kind, index: i };
    }
    return null;
  }

  function draw() {
    const g = overlay.getContext("2d");
    g.clearRect(0, 0, overlay.width, overlay.height);
    if (!on || !spec) return;
    const vw = view();
    g.lineWidth = 3;
    g.setLineDash([6, 4]);
    if (last) {
      const [x, y] = toPixels(last, vw);
      g.strokeStyle = "#888";
      g.beginPath();
      g.moveTo(x - 6, y); g.lineTo(x + 6, y); g.moveTo(x, y - 6); g.lineTo(x, y + 6);
      g.stroke();
    }
    if (!selected) return;
    const s = shapeOf(selected);
    g.strokeStyle = "#e0218a";
    g.beginPath();
    if (s.box) {
      const [a, b] = [toPixels(s.box.min, vw), toPixels(s.box.max, vw)];
      g.rect(a[0] - 3, b[1] - 3, b[0] - a[0] + 6, a[1] - b[1] + 6);
    } else if (s.polygon || s.segment) {
      (s.polygon || s.segment).forEach((p, i) => { const q = toPixels(p, vw); if (i) g.lineTo(q[0], q[1]); else g.moveTo(q[0], q[1]); });
      if (s.polygon) g.closePath();
    } else if (s.disc) {
      const c = toPixels(s.disc.center, vw);
      const r = (s.disc.radius / (vw.hi[0] - vw.lo[0])) * vw.viewport.w;
      g.arc(c[0], c[1], r + 4, 0, 2 * Math.PI);
    }
    g.stroke();
  }

  overlay.addEventListener("pointerdown", (e) => {
    if (!on) return;
    const p = toArena(e);
    last = [round(p[0]), round(p[1])];
    selected = pick(p);
    drag = selected ? { from: p, orig: JSON.parse(JSON.stringify(selected.kind === "start" ? spec.start : spec[selected.kind][selected.index])) } : null;
    if (drag) overlay.setPointerCapture(e.pointerId);
    say(selected ? `picked ${selected.kind === "start" ? "the start pose" : `${selected.kind.slice(0, -1)} ${selected.index + 1}`} (drag to move, wheel to resize or turn, Delete to remove)` : `clicked (${last[0]}, ${last[1]}): the add buttons put a shape here`, true);
    draw();
  });
  overlay.addEventListener("pointermove", (e) => {
    if (!on || !drag) return;
    const p = toArena(e);
    const d = [p[0] - drag.from[0], p[1] - drag.from[1]];
    if (selected.kind === "start") {
      spec.start = { ...drag.orig, x: round(drag.orig.x + d[0]), y: round(drag.orig.y + d[1]) };
    } else {
      spec[selected.kind][selected.index] = translated(drag.orig, d);
    }
    applySoon();
  });
  const endDrag = () => {
    if (!drag) return;
    drag = null;
    apply();
  };
  overlay.addEventListener("pointerup", endDrag);
  overlay.addEventListener("pointercancel", endDrag);
  overlay.addEventListener("wheel", (e) => {
    if (!on || !selected) return;
    e.preventDefault();
    const up = e.deltaY < 0;
    if (selected.kind === "start") spec.start.heading_deg = ((spec.start.heading_deg + (up ? 15 : -15) + 540) % 360) - 180;
    else spec[selected.kind][selected.index] = scaled(spec[selected.kind][selected.index], up ? 1.1 : 1 / 1.1);
    applySoon();
  }, { passive: false });

  function remove() {
    if (!on || !selected || selected.kind === "start") return false;
    spec[selected.kind].splice(selected.index, 1);
    selected = null;
    apply();
    return true;
  }

  function addShape(kind, shape) {
    const here = last || centre({ polygon: spec.obstacles.flatMap(points) });
    spec[kind].push(translated(shape, here));
    selected = { kind, index: spec[kind].length - 1 };
    apply();
  }

  return {
    setOn(v) {
      on = v;
      overlay.style.pointerEvents = v ? "auto" : "none";
      if (v) reload();
      else draw();
      say(v ? "editing: click a shape to pick it, or a free place to add one there" : "", true);
    },
    // The arena changed from outside (a menu, a file, the generator).
    reload() { if (on) reload(); },
    remove,
    addBox() { addShape("obstacles", { box: { min: [-8, -8], max: [8, 8] } }); },
    addTriangle() { addShape("obstacles", { polygon: [[-8, -7], [8, -7], [0, 8]] }); },
    addTarget() { addShape("targets", { disc: { center: [0, 0], radius: 5 } }); },
  };
}
