// skyplan viewer: a small page over the public HTTP API only.
// GET /maps, GET /maps/{id}, GET /maps/{id}/grid, POST /plan/global, POST /plan/simulate.
"use strict";

const SVGNS = "http://www.w3.org/2000/svg";
const COLORS = { standard: "#1f77b4", improved: "#d62728", flight: "#2ca02c" };
const SIZE = 800;
const PAD = 10;

const state = {
  mapId: null,
  map: null, // GET /maps/{id} body
  view: null, // processed view (width, height, bounds, resolution, polygons)
  start: null,
  goal: null,
  plans: {},
  clicks: 0,
  anim: null,
};
window.skyplanViewer = state;

const $ = (id) => document.getElementById(id);

function headers(json) {
  const h = {};
  if (json) h["Content-Type"] = "application/json";
  const key = $("api-key").value.trim();
  if (key) h["Authorization"] = "Bearer " + key;
  return h;
}

async function api(method, path, body) {
  const res = await fetch(path, {
    method,
    headers: headers(body !== undefined),
    body: body === undefined ? undefined : JSON.stringify(body),
  });
  const text = await res.text();
  let data = null;
  try { data = text ? JSON.parse(text) : null; } catch (_) { data = text; }
  if (!res.ok) {
    const detail = data && typeof data === "object" ? (data.detail || data.title) : text;
    const field = data && data.field ? ` (${data.field})` : "";
    throw new Error(`${res.status}: ${detail}${field}`);
  }
  return data;
}

function setStatus(id, msg, isError) {
  const el = $(id);
  el.textContent = msg;
  el.classList.toggle("error", !!isError);
}

function fmt(v, d = 2) {
  return typeof v === "number" ? v.toFixed(d) : "–";
}

// ---- maps -----------------------------------------------------------------

async function loadMaps() {
  setStatus("map-status", "loading…");
  try {
    const body = await api("GET", "/maps?limit=100");
    const items = Array.isArray(body) ? body : (body.items || body.maps || []);
    const list = $("map-list");
    list.innerHTML = "";
    for (const m of items) {
      const li = document.createElement("li");
      li.textContent = `${m.name} (${m.width}×${m.height})`;
      li.dataset.id = m.id;
      li.addEventListener("click", () => selectMap(m.id));
      list.appendChild(li);
    }
    setStatus("map-status", `${items.length} map(s)`);
    document.body.dataset.maps = String(items.length);
  } catch (e) {
    setStatus("map-status", e.message, true);
  }
}

async function selectMap(id) {
  setStatus("map-status", "loading map…");
  try {
    const map = await api("GET", `/maps/${encodeURIComponent(id)}`);
    const body = await api("GET", `/maps/${encodeURIComponent(id)}/grid`);
    const grid = body.grid || body; // MapGrid {map_id, bounds, resolution, grid: RleGrid}
    state.mapId = id;
    state.map = map;
    state.view = map.processed || map;
    state.grid = grid;
    state.plans = {};
    state.flight = null;
    state.start = null;
    state.goal = null;
    state.clicks = 0;
    for (const li of $("map-list").children) li.classList.toggle("selected", li.dataset.id === id);
    setStatus("map-status", `${state.view.name || map.name}: ${grid.width}×${grid.height} cells`);
    document.body.dataset.mapId = id;
    draw();
  } catch (e) {
    setStatus("map-status", e.message, true);
  }
}

// ---- geometry ---------------------------------------------------------------

function bounds() {
  const b = state.view.bounds || (state.map.spec && state.map.spec.bounds);
  return { minx: b.min[0], miny: b.min[1], maxx: b.max[0], maxy: b.max[1] };
}

function transform() {
  const b = bounds();
  const s = (SIZE - 2 * PAD) / Math.max(b.maxx - b.minx, b.maxy - b.miny);
  return {
    s,
    x: (x) => PAD + (x - b.minx) * s,
    y: (y) => SIZE - PAD - (y - b.miny) * s,
    wx: (px) => b.minx + (px - PAD) / s,
    wy: (py) => b.miny + (SIZE - PAD - py) / s,
  };
}

function el(name, attrs, parent) {
  const e = document.createElementNS(SVGNS, name);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
  if (parent) parent.appendChild(e);
  return e;
}

