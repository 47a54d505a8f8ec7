// The virtual-borders page: map with pan/zoom, borders by kind and side, drawing, live teaching.
// Plain JavaScript, no build step. Map coordinates: the SVG's user units are image pixels
// (top row = highest map row, as map_server images are); the #world group carries the affine
// map frame (metres) -> image pixels built from the map's origin (x, y, yaw) and resolution,
// so every border, the robot and the cursor are in metres in the map frame.
"use strict";

const TOKEN = new URLSearchParams(location.search).get("token") || "";
const SVGNS = "http://www.w3.org/2000/svg";
const $ = (id) => document.getElementById(id);
const svg = $("map"), world = $("world");
const layers = {
  borders: $("layer-borders"), live: $("layer-live"), draw: $("layer-draw"),
  regions: $("layer-regions"), labels: $("layer-labels"),   // these two in image pixels, not metres
};

const vb = {              // state, also read by the browser tests and the benchmark
  meta: null, borders: [], version: -1, hovered: null, selected: null,
  drawing: null,          // {kind, points: [[x, y]...], seedPending: bool, preview} while drawing
  regions: {},            // a split's kept-off region image by border (its drawing has no fill)
  defaults: null,         // the CLI's wall width and extension (from the server)
  view: null,             // SVG viewBox [x, y, w, h] in image pixels
  ready: false, detail: false, liveCount: 0, live: null, connected: false,
};
window.vb = vb;

function q(path) { return path + (path.includes("?") ? "&" : "?") + "token=" + encodeURIComponent(TOKEN); }

async function api(method, path, body) {
  const opts = { method, headers: { "X-VB-Token": TOKEN } };
  if (body !== undefined) { opts.body = JSON.stringify(body); opts.headers["Content-Type"] = "application/json"; }
  let res;
  try { res = await fetch(path, opts); } catch (e) { status("server not reachable: " + e.message, true); return null; }
  let data = null;
  try { data = await res.json(); } catch (e) { data = { error: res.status + " " + res.statusText }; }
  if (!res.ok || data.error) { vb.pending = null; status(data.error || res.statusText, true); return null; }
  if (data.message) status(data.message, false);
  if (data.type === "borders") setBorders(data);
  return data;
}

function status(text, isError) {
  const s = $("status");
  s.textContent = text ? (isError ? "error: " + text : text) : "";
  s.className = isError ? "error" : "ok";
}

// ------------------------------------------------------------------ geometry

function mapToPixelMatrix(m) {
  // px = (c*dx + s*dy)/res ; py = H - (-s*dx + c*dy)/res   with d = p - origin
  const [ox, oy, th] = m.origin, r = m.resolution, c = Math.cos(th), s = Math.sin(th), H = m.height;
  return [c / r, s / r, s / r, -c / r, -(c * ox + s * oy) / r, H + (-s * ox + c * oy) / r];
}

function worldToImage(p) {
  const [a, b, c, d, e, f] = mapToPixelMatrix(vb.meta);
  return [a * p[0] + c * p[1] + e, b * p[0] + d * p[1] + f];
}

function clientToWorld(cx, cy) {
  const pt = svg.createSVGPoint(); pt.x = cx; pt.y = cy;
  const p = pt.matrixTransform(world.getScreenCTM().inverse());
  return [p.x, p.y];
}

function worldToClient(x, y) {
  const pt = svg.createSVGPoint(); pt.x = x; pt.y = y;
  const p = pt.matrixTransform(world.getScreenCTM());
  return [p.x, p.y];
}
vb.worldToClient = worldToClient;
vb.clientToWorld = clientToWorld;

function metresPerScreenPixel() {
  const m = world.getScreenCTM();
  return 1 / Math.hypot(m.a, m.b);
}

function pathD(points, closed) {
  if (!points.length) return "";
  return "M" + points.map((p) => p[0] + " " + p[1]).join("L") + (closed ? "Z" : "");
}

function el(tag, attrs, parent) {
  const e = document.createElementNS(SVGNS, tag);
  for (const k in attrs) e.setAttribute(k, attrs[k]);
  if (parent) parent.appendChild(e);
  return e;
}

