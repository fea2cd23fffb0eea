// drillvision operator console: plain JavaScript, no build step. Talks to /api (JSON) and
// receives the live view over a WebSocket (a text message with the overlay, then the PNG).
"use strict";

const params = new URLSearchParams(location.search);
if (params.get("token")) {
  sessionStorage.setItem("dv-token", params.get("token"));
  history.replaceState(null, "", location.pathname + location.hash);
}
const token = sessionStorage.getItem("dv-token");
let session = sessionStorage.getItem("dv-session");
let state = null;
let page = (location.hash || "#calibration").slice(1);
let ws = null;
let pendingOverlay = null;
let lastOverlay = null;
const frameTimes = [];
let latencyMs = null;

const $ = (id) => document.getElementById(id);
const fmt = (v, d) => (v === null || v === undefined || Number.isNaN(v) ? "–" : Number(v).toFixed(d));
const sgn = (v, d) => (v >= 0 ? "+" : "") + fmt(v, d);

function headers() {
  const h = { "Content-Type": "application/json" };
  if (token) h["X-Console-Token"] = token;
  if (session) h["X-Console-Session"] = session;
  return h;
}

function say(text, ok) {
  const m = $("message");
  m.textContent = text || "";
  m.className = ok ? "ok" : "";
}

async function post(path, body) {
  const r = await fetch("/api/" + path, { method: "POST", headers: headers(), body: JSON.stringify(body || {}) });
  let v = {};
  try { v = await r.json(); } catch (e) { /* empty */ }
  if (!r.ok) { say(v.error || ("HTTP " + r.status)); throw new Error(v.error); }
  return v;
}

async function claim() {
  try {
    const v = await post("session");
    session = v.session;
    sessionStorage.setItem("dv-session", session);
    say("");
  } catch (e) { /* watching */ }
}

// ---- tabs and the live view ---------------------------------------------------------------
function showPage(p) {
  page = p;
  location.hash = p;
  document.querySelectorAll(".page").forEach((s) => s.classList.toggle("active", s.id === "page-" + p));
  document.querySelectorAll(".tab").forEach((t) => t.classList.toggle("active", t.dataset.page === p));
  const live = p === "calibration" || p === "measurement";
  if (live && !ws) openLive();
  if (!live && ws) { ws.close(); ws = null; }
  if (state && state.you === "controller" && live) {
    const want = p === "calibration" ? "board" : "workpiece";
    if (state.view !== want && !state.busy) post("view", { view: want }).catch(() => {});
  }
  if (p === "configuration") loadCell();
}

function openLive() {
  const proto = location.protocol === "https:" ? "wss:" : "ws:";
  const q = token ? "?token=" + encodeURIComponent(token) : "";
  ws = new WebSocket(proto + "//" + location.host + "/api/live" + q);
  ws.binaryType = "blob";
  ws.onmessage = async (ev) => {
    if (typeof ev.data === "string") { pendingOverlay = JSON.parse(ev.data); return; }
    const overlay = pendingOverlay;
    pendingOverlay = null;
    if (!overlay) return;
    const bmp = await createImageBitmap(ev.data);
    draw(bmp, overlay);
  };
  ws.onclose = () => { if (ws) { ws = null; setTimeout(() => { if (!ws && (page === "calibration" || page === "measurement")) openLive(); }, 1000); } };
}