function pts(list, t) {
  return list.map((p) => `${t.x(p[0]).toFixed(2)},${t.y(p[1]).toFixed(2)}`).join(" ");
}

// ---- drawing ----------------------------------------------------------------

function draw() {
  const svg = $("canvas");
  svg.innerHTML = "";
  if (!state.view) return;
  const t = transform();
  const b = bounds();
  el("rect", { x: t.x(b.minx), y: t.y(b.maxy), width: (b.maxx - b.minx) * t.s, height: (b.maxy - b.miny) * t.s, fill: "#fbfbf8", stroke: "#444" }, svg);

  // Occupied cells from the RLE grid: alternating runs, free first, row-major from the bottom row.
  const g = state.grid;
  const r = state.view.resolution || (b.maxx - b.minx) / g.width;
  const occ = el("g", { id: "occupied", fill: "#9aa3ad" }, svg);
  let idx = 0;
  let filled = false;
  for (const run of g.runs) {
    if (filled) {
      let k = idx;
      const end = idx + run;
      while (k < end) {
        const j = Math.floor(k / g.width);
        const i = k % g.width;
        const n = Math.min(end - k, g.width - i);
        el("rect", { x: t.x(b.minx + i * r), y: t.y(b.miny + (j + 1) * r), width: n * r * t.s + 0.3, height: r * t.s + 0.3 }, occ);
        k += n;
      }
    }
    idx += run;
    filled = !filled;
  }
  const polys = el("g", { id: "processed", fill: "#4c6a8a", "fill-opacity": "0.3", stroke: "#4c6a8a" }, svg);
  for (const p of state.view.polygons || []) el("polygon", { points: pts(p.vertices, t) }, polys);

  if (state.unknown) {
    for (const u of state.unknown) {
      el("circle", { cx: t.x(u.center[0]), cy: t.y(u.center[1]), r: u.radius * t.s, fill: "#7f7f7f", "fill-opacity": "0.85" }, svg);
    }
  }
  for (const [name, plan] of Object.entries(state.plans)) {
    el("polyline", { class: "path", "data-algorithm": name, points: pts(plan.path, t), fill: "none", stroke: COLORS[name], "stroke-width": 2.5, "stroke-linejoin": "round" }, svg);
    for (const k of plan.key_nodes || []) el("circle", { cx: t.x(k[0]), cy: t.y(k[1]), r: 3.5, fill: COLORS[name] }, svg);
  }
  if (state.flight) {
    const shown = state.flight.slice(0, state.flightShown || state.flight.length);
    el("polyline", { id: "flight", points: pts(shown, t), fill: "none", stroke: COLORS.flight, "stroke-width": 2, "stroke-dasharray": "6 4" }, svg);
    const last = shown[shown.length - 1];
    if (last) el("circle", { id: "uav", cx: t.x(last[0]), cy: t.y(last[1]), r: 5, fill: COLORS.flight, stroke: "#000" }, svg);
  }
  for (const [p, fill] of [[state.start, "#2ca02c"], [state.goal, "#d62728"]]) {
    if (p) el("circle", { cx: t.x(p[0]), cy: t.y(p[1]), r: 6, fill, stroke: "#000" }, svg);
  }
}

function onClick(ev) {
  if (!state.view) return;
  const t = transform();
  const rect = $("canvas").getBoundingClientRect();
  const p = [t.wx(ev.clientX - rect.left), t.wy(ev.clientY - rect.top)];
  const b = bounds();
  if (p[0] < b.minx || p[0] > b.maxx || p[1] < b.miny || p[1] > b.maxy) return;
  const rounded = [Math.round(p[0] * 100) / 100, Math.round(p[1] * 100) / 100];
  if (state.clicks % 2 === 0) {
    state.start = rounded;
    $("start").value = rounded.join(",");
  } else {
    state.goal = rounded;
    $("goal").value = rounded.join(",");
  }
  state.clicks += 1;
  draw();
}

function parseXY(id) {
  const v = $(id).value.split(",").map(Number);
  if (v.length !== 2 || v.some((x) => !Number.isFinite(x))) throw new Error(`${id}: expected x,y`);
  return v;
}

// ---- planning ---------------------------------------------------------------