// ------------------------------------------------------------------ view: pan and zoom

function setView(v) {
  vb.view = v;
  svg.setAttribute("viewBox", v.join(" "));
  rescale();
}

function fitView() {
  const m = vb.meta;
  setView([0, 0, m.width, m.height]);
}

function rescale() {
  // Dots keep their size on screen at every zoom.
  const k = metresPerScreenPixel();
  for (const c of svg.querySelectorAll("circle[data-px]")) c.setAttribute("r", k * Number(c.dataset.px));
  // Labels live in image pixels: k / resolution image pixels per screen pixel.
  const kp = vb.meta ? k / vb.meta.resolution : 1;
  for (const t of svg.querySelectorAll("text[data-px]")) t.setAttribute("font-size", kp * Number(t.dataset.px));
  for (const p of svg.querySelectorAll("path[data-robot]")) drawRobotShape(p, k);
}

svg.addEventListener("wheel", (ev) => {
  if (!vb.view) return;
  ev.preventDefault();
  const f = Math.exp(ev.deltaY * 0.0015);
  const r = svg.getBoundingClientRect();
  const [x, y, w, h] = vb.view;
  // Keep the point under the cursor fixed (viewBox is letterboxed: use the CTM to map).
  const pt = svg.createSVGPoint(); pt.x = ev.clientX; pt.y = ev.clientY;
  const u = pt.matrixTransform(svg.getScreenCTM().inverse());
  const nw = Math.min(Math.max(w * f, 4), vb.meta.width * 20 + 100), nh = h * (nw / w);
  setView([u.x - (u.x - x) * (nw / w), u.y - (u.y - y) * (nh / h), nw, nh]);
  void r;
}, { passive: false });

let drag = null;
svg.addEventListener("mousedown", (ev) => {
  if (ev.button !== 0 || !vb.view) return;
  drag = { x: ev.clientX, y: ev.clientY, view: vb.view.slice(), moved: false };
});
window.addEventListener("mousemove", (ev) => {
  if (drag) {
    const dx = ev.clientX - drag.x, dy = ev.clientY - drag.y;
    if (Math.hypot(dx, dy) > 4) drag.moved = true;
    if (drag.moved) {
      const m = svg.getScreenCTM();
      const [x, y, w, h] = drag.view;
      setView([x - dx / m.a, y - dy / m.d, w, h]);
    }
  }
  if (!vb.meta) return;
  const r = svg.getBoundingClientRect();
  if (ev.clientX >= r.left && ev.clientX <= r.right && ev.clientY >= r.top && ev.clientY <= r.bottom) {
    const [x, y] = clientToWorld(ev.clientX, ev.clientY);
    vb.cursor = [x, y];
    $("cursor").textContent = `x ${x.toFixed(3)} m, y ${y.toFixed(3)} m`;
    if (vb.drawing) renderDrawing();
  }
});
window.addEventListener("mouseup", (ev) => {
  const d = drag; drag = null;
  if (!d || d.moved || ev.button !== 0 || ev.target.closest("svg") !== svg) return;
  onMapClick(ev);
});

// ------------------------------------------------------------------ borders

function setBorders(msg) {
  if (msg.version < vb.version) return; // an older message overtaken by an edit's answer
  vb.version = msg.version;
  vb.borders = msg.borders;
  if (vb.pending != null) { vb.roundTrip = performance.now() - vb.pending; vb.pending = null; }
  if (vb.selected && !vb.borders.some((b) => b.id === vb.selected)) vb.selected = null;
  renderBorders();
  renderTable();
  $("dl-speed").hidden = !vb.borders.some((b) => b.kind === "zone" && b.enabled);
}

function ringCentre(ring) {
  let x = 0, y = 0;
  for (const p of ring) { x += p[0]; y += p[1]; }
  return [x / ring.length, y / ring.length];
}