function draw(bmp, o) {
  const canvas = page === "calibration" ? $("live-cal") : $("live-meas");
  const ctx = canvas.getContext("2d");
  const s = canvas.width / o.width;
  canvas.height = Math.round(o.height * s);
  ctx.drawImage(bmp, 0, 0, canvas.width, canvas.height);
  ctx.lineWidth = 2;
  for (const e of o.ellipses) {
    ctx.strokeStyle = "#00e676";
    ctx.beginPath();
    ctx.ellipse(e.cu * s, e.cv * s, e.a * s, e.b * s, e.angle, 0, 2 * Math.PI);
    ctx.stroke();
    ctx.beginPath();
    ctx.moveTo(e.cu * s - 6, e.cv * s); ctx.lineTo(e.cu * s + 6, e.cv * s);
    ctx.moveTo(e.cu * s, e.cv * s - 6); ctx.lineTo(e.cu * s, e.cv * s + 6);
    ctx.stroke();
    if (e.id) {
      ctx.fillStyle = "#ffeb3b";
      ctx.font = "bold 16px sans-serif";
      ctx.fillText(String(e.id), e.cu * s + e.a * s * 0.75, e.cv * s - e.b * s * 0.75);
    }
  }
  // The camera TCP (image centre).
  ctx.strokeStyle = "#ff1744";
  ctx.beginPath();
  const [tu, tv] = [o.tcp_px[0] * s, o.tcp_px[1] * s];
  ctx.moveTo(tu - 14, tv); ctx.lineTo(tu + 14, tv);
  ctx.moveTo(tu, tv - 14); ctx.lineTo(tu, tv + 14);
  ctx.stroke();
  ctx.fillStyle = "#ff1744";
  ctx.font = "12px sans-serif";
  ctx.fillText("camera TCP", tu + 6, tv + 16);
  if (o.error) {
    ctx.fillStyle = "rgba(0,0,0,0.6)"; ctx.fillRect(0, 0, canvas.width, 22);
    ctx.fillStyle = "#ffab91"; ctx.fillText(o.error.slice(0, 100), 6, 15);
  }
  const now = Date.now();
  frameTimes.push(now);
  while (frameTimes.length > 20) frameTimes.shift();
  latencyMs = now - o.captured_unix_ms;
  lastOverlay = o;
  const fps = frameTimes.length > 1 ? (frameTimes.length - 1) * 1000 / (frameTimes[frameTimes.length - 1] - frameTimes[0]) : 0;
  const stats = `frame ${o.seq}${o.iteration ? " (measurement image " + o.iteration + ")" : ""} · ${fmt(fps, 1)} frames/s · latency ${fmt(latencyMs, 0)} ms`;
  document.body.dataset.fps = fmt(fps, 2);
  document.body.dataset.latency = fmt(latencyMs, 0);
  (page === "calibration" ? $("live-cal-stats") : $("live-meas-stats")).textContent = stats;
  if (page === "measurement") {
    $("live-deviation").textContent = o.deviation_mm
      ? `deviation (${sgn(o.deviation_mm[0], 4)}, ${sgn(o.deviation_mm[1], 4)}) mm  |d| ${fmt(Math.hypot(o.deviation_mm[0], o.deviation_mm[1]), 4)} mm`
      : (o.error ? "no hole: " + o.error : "no calibration: deviation in mm after calibrating");
  }
}

// ---- state ------------------------------------------------------------------------------
async function poll() {
  try {
    const r = await fetch("/api/state", { headers: headers() });
    if (r.status === 401) { say("access token missing or wrong: open the address printed by drillvision serve"); return; }
    state = await r.json();
    render();
  } catch (e) {
    say("console not reachable");
  }
}

function table(el, head, rows) {
  el.innerHTML = "";
  const tr = document.createElement("tr");
  for (const h of head) { const th = document.createElement("th"); th.textContent = h; tr.appendChild(th); }
  el.appendChild(tr);
  for (const row of rows) {
    const r = document.createElement("tr");
    for (const c of row) { const td = document.createElement("td"); td.textContent = c; r.appendChild(td); }
    el.appendChild(r);
  }
}

function setIfIdle(cls, prop, value) {
  document.querySelectorAll("." + cls).forEach((el) => { if (document.activeElement !== el) el[prop] = value; });
}