async function planBoth() {
  if (!state.mapId) return setStatus("plan-status", "select a map first", true);
  let start, goal;
  try {
    start = parseXY("start");
    goal = parseXY("goal");
  } catch (e) {
    return setStatus("plan-status", e.message, true);
  }
  state.start = start;
  state.goal = goal;
  const safety = Number($("safety").value);
  setStatus("plan-status", "planning…");
  const rows = $("figures").querySelector("tbody");
  rows.innerHTML = "";
  state.plans = {};
  const errors = [];
  for (const algorithm of ["standard", "improved"]) {
    try {
      const plan = await api("POST", "/plan/global", { map_id: state.mapId, start, goal, algorithm, safety_distance: safety });
      state.plans[algorithm] = plan;
      const tr = document.createElement("tr");
      tr.className = "figure-row";
      tr.dataset.algorithm = algorithm;
      tr.innerHTML = `<td><span class="swatch" style="background:${COLORS[algorithm]}"></span>${algorithm}</td>` +
        `<td class="length">${fmt(plan.length)}</td><td>${plan.turns}</td><td>${plan.planning_time_us}</td><td>${plan.nodes_expanded}</td>`;
      rows.appendChild(tr);
    } catch (e) {
      errors.push(`${algorithm}: ${e.message}`);
    }
  }
  draw();
  document.body.dataset.planned = String(Object.keys(state.plans).length);
  setStatus("plan-status", errors.length ? errors.join("; ") : "planned with both algorithms", errors.length > 0);
}

async function simulate() {
  if (!state.mapId) return setStatus("plan-status", "select a map first", true);
  let start, goal;
  try {
    start = parseXY("start");
    goal = parseXY("goal");
  } catch (e) {
    return setStatus("plan-status", e.message, true);
  }
  const unknown = [];
  const imp = state.plans.improved;
  if ($("unknown-on").checked && imp && imp.path.length >= 2) {
    // An unknown disc on the middle of the improved path (Figure 11).
    const mid = imp.path[Math.floor(imp.path.length / 2)];
    unknown.push({ type: "circle", center: mid, radius: 1.0 });
  }
  state.unknown = unknown;
  setStatus("plan-status", "simulating…");
  try {
    const res = await api("POST", "/plan/simulate", { map_id: state.mapId, start, goal, planner: "fusion", unknown_obstacles: unknown });
    state.flight = res.trajectory.map((p) => (Array.isArray(p) ? p : [p.x, p.y]));
    $("flight-figures").textContent = `fused flight: ${res.outcome}, flown ${fmt(res.flown_length)}, flight time ${fmt(res.flight_time)}, compute ${res.compute_time_us} µs`;
    document.body.dataset.simulated = res.outcome;
    if (state.noReplay) {
      state.flightShown = state.flight.length;
      draw();
    } else {
      replay();
    }
    setStatus("plan-status", `simulation: ${res.outcome}`, !res.success);
  } catch (e) {
    setStatus("plan-status", e.message, true);
  }
}

function replay() {
  if (state.anim) cancelAnimationFrame(state.anim);
  state.flightShown = 1;
  const step = () => {
    state.flightShown = Math.min(state.flight.length, state.flightShown + Math.max(1, Math.ceil(state.flight.length / 120)));
    draw();
    if (state.flightShown < state.flight.length) state.anim = requestAnimationFrame(step);
  };
  state.anim = requestAnimationFrame(step);
}

$("canvas").addEventListener("click", onClick);
$("reload-maps").addEventListener("click", loadMaps);
$("plan").addEventListener("click", planBoth);
$("simulate").addEventListener("click", simulate);
$("canvas").setAttribute("viewBox", `0 0 ${SIZE} ${SIZE}`);

// Deep links: /viewer?map=ID&start=x,y&goal=x,y[&plan=1][&simulate=1][&unknown=1][&replay=0]
// select a map, fill in the mission and run it, so a link (or a headless
// browser) can show a scenario without clicking.
async function boot() {
  await loadMaps();
  const q = new URLSearchParams(window.location.search);
  if (q.get("key")) $("api-key").value = q.get("key");
  if (!q.get("map")) return;
  await selectMap(q.get("map"));
  if (q.get("start")) $("start").value = q.get("start");
  if (q.get("goal")) $("goal").value = q.get("goal");
  if (q.get("unknown") === "1") $("unknown-on").checked = true;
  state.noReplay = q.get("replay") === "0";
  if (q.get("plan") === "1") await planBoth();
  if (q.get("simulate") === "1") await simulate();
}
boot();