function renderBorders() {
  const g = layers.borders;
  g.textContent = "";
  layers.labels.textContent = "";
  const m = vb.meta;
  if (!m) return;
  const r = m.resolution;
  const ext = [[0, 0], [m.width * r, 0], [m.width * r, m.height * r], [0, m.height * r]].map(([u, v]) => {
    const [ox, oy, th] = m.origin, c = Math.cos(th), s = Math.sin(th);
    return [ox + c * u - s * v, oy + s * u + c * v];
  });
  for (const b of vb.borders) {
    const d = b.drawing;
    const cls = ["b", "keepoff-" + d.keep_off, "kind-" + b.kind];
    if (!b.enabled) cls.push("disabled");
    if (b.id === vb.hovered) cls.push("hover");
    if (b.id === vb.selected) cls.push("selected");
    const bg = el("g", { class: cls.join(" "), "data-id": b.id }, g);
    for (const ring of d.fills) {
      const fill = d.keep_off === "outside" ? "fill-working" : d.keep_off === "none" ? "fill-zone" : "fill-keepoff";
      el("path", { d: pathD(ring, true), class: fill }, bg);
      if (d.keep_off === "outside") el("path", { d: pathD(ext, true) + pathD(ring, true), class: "fill-outside" }, bg);
    }
    for (const o of d.outlines) {
      // A wall's band: a round-capped stroke of its width is exactly "within width/2 of the line".
      if (d.width > 0) el("path", { d: pathD(o.points, o.closed), class: "band", "stroke-width": d.width }, bg);
      el("path", { d: pathD(o.points, o.closed), class: "line" }, bg);
    }
    if (d.seed) el("circle", { cx: d.seed[0], cy: d.seed[1], "data-px": 4, class: "seed" }, bg);
    if (b.speed_limit && d.fills.length) {
      const [px, py] = worldToImage(ringCentre(d.fills[0]));
      const t = el("text", { x: px, y: py, "data-px": 13, class: "zone-label" + (b.enabled ? "" : " disabled"),
        "text-anchor": "middle", "dominant-baseline": "middle", "data-id": b.id }, layers.labels);
      t.textContent = b.speed_limit;
    }
    bg.addEventListener("mouseenter", () => setHover(b.id));
    bg.addEventListener("mouseleave", () => setHover(null));
  }
  renderRegions();
  rescale();
}

function regionImage(g, reg, cls, id) {
  const im = el("image", { x: reg.x, y: reg.y, width: reg.w, height: reg.h, href: reg.href,
    preserveAspectRatio: "none", class: cls }, g);
  if (id) im.dataset.id = id;
  return im;
}

function renderRegions() {
  // Saved splits: their region comes from the server (it depends on the map), once per split.
  const g = layers.regions;
  g.textContent = "";
  for (const b of vb.borders) {
    if (b.kind !== "split") continue;
    const key = b.id + "@" + b.created + "@" + JSON.stringify(b.drawing.outlines);
    const got = vb.regions[key];
    if (got === undefined) {
      vb.regions[key] = null; // asked
      fetch(q(`/api/borders/${encodeURIComponent(b.id)}/region`)).then((res) => res.json()).then((data) => {
        vb.regions[key] = data.region || false;
        renderRegions(); rescale();
      }).catch(() => { vb.regions[key] = false; });
      continue;
    }
    if (got) regionImage(g, got, "region" + (b.enabled ? "" : " disabled"), b.id);
  }
  const pv = vb.drawing && vb.drawing.preview;
  if (pv && pv.data.region) regionImage(g, pv.data.region, "region preview");
}

function setHover(id) {
  vb.hovered = id;
  for (const e of document.querySelectorAll("[data-id]")) e.classList.toggle("hover", e.dataset.id === id);
}

function select(id) {
  vb.selected = id;
  for (const e of document.querySelectorAll("[data-id]")) e.classList.toggle("selected", e.dataset.id === id);
}