let lastJobSeen = null;
function render() {
  const s = state;
  $("cell-name").textContent = "· " + s.cell_name;
  $("hardware").textContent = s.hardware;
  const ctl = s.you === "controller";
  $("role").textContent = ctl ? "you control the cell" : (s.controller_present ? "watching (another page controls)" : "watching");
  $("role").className = ctl ? "controller" : "";
  $("take-control").hidden = ctl;
  document.querySelectorAll("main button, main input, main select, main textarea").forEach((el) => {
    if (el.id !== "budget-trials") el.disabled = !ctl || (s.busy && el.id !== "cancel");
  });
  $("cell-toml").disabled = !ctl;
  setIfIdle("light-on", "checked", s.light_on);
  setIfIdle("light-level", "value", s.light_level);
  setIfIdle("exposure", "value", s.exposure_us);
  setIfIdle("gain", "value", s.gain_db);

  const j = s.job;
  $("job-bar").hidden = !(j && j.state === "running");
  if (j) {
    document.body.dataset.job = j.id + ":" + j.state;
    $("job-text").textContent = `${j.kind}: ${j.message}`;
    $("job-progress").value = j.progress;
    const key = j.id + j.state;
    if (j.state !== "running" && lastJobSeen !== key) {
      lastJobSeen = key;
      say(`${j.kind} ${j.state}: ${j.message}`, j.state === "done");
    }
  }

  // Calibration
  const c = s.calibration;
  if (c) {
    const he = c.hand_eye;
    table($("cal-params"), ["parameter", "value"], [
      ["k_x (mm/px)", fmt(c.kx_mm_per_px, 7)],
      ["k_y (mm/px)", fmt(c.ky_mm_per_px, 7)],
      ["alpha (mrad)", fmt(c.alpha_rad * 1e3, 4)],
      ["x0 (mm)", fmt(c.x0_mm, 4)],
      ["y0 (mm)", fmt(c.y0_mm, 4)],
      ["residual RMS (px)", fmt(c.residual_rms_px, 4)],
      ["hand-eye T_D_T row 1", he[0].map((v) => fmt(v, 4)).join("  ")],
      ["hand-eye T_D_T row 2", he[1].map((v) => fmt(v, 4)).join("  ")],
      ["hand-eye T_D_T row 3", he[2].map((v) => fmt(v, 4)).join("  ")],
    ]);
    table($("cal-holes"), ["hole", "u (px)", "v (px)", "du (px)", "dv (px)", "dx (um)", "dy (um)"],
      c.holes.map((h) => [h.id, fmt(h.centre_px[0], 3), fmt(h.centre_px[1], 3), sgn(h.residual_px[0], 4), sgn(h.residual_px[1], 4), sgn(h.residual_mm[0] * 1e3, 2), sgn(h.residual_mm[1] * 1e3, 2)]));
    residualPlot(c.holes);
    $("cal-saved").textContent = s.calibration_saved ? "saved to the cell's calibration file" : "not saved";
  } else {
    $("cal-params").innerHTML = "<tr><td>no calibration yet: show the board and calibrate</td></tr>";
  }

  // Measurement
  const sel = $("hole-select");
  if (sel.options.length !== s.holes.length) {
    sel.innerHTML = "";
    for (const h of s.holes) {
      const o = document.createElement("option");
      o.value = h.id;
      o.textContent = `${h.id} ${h.name} (${h.nominal_mm.map((v) => fmt(v, 1)).join(", ")})`;
      sel.appendChild(o);
    }
  }
  if (document.activeElement !== sel && s.selected_hole) sel.value = s.selected_hole;
  if (s.robot_pose) $("robot-pose").textContent = s.robot_pose.slice(0, 3).map((v) => fmt(v, 3)).join(", ") + " mm";
  const steps = j && j.kind.includes("measurement") && j.steps.length ? j.steps
    : (s.measurement ? s.measurement.history_mm.map((d, i) => ({ image: i + 1, deviation_mm: d, norm_mm: Math.hypot(d[0], d[1]) })) : []);
  table($("steps"), ["image", "dx (mm)", "dy (mm)", "|d| (mm)"], steps.map((t) => [t.image, sgn(t.deviation_mm[0], 4), sgn(t.deviation_mm[1], 4), fmt(t.norm_mm, 4)]));
  const m = s.measurement;
  if (m) {
    table($("result"), ["", "x", "y", "z"], [
      ["hole", m.hole_id + " " + m.hole_name, "", ""],
      ["mode", m.mode + ", " + m.iterations + " images", "", ""],
      ["deviation at the camera TCP (mm)", sgn(m.deviation_tcp_mm[0], 4), sgn(m.deviation_tcp_mm[1], 4), ""],
      ["hole in the world frame (mm)", fmt(m.hole_world_mm[0], 4), fmt(m.hole_world_mm[1], 4), fmt(m.hole_world_mm[2], 4)],
      ["deviation from nominal, world (mm)", sgn(m.deviation_from_nominal_world_mm[0], 4), sgn(m.deviation_from_nominal_world_mm[1], 4), sgn(m.deviation_from_nominal_world_mm[2], 4)],
      ["residual in the last image (mm)", fmt(m.residual_mm, 4), "", ""],
      ["recorded", m.recorded ? "yes" : "no", "", ""],
    ]);
    $("result").dataset.deviation = m.deviation_tcp_mm.map((v) => v.toFixed(4)).join(",");
  }
  table($("records"), ["#", "id", "name", "method", "images", "dev. TCP x", "dev. TCP y", "dev. world x", "dev. world y", "dev. world z", "time"],
    s.records.map((r, i) => [i + 1, r.id, r.name, r.method, r.iterations, sgn(r.deviation_tcp_mm[0], 4), sgn(r.deviation_tcp_mm[1], 4), sgn(r.deviation_world_mm[0], 4), sgn(r.deviation_world_mm[1], 4), sgn(r.deviation_world_mm[2], 4), r.timestamp]));
  $("records").dataset.count = s.records.length;
  const cp = s.compensation;
  if (cp) {
    table($("compensation"), ["hole", "nominal (mm)", "corrected (mm)"],
      cp.holes.map((h) => [h.id + " " + h.name, h.nominal_mm.map((v) => fmt(v, 3)).join(", "), h.corrected_mm.map((v) => fmt(v, 3)).join(", ")]));
  }

  // Uncertainty
  const b = s.budget;
  if (b) {
    $("budget-text").textContent = b.text;
    const q = token ? "?token=" + encodeURIComponent(token) : "";
    const files = b.files.slice().sort();
    $("budget-links").innerHTML = "";
    for (const f of files.filter((f) => f.endsWith(".md") || f.endsWith(".json"))) {
      const a = document.createElement("a");
      a.href = "/api/budget/file/" + f + q; a.textContent = f; a.target = "_blank";
      $("budget-links").appendChild(a);
      $("budget-links").appendChild(document.createTextNode("  "));
    }
    const plots = $("budget-plots");
    if (plots.dataset.run !== String(b.seconds)) {
      plots.dataset.run = String(b.seconds);
      plots.innerHTML = "";
      for (const f of files.filter((f) => f.endsWith(".svg"))) {
        const img = document.createElement("img");
        img.src = "/api/budget/file/" + f + q; img.alt = f;
        plots.appendChild(img);
      }
    }
  }
}