function renderTable() {
  const tb = document.querySelector("#borders tbody");
  tb.textContent = "";
  $("empty").hidden = vb.borders.length > 0;
  for (const b of vb.borders) {
    const tr = document.createElement("tr");
    tr.dataset.id = b.id;
    if (!b.enabled) tr.classList.add("disabled");
    if (b.id === vb.hovered) tr.classList.add("hover");
    if (b.id === vb.selected) tr.classList.add("selected");
    const side = b.drawing.keep_off === "none" ? "limits speed" : b.side;
    const cells = [b.id, b.kind, side, b.area_m2 == null ? "" : Number(b.area_m2).toFixed(2), b.source,
      (b.created_utc || "").replace("T", " ").slice(5, 16)];  // month-day hour:minute; the year in the title
    cells.forEach((text, i) => {
      const td = document.createElement("td");
      td.textContent = text;
      if (i === 2) td.className = "side-" + b.drawing.keep_off;
      if (i === 5) td.title = (b.created_utc || "") + " (UTC)";
      tr.appendChild(td);
    });
    tr.appendChild(detailCell(b));
    const lab = document.createElement("td");
    const input = document.createElement("input");
    input.type = "text"; input.value = b.label || ""; input.className = "label"; input.placeholder = "label";
    input.addEventListener("keydown", (ev) => { if (ev.key === "Enter") input.blur(); if (ev.key === "Escape") { input.value = b.label || ""; input.blur(); } });
    input.addEventListener("change", () => api("POST", `/api/borders/${encodeURIComponent(b.id)}/label`, { label: input.value }));
    lab.appendChild(input); tr.appendChild(lab);
    const on = document.createElement("td");
    const box = document.createElement("input");
    box.type = "checkbox"; box.checked = b.enabled; box.className = "enabled"; box.title = "enabled";
    box.addEventListener("change", () => api("POST", `/api/borders/${encodeURIComponent(b.id)}/enabled`, { enabled: box.checked }));
    on.appendChild(box); tr.appendChild(on);
    const rm = document.createElement("td");
    const btn = document.createElement("button");
    btn.textContent = "✕"; btn.className = "remove"; btn.title = "remove this border";
    btn.addEventListener("click", () => api("DELETE", `/api/borders/${encodeURIComponent(b.id)}`));
    rm.appendChild(btn); tr.appendChild(rm);
    tr.addEventListener("mouseenter", () => setHover(b.id));
    tr.addEventListener("mouseleave", () => setHover(null));
    tr.addEventListener("click", (ev) => { if (ev.target.tagName !== "INPUT" && ev.target.tagName !== "BUTTON") select(b.id); });
    tb.appendChild(tr);
  }
}

function detailCell(b) {
  // A wall's width and a zone's limit are edited in place (through the same edit path as the rest).
  const td = document.createElement("td");
  td.className = "detail";
  const field = (cls, value, key, parse, title) => {
    const input = document.createElement("input");
    input.type = "text"; input.className = cls; input.value = value; input.title = title;
    input.addEventListener("keydown", (ev) => { if (ev.key === "Enter") input.blur(); if (ev.key === "Escape") { input.value = value; input.blur(); } });
    input.addEventListener("change", async () => {
      const ok = await api("POST", `/api/borders/${encodeURIComponent(b.id)}/${key}`, { [key]: parse(input.value) });
      if (!ok) input.value = value;
    });
    td.appendChild(input);
    return input;
  };
  // The whole description on hover; in the cell its first part, so the list stays one line a border.
  td.title = b.detail || "";
  if (b.kind === "wall") {
    field("width", String(b.drawing.width), "width", numberOr, "wall width (m); Enter saves");
    td.appendChild(document.createTextNode(" m wide"));
  } else if (b.kind === "zone") {
    field("limit", b.speed_limit, "speed_limit", (v) => v.trim(), "speed limit: 30% or 0.3m/s; Enter saves");
  } else {
    td.textContent = (b.detail || "").split(/, (?![^(]*\))/)[0];  // not at the comma of "(x, y)"
  }
  return td;
}

// ------------------------------------------------------------------ drawing

function side() { return document.querySelector("input[name=side]:checked").value; }
function kind() { return document.querySelector("input[name=kind]:checked").value; }
const OPEN_KINDS = ["wall", "split"];

function numberOr(text) {
  // A number when it is one; else the text itself, so the server names what was wrong.
  const t = String(text).trim();
  if (t === "") return null;
  const n = Number(t);
  return Number.isFinite(n) ? n : t;
}

function showOptions() {
  const k = kind();
  for (const e of document.querySelectorAll("#tools .opt")) e.hidden = e.dataset.kind !== k;
}
for (const r of document.querySelectorAll("input[name=kind]")) {
  r.addEventListener("change", () => { if (vb.drawing) stopDrawing(); showOptions(); });
}

function startDrawing() {
  vb.drawing = { kind: kind(), points: [], seedPending: false, preview: null };
  svg.classList.add("drawing");
  $("btn-draw").classList.add("active");
  hint(OPEN_KINDS.includes(vb.drawing.kind)
    ? "click the points of the line; double-click or press Enter to finish; Esc cancels"
    : "click the vertices; click the first one, double-click or press Enter to finish; Esc cancels");
  renderDrawing();
}

function stopDrawing() {
  vb.drawing = null;
  svg.classList.remove("drawing");
  $("btn-draw").classList.remove("active");
  $("confirm").hidden = true;
  hint("");
  layers.draw.textContent = "";
  renderRegions();
}

function hint(text) { const h = $("hint"); h.textContent = text; h.classList.toggle("on", !!text); }

function onMapClick(ev) {
  const d = vb.drawing;
  if (!d) {
    const g = ev.target.closest("[data-id]");
    select(g ? g.dataset.id : null);
    return;
  }
  const p = clientToWorld(ev.clientX, ev.clientY);
  if (d.seedPending) { seedClicked(p); return; }
  const k = metresPerScreenPixel();
  const open = OPEN_KINDS.includes(d.kind);
  if (!open && d.points.length >= 3 && Math.hypot(p[0] - d.points[0][0], p[1] - d.points[0][1]) < 8 * k) { closeShape(); return; }
  const last = d.points[d.points.length - 1];
  if (last && Math.hypot(p[0] - last[0], p[1] - last[1]) < 2 * k) return; // the second click of a double-click
  d.points.push(p);
  renderDrawing();
}

function closeShape() {
  const d = vb.drawing;
  if (!d) return;
  const need = OPEN_KINDS.includes(d.kind) ? 2 : 3;
  if (d.points.length < need) { status(`a ${d.kind} needs at least ${need} points`, true); return; }
  if ((d.kind === "polygon" && side() === "seed") || d.kind === "split") {
    d.seedPending = true;
    hint(d.kind === "split"
      ? "now click the side of the line to keep off; the region is shown before it is saved; Esc cancels"
      : "now click the side to keep off (inside or outside the polygon); Esc cancels");
    renderDrawing();
    return;
  }
  finish(bodyOf(d, null));
}

function bodyOf(d, seed) {
  // The request for what is drawn, in the server's vocabulary (backend.drawn_border).
  if (d.kind === "wall") {
    return { kind: "wall", line: d.points, width: numberOr($("opt-width").value),
      extend: $("opt-extend").checked ? numberOr($("opt-extend-m").value) : null };
  }
  if (d.kind === "split") return { kind: "split", line: d.points, seed, extend: numberOr($("opt-split-extend").value) };
  if (d.kind === "zone") return { kind: "zone", polygon: d.points, speed_limit: $("opt-limit").value.trim() + $("opt-unit").value };
  const body = { polygon: d.points };
  if (seed) body.seed = seed; else body.side = side();
  return body;
}

async function seedClicked(seed) {
  const d = vb.drawing;
  if (d.kind !== "split") { finish(bodyOf(d, seed)); return; }
  // A split: show what it keeps off first (the server fills the region through the core).
  const body = bodyOf(d, seed);
  d.preview = null;
  d.seed = seed;
  $("confirm").hidden = true;
  renderRegions(); // not on every mouse move: the region image is decoded each time it is placed
  renderDrawing();
  const data = await api("POST", "/api/preview", body);
  if (vb.drawing !== d) return; // cancelled meanwhile
  if (!data) { renderDrawing(); return; }  // the error is in the status line; another click retries
  d.preview = { body, data };
  renderRegions();
  status("", false);
  $("confirm-text").textContent = `keeps off ${data.cells} cells (${Number(data.area_m2).toFixed(2)} m²); ${data.detail}`;
  $("confirm").hidden = false;
  hint("Enter or save keeps this split; click elsewhere for the other side; Esc cancels");
  renderDrawing();
}