function residualPlot(holes) {
  const svg = $("residual-plot");
  const max = Math.max(1e-6, ...holes.map((h) => Math.hypot(h.residual_px[0], h.residual_px[1])));
  const k = 30 / max; // longest residual arrow = 30 px
  const ns = "http://www.w3.org/2000/svg";
  svg.innerHTML = "";
  const add = (tag, attrs, text) => {
    const e = document.createElementNS(ns, tag);
    for (const [a, v] of Object.entries(attrs)) e.setAttribute(a, v);
    if (text) e.textContent = text;
    svg.appendChild(e);
  };
  add("rect", { x: -130, y: -130, width: 260, height: 260, fill: "#fff", stroke: "#ccd" });
  for (const h of holes) {
    const i = h.id - 1;
    const [x, y] = [((i % 3) - 1) * 80, (Math.floor(i / 3) - 1) * 80];
    add("circle", { cx: x, cy: y, r: 4, fill: "#789" });
    add("line", { x1: x, y1: y, x2: x + h.residual_px[0] * k, y2: y + h.residual_px[1] * k, stroke: "#c62828", "stroke-width": 2 });
    add("text", { x: x + 6, y: y - 8, "font-size": 11 }, String(h.id));
  }
  add("text", { x: -124, y: 124, "font-size": 10 }, `arrow 30 px = ${fmt(max, 4)} px residual`);
}