function confirmPreview() {
  const d = vb.drawing;
  if (d && d.preview) finish(d.preview.body);
}

async function finish(body) {
  stopDrawing();
  vb.pending = performance.now();
  await api("POST", "/api/borders", body);
}

function renderDrawing() {
  const g = layers.draw;
  g.textContent = "";
  const d = vb.drawing;
  if (!d) return;
  const open = OPEN_KINDS.includes(d.kind);
  const pts = d.points.slice();
  if (!d.seedPending && vb.cursor) pts.push(vb.cursor);
  if (d.kind === "wall") {
    const w = Number($("opt-width").value);
    if (w > 0) el("path", { d: pathD(pts, false), class: "draw-band", "stroke-width": w }, g);
  }
  el("path", { d: pathD(pts, d.seedPending && !open), class: "draw-line" }, g);
  if (d.preview) {
    // The line as it will be saved: its ends extended to the walls.
    for (const o of d.preview.data.drawing.outlines) el("path", { d: pathD(o.points, o.closed), class: "preview-line" }, g);
  }
  for (const p of d.points) el("circle", { cx: p[0], cy: p[1], "data-px": 4, class: "draw-vertex" }, g);
  if (d.seed && d.seedPending) el("circle", { cx: d.seed[0], cy: d.seed[1], "data-px": 5, class: "draw-seed" }, g);
  rescale();
}

svg.addEventListener("dblclick", (ev) => { if (vb.drawing && !vb.drawing.seedPending) { ev.preventDefault(); closeShape(); } });
$("btn-draw").addEventListener("click", () => (vb.drawing ? stopDrawing() : startDrawing()));
$("btn-undo").addEventListener("click", () => api("POST", "/api/undo"));
$("btn-confirm").addEventListener("click", confirmPreview);
$("btn-discard").addEventListener("click", () => { stopDrawing(); status("drawing cancelled", false); });

window.addEventListener("keydown", (ev) => {
  const typing = ev.target.tagName === "INPUT" && (ev.target.type === "text" || ev.target.type === "number");
  if (ev.key === "Escape" && vb.drawing) { stopDrawing(); status("drawing cancelled", false); ev.preventDefault(); return; }
  if (typing) return;
  if (ev.key === "Enter" && vb.drawing) {
    if (vb.drawing.preview) confirmPreview(); else if (!vb.drawing.seedPending) closeShape();
    ev.preventDefault();
    return;
  }
  if ((ev.ctrlKey || ev.metaKey) && (ev.key === "z" || ev.key === "Z")) {
    ev.preventDefault();
    if (vb.drawing && vb.drawing.points.length) {
      vb.drawing.points.pop(); vb.drawing.seedPending = false; vb.drawing.preview = null; vb.drawing.seed = null;
      $("confirm").hidden = true; renderRegions(); renderDrawing();
    } else if (!vb.drawing) api("POST", "/api/undo");
  }
});

// ------------------------------------------------------------------ live teaching

function drawRobotShape(p, k) {
  const [x, y, th] = JSON.parse(p.dataset.robot);
  const s = Math.max(0.18, 10 * k); // at least the base's size, at least 10 px
  const pts = [[1.2, 0], [-0.8, 0.7], [-0.5, 0], [-0.8, -0.7]].map(([a, b]) =>
    [x + s * (a * Math.cos(th) - b * Math.sin(th)), y + s * (a * Math.sin(th) + b * Math.cos(th))]);
  p.setAttribute("d", pathD(pts, true));
}

let cameraBusy = false, cameraSeq = 0;
function setLive(live) {
  vb.live = live;
  vb.liveCount += 1;
  $("teachbox").hidden = false;
  const st = $("t-state");
  st.textContent = live.state + (live.waiting_for && live.waiting_for.length ? " (waiting for " + live.waiting_for.join(", ") + ")" : "");
  st.className = "pill " + (live.state === "idle" || live.state === "waiting" ? "" : "ok");
  $("t-time").textContent = live.t == null ? "" : `t = ${live.t.toFixed(1)} s`;
  const g = layers.live;
  g.textContent = "";
  if (live.path && live.path.length) el("path", { d: pathD(live.path, false), class: "live-path" }, g);
  if (live.keep_off_point) el("circle", { cx: live.keep_off_point[0], cy: live.keep_off_point[1], "data-px": 6, class: "live-seed" }, g);
  if (live.pose) el("path", { "data-robot": JSON.stringify(live.pose), class: "live-robot" }, g);
  rescale();
  const ol = $("events");
  ol.textContent = "";
  for (const e of live.events || []) {
    const li = document.createElement("li");
    li.textContent = (e.t == null ? "" : e.t.toFixed(1) + " s  ") + e.kind + (e.detail ? ": " + e.detail : "");
    ol.appendChild(li);
  }
  if (live.camera > cameraSeq && !cameraBusy) {
    cameraBusy = true; cameraSeq = live.camera;
    const img = $("camera");
    img.onload = img.onerror = () => { cameraBusy = false; };
    img.src = q("/api/camera.jpg?n=" + live.camera);
  }
}

$("btn-cancel").addEventListener("click", () => api("POST", "/api/teaching/cancel"));
$("btn-tundo").addEventListener("click", () => api("POST", "/api/teaching/undo"));
$("btn-save").addEventListener("click", () => api("POST", "/api/teaching/save"));

// ------------------------------------------------------------------ start

function setMap(m) {
  const first = !vb.meta || vb.meta.key !== m.key;
  vb.meta = m;
  if (!first) return;
  $("mapname").textContent = m.name + ` (${m.width} × ${m.height} cells, ${m.resolution} m)`;
  world.setAttribute("transform", "matrix(" + mapToPixelMatrix(m).join(" ") + ")");
  const ov = $("img-overview"), full = $("img-full");
  for (const im of [ov, full]) { im.setAttribute("width", m.width); im.setAttribute("height", m.height); }
  full.removeAttribute("href");
  vb.ready = false; vb.detail = false;
  ov.onload = () => {
    vb.ready = true; vb.readyAt = performance.now();
    if (m.overview_scale >= 1) { vb.detail = true; return; }
    // The detail image replaces the overview once decoded; the page is usable meanwhile.
    const pre = new Image();
    pre.onload = () => { full.setAttribute("href", pre.src); vb.detail = true; vb.detailAt = performance.now(); };
    pre.src = q("/api/map.png?level=full&k=" + m.key);
  };
  ov.setAttribute("href", q("/api/map.png?level=overview&k=" + m.key));
  fitView();
}

function onMessage(msg) {
  if (msg.type === "hello") {
    vb.helloAt = performance.now();
    if (msg.map) setMap(msg.map);
    if (msg.defaults && !vb.defaults) setDefaults(msg.defaults);
    vb.version = -1;
    setBorders(msg.borders);
    if (msg.teaching) setLive(msg.teaching);
  } else if (msg.type === "borders") setBorders(msg);
  else if (msg.type === "live") setLive(msg);
}

let retry = 500;
function connect() {
  const ws = new WebSocket((location.protocol === "https:" ? "wss://" : "ws://") + location.host + q("/ws"));
  ws.onopen = () => { vb.connected = true; vb.openAt = performance.now(); retry = 500; const c = $("conn"); c.textContent = "live"; c.className = "pill ok"; };
  ws.onmessage = (ev) => onMessage(JSON.parse(ev.data));
  ws.onclose = () => {
    vb.connected = false;
    const c = $("conn"); c.textContent = "disconnected, retrying…"; c.className = "pill bad";
    setTimeout(connect, retry); retry = Math.min(retry * 2, 5000);
  };
}

function setDefaults(d) {
  vb.defaults = d;
  $("opt-width").value = d.wall_width_m;
  $("opt-extend-m").value = d.extend_m;
  $("opt-split-extend").value = d.extend_m;
}

$("dl-posterior").href = q("/api/download/posterior");
$("dl-keepout").href = q("/api/download/keepout");
$("dl-speed").href = q("/api/download/speed");
showOptions();
if (!TOKEN) status("missing access token: open the URL the server printed (with ?token=…)", true);
connect();