// ---- configuration ------------------------------------------------------------------------
async function loadCell() {
  const r = await fetch("/api/cell", { headers: headers() });
  const v = await r.json();
  if (!r.ok) { say(v.error); return; }
  if (document.activeElement !== $("cell-toml")) $("cell-toml").value = v.toml;
  const fr = v.cell.frames;
  const row = (name, p) => [name, p.position_mm.map((x) => fmt(x, 3)).join(", "), p.rotation_rad.map((x) => fmt(x, 5)).join(", ")];
  table($("frames-table"), ["frame", "position (mm)", "rotation vector (rad)"], [
    ["world W", "0, 0, 0", "0, 0, 0"],
    row("robot base B in W", fr.robot_base_in_world),
    row("drill TCP D on the flange", fr.drill_tcp_in_flange),
  ]);
  $("cell-path").textContent = v.path ? "File: " + v.path : "Built-in simulated cell (Save writes cell.toml in the console's folder).";
}

async function cellAction(save) {
  try {
    const v = await post("cell", { toml: $("cell-toml").value, save });
    $("cell-result").textContent = save ? "saved: " + v.saved : "valid";
    say(save ? "cell file saved" : "cell file valid", true);
  } catch (e) {
    $("cell-result").textContent = "refused: " + e.message;
  }
}

// ---- actions ------------------------------------------------------------------------------
function wire() {
  document.querySelectorAll(".tab").forEach((t) => t.addEventListener("click", () => showPage(t.dataset.page)));
  $("take-control").addEventListener("click", claim);
  $("cancel").addEventListener("click", () => post("cancel").catch(() => {}));
  const light = (src) => {
    const box = src.closest("fieldset");
    const on = box.querySelector(".light-on").checked;
    const level = Number(box.querySelector(".light-level").value);
    post("light", { on, level }).catch(() => {});
  };
  document.querySelectorAll(".light-on, .light-level").forEach((el) => el.addEventListener("change", () => light(el)));
  document.querySelectorAll(".camera-apply").forEach((el) => el.addEventListener("click", () => {
    const box = el.closest("fieldset");
    post("camera", { exposure_us: Number(box.querySelector(".exposure").value), gain_db: Number(box.querySelector(".gain").value) }).catch(() => {});
  }));
  $("view-board").addEventListener("click", () => post("view", { view: "board" }).catch(() => {}));
  $("calibrate").addEventListener("click", () => post("calibrate").catch(() => {}));
  $("save-calibration").addEventListener("click", () => post("calibration/save").then((v) => say("calibration saved: " + v.saved, true)).catch(() => {}));
  $("hole-select").addEventListener("change", () => post("hole", { id: Number($("hole-select").value) }).catch(() => {}));
  $("approach").addEventListener("click", () => {
    if (confirm("Move the robot: the calibrated camera TCP to the nominal position of the selected hole?")) post("approach", { confirm: true }).catch(() => {});
  });
  $("search").addEventListener("click", () => {
    if (confirm("Move the robot: search the hole on a square spiral around the current pose?")) post("search", { confirm: true }).catch(() => {});
  });
  $("measure-once").addEventListener("click", () => post("measure", { mode: "non-iterative", record: $("record").checked }).catch(() => {}));
  $("measure-iterative").addEventListener("click", () => {
    if (confirm("Move the robot: servo the camera TCP onto the hole (within the safety limit)?")) post("measure", { mode: "iterative", record: $("record").checked, confirm: true }).catch(() => {});
  });
  $("compensate").addEventListener("click", () => post("compensate", { model: $("comp-model").value, outlier_mm: Number($("comp-outlier").value) }).then(() => say("compensated; corrected positions written", true)).catch(() => {}));
  $("budget-run").addEventListener("click", () => post("budget", { trials: Number($("budget-trials").value) }).catch(() => {}));
  $("cell-check").addEventListener("click", () => cellAction(false));
  $("cell-save").addEventListener("click", () => cellAction(true));
}

async function main() {
  wire();
  await claim();
  await poll();
  showPage(["configuration", "calibration", "measurement", "uncertainty"].includes(page) ? page : "calibration");
  setInterval(poll, 500);
  window.addEventListener("beforeunload", () => {
    if (session) navigator.sendBeacon && fetch("/api/session/release", { method: "POST", headers: headers(), keepalive: true });
  });
}
main();
