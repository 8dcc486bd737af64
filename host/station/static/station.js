// sewt operator station: the page. SI comes from the station; degrees are shown (edges only).
"use strict";
const DEG = 180 / Math.PI;
const params = new URLSearchParams(location.search);
const TOKEN = window.SEWT_TOKEN || params.get("token") || "";
const $ = (id) => document.getElementById(id);
const live = {};          // newest value of each panel signal (SI)
let info = null;          // /api/info
let stickLimit = 15 / DEG;
let lastStep = null;      // newest step counter received
let disarmMark = null;    // {step, t} at the DISARM key/button

// ---- actions ---------------------------------------------------------------------------
async function act(name, body) {
  const res = await fetch("/api/action/" + name, {
    method: "POST", keepalive: true,
    headers: {"Content-Type": "application/json", "X-Sewt-Token": TOKEN},
    body: JSON.stringify(body || {}),
  });
  let doc = {};
  try { doc = await res.json(); } catch (e) { doc = {error: res.statusText}; }
  if (name !== "stick") $("last-action").textContent =
    `${name}: ${doc.ok ? doc.result : "refused — " + (doc.error || res.status)}`;
  return doc;
}

function disarm() {
  disarmMark = {step: lastStep, t: performance.now()};
  if (socket && socket.readyState === 1) socket.send('{"disarm": true}');
  stick.keys = 0; stick.slider = 0; $("stick").value = 0;
  act("disarm");
}

// ---- primary flight display ------------------------------------------------------------
const pfd = $("pfd");
const g = pfd.getContext("2d");
let frames = 0;

function drawPfd() {
  const W = pfd.width, H = pfd.height, cx = W / 2, cy = H / 2, R = W * 0.42;
  const phi = live.phi_rad, ok = Number.isFinite(phi);
  g.save();
  g.clearRect(0, 0, W, H);
  g.beginPath(); g.arc(cx, cy, R + 14, 0, 2 * Math.PI); g.clip();
  g.translate(cx, cy);
  g.save();
  g.rotate(ok ? -phi : 0);  // the world turns against the aircraft's bank
  g.fillStyle = "#2f7fd0"; g.fillRect(-2 * W, -2 * H, 4 * W, 2 * H);
  g.fillStyle = "#8a5a2b"; g.fillRect(-2 * W, 0, 4 * W, 2 * H);
  g.strokeStyle = "#fff"; g.lineWidth = 2;
  g.beginPath(); g.moveTo(-2 * W, 0); g.lineTo(2 * W, 0); g.stroke();
  // bank pointer (sky pointer) turns with the horizon
  g.fillStyle = "#fff";
  g.beginPath(); g.moveTo(0, -R + 2); g.lineTo(-9, -R + 18); g.lineTo(9, -R + 18); g.fill();
  g.restore();
  // fixed bank scale: 10/20/30 ticks, the 35° (RCAH) and 60° (attitude) marks
  for (const d of [-60, -45, -35, -30, -20, -10, 0, 10, 20, 30, 35, 45, 60]) {
    const a = d / DEG - Math.PI / 2, big = Math.abs(d) === 35 || Math.abs(d) === 60 || d === 0;
    g.strokeStyle = Math.abs(d) === 35 ? "#ffd400" : Math.abs(d) === 60 ? "#ff4f4f" : "#fff";
    g.lineWidth = big ? 4 : 2;
    const r1 = R + (big ? -2 : 2), r2 = R + 14;
    g.beginPath(); g.moveTo(r1 * Math.cos(a), r1 * Math.sin(a));
    g.lineTo(r2 * Math.cos(a), r2 * Math.sin(a)); g.stroke();
  }
  bug(live.phi_ref_rad, "#00e5ff", R); bug(live.phi_cmd_rad, "#ff4fd8", R - 10);
  // aircraft symbol
  g.strokeStyle = "#ffd400"; g.lineWidth = 5;
  g.beginPath(); g.moveTo(-R * 0.6, 0); g.lineTo(-R * 0.18, 0); g.lineTo(-R * 0.1, 12);
  g.moveTo(R * 0.6, 0); g.lineTo(R * 0.18, 0); g.lineTo(R * 0.1, 12); g.stroke();
  g.fillStyle = "#ffd400"; g.fillRect(-4, -4, 8, 8);
  // roll-rate bar: p and p_ref against the stick limit
  const span = R * 0.8, lim = stickLimit * 1.5;
  g.fillStyle = "rgba(0,0,0,0.45)"; g.fillRect(-span, R * 0.62, 2 * span, 16);
  const px = clamp(live.p_rad_s / lim, -1, 1) * span;
  g.fillStyle = "#fff"; if (Number.isFinite(px)) g.fillRect(Math.min(0, px), R * 0.62 + 3, Math.abs(px), 10);
  const rx = clamp(live.phi_dot_ref_rad_s / lim, -1, 1) * span;
  g.fillStyle = "#00e5ff"; if (Number.isFinite(rx)) g.fillRect(rx - 2, R * 0.62 - 2, 4, 20);
  g.fillStyle = "#fff"; g.font = "bold 22px system-ui"; g.textAlign = "center";
  g.fillText(ok ? `${(phi * DEG).toFixed(1)}°` : "—", 0, R * 0.5);
  g.font = "13px system-ui";
  g.fillText(`p ${fmt(live.p_rad_s * DEG, 1)} °/s   p_ref ${fmt(live.phi_dot_ref_rad_s * DEG, 1)} °/s`,
             0, R * 0.62 + 32);
  g.restore();
  frames += 1;
  pfd.dataset.phiDeg = ok ? (phi * DEG).toFixed(3) : "";
  pfd.dataset.step = String(live["tm.step_counter"] ?? "");
  pfd.dataset.frames = String(frames);
  pfd.dataset.drawnAt = String(performance.now());
}

function bug(rad, colour, r) {
  if (!Number.isFinite(rad)) return;
  const a = clamp(rad, -Math.PI / 2, Math.PI / 2) - Math.PI / 2;
  g.save(); g.rotate(a + Math.PI / 2); g.fillStyle = colour;
  g.beginPath(); g.moveTo(0, -r - 4); g.lineTo(-7, -r - 16); g.lineTo(7, -r - 16); g.fill();
  g.restore();
}
const clamp = (x, lo, hi) => Math.max(lo, Math.min(hi, x));
const fmt = (x, n) => (Number.isFinite(x) ? (x >= 0 ? "+" : "") + x.toFixed(n) : "—");

// ---- supervisor panel ------------------------------------------------------------------
function showLive() {
  const st = info ? info.states[live["tm.state"]] ?? "?" : "?";
  const el = $("state");
  if (el.dataset.state !== st) {
    el.dataset.state = st; el.textContent = st; el.className = "state state-" + st;
    if (st === "DISARMED" && disarmMark && disarmMark.step !== null)
      $("disarm-steps").textContent =
        `DISARMED at step ${live["tm.step_counter"]}: ${live["tm.step_counter"] - disarmMark.step} steps after the key`;
  }
  $("ro-phi").textContent = fmt(live.phi_rad * DEG, 2) + "°";
  $("ro-phiref").textContent = fmt(live.phi_ref_rad * DEG, 2) + "°";
  $("ro-phicmd").textContent = fmt(live.phi_cmd_rad * DEG, 2) + "°";
  $("ro-p").textContent = fmt(live.p_rad_s * DEG, 2) + " °/s";
  $("ro-pref").textContent = fmt(live.phi_dot_ref_rad_s * DEG, 2) + " °/s";
  $("ro-step").textContent = live["tm.step_counter"] ?? "—";
  $("tet").textContent = `${fmt(live["tm.tet_ns"] / 1e3, 1)} / ${fmt(live["tm.tet_max_ns"] / 1e3, 1)} µs`;
  $("overruns").textContent = `${live["tm.overruns"]} / ${live["tm.skipped_periods"]}`;
  $("switches").textContent = `${live.ctrl_enable ? "ON" : "off"} / ${live.gla_enable ? "ON" : "off"}`;
  const f = [1, 2, 3, 4].map((i) => `${fmt(live[`flap${i}_cmd_rad`] * DEG, 1)}→${fmt(live[`tm.flap${i}_rad`] * DEG, 1)}`);
  $("flaps").textContent = f.join("  ");
  $("stick-target").textContent = fmt(live["host_cmd.stick_roll_rate_rad_s"] * DEG, 2);
}

function showSlow(s) {
  $("faults").textContent = s.faults; $("last-faults").textContent = s.last_faults;
  $("reject").textContent = s.reject || "—";
  $("fresh").textContent = s.fresh ? s.fresh.split(",").map((v, i) => `msg ${i + 1}: ${v === "1" ? "fresh" : "STALE"}`).join(", ") : "—";
  $("daq-age").textContent = s.daq_age_us ? `${(s.daq_age_us / 1e3).toFixed(2)} ms (oldest)` : "—";
  $("link").textContent = `${s.link}, heartbeats failed ${s.heartbeats_failed}` +
    (live["tm.host_link_lost"] ? " — target: LOST" : "");
  $("stream").textContent = `${s.daq_rate_hz} samples/s, newest ${s.daq_age_s ?? "—"} s ago ${s.daq_error || ""}`;
  const j = s.jobs || {};
  $("job").textContent = j.running ? `${j.running}: ${j.detail}` :
    (j.result && (j.result.summary || j.result.error || (j.result.scenario ? `scenario ${j.result.scenario}: ${j.result.accepted ? "accepted" : "NOT accepted"}` : ""))) || "—";
  if (j.result && j.result.live) showMetrics(j.result);
}

function showMetrics(r) {
  const t = $("metrics"), sil = r.sil || {};
  let html = "<tr><th>figure</th><th>live</th><th>SIL</th></tr>";
  for (const [k, v] of Object.entries(r.live))
    html += `<tr><td>${k}</td><td>${num(v)}</td><td>${num(sil[k])}</td></tr>`;
  if (t.dataset.html !== html) { t.innerHTML = html; t.dataset.html = html; }
}
const num = (v) => (typeof v === "number" ? v.toPrecision(5) : v ?? "—");

// ---- stick: keys, slider, gamepad; the station zeroes a stick that stops refreshing ----
const stick = {keys: 0, slider: 0, pad: 0, sent: null, sentAt: 0, seq: 0,
  page: Math.random().toString(36).slice(2)};
function stickValue() { return stick.keys || stick.slider || stick.pad; }
function stickTick() {
  pollPad();
  const v = clamp(stickValue(), -stickLimit, stickLimit), now = performance.now();
  if (v !== stick.sent || (v !== 0 && now - stick.sentAt > 200)) {
    stick.sent = v; stick.sentAt = now;
    $("stick-sent").textContent = fmt(v * DEG, 2);
    stick.seq += 1;
    act("stick", {rad_s: v, page: stick.page, seq: stick.seq});
  }
}
const held = new Set();
function keyStick() {
  const k = 2 / 3 * stickLimit;
  stick.keys = (held.has("ArrowRight") ? k : 0) - (held.has("ArrowLeft") ? k : 0);
  $("stick-source").textContent = stick.keys ? "keys" : "← → keys, slider, gamepad";
  stickTick();
}
document.addEventListener("keydown", (e) => {
  if (e.key === "Escape") { e.preventDefault(); disarm(); return; }
  if (e.target.tagName === "INPUT" && e.target.type !== "range") return;
  if (e.key === "ArrowRight" || e.key === "ArrowLeft") {
    e.preventDefault(); if (!held.has(e.key)) { held.add(e.key); keyStick(); }
  }
}, true);
document.addEventListener("keyup", (e) => {
  if (held.delete(e.key)) { e.preventDefault(); keyStick(); }
}, true);
window.addEventListener("blur", () => { held.clear(); keyStick(); });
const slider = $("stick");
slider.addEventListener("input", () => { stick.slider = Number(slider.value) / DEG; stickTick(); });
for (const ev of ["pointerup", "pointercancel", "change", "touchend"])
  slider.addEventListener(ev, () => { slider.value = 0; stick.slider = 0; stickTick(); });
function pollPad() {
  const pads = navigator.getGamepads ? navigator.getGamepads() : [];
  let v = 0;
  for (const p of pads) if (p && p.axes.length) { const a = p.axes[0]; v = Math.abs(a) > 0.05 ? a * stickLimit : 0; break; }
  stick.pad = v;
}
setInterval(stickTick, 50);

// ---- strip charts (uPlot, vendored) ------------------------------------------------------
const COLOURS = ["#ffffff", "#00e5ff", "#ff4fd8", "#ffd400", "#7cfc00", "#ff8c00", "#b0a0ff", "#ff6060"];
const CHARTS = [
  {title: "bank angle Φ, Φ_ref, Φ_cmd", names: ["phi_rad", "phi_ref_rad", "phi_cmd_rad"]},
  {title: "roll rate p, p_ref, stick", names: ["p_rad_s", "phi_dot_ref_rad_s", "stick_roll_rate_rad_s"]},
  {title: "roll moment M_x,cmd,WT, M_x,WT", names: ["mx_cmd_wt_nm", "mx_wt_nm"]},
  {title: "flaps: commands and outputs", names: ["flap1_cmd_rad", "flap2_cmd_rad", "flap3_cmd_rad", "flap4_cmd_rad", "tm.flap1_rad", "tm.flap2_rad", "tm.flap3_rad", "tm.flap4_rad"]},
  {title: "TET", names: ["tm.tet_ns"]},
  {title: "added by name", names: []},
];
const store = {};   // name → array of shown values; "t" → seconds
let plots = [];
function scaleOf(name) {
  if (/_rad(_s2?)?$/.test(name)) return [DEG, name.replace(/_rad/, "").concat(/_s2$/.test(name) ? " °/s²" : /_s$/.test(name) ? " °/s" : " °")];
  if (name === "tm.tet_ns" || name === "tm.tet_max_ns") return [1e-3, name + " µs"];
  return [1, name];
}
function chartNames() { return [...new Set(CHARTS.flatMap((c) => c.names))]; }
function buildCharts() {
  const box = $("charts"); box.innerHTML = ""; plots = [];
  const width = Math.max(360, box.clientWidth - 10);
  for (const c of CHARTS) {
    const div = document.createElement("div"); div.className = "chart"; box.appendChild(div);
    const series = [{}].concat(c.names.map((n, i) => ({label: scaleOf(n)[1], stroke: COLOURS[i % COLOURS.length], width: 1.5})));
    const opts = {title: c.title, width, height: 150, series, legend: {live: false},
      scales: {x: {time: false}}, axes: [{stroke: "#99a"}, {stroke: "#99a"}], cursor: {show: false}};
    plots.push(new uPlot(opts, [[], ...c.names.map(() => [])], div));
  }
  if (socket && socket.readyState === 1) socket.send(JSON.stringify({charts: chartNames()}));
}
function appendRows(h, replace) {
  if (replace) for (const k of Object.keys(store)) delete store[k];
  store.t = store.t || [];
  for (const n of h.names) store[n] = store[n] || [];
  for (const r of h.rows) {
    store.t.push(r[0] / 1000);
    for (let k = 1; k < h.names.length; k++) {
      const [f] = scaleOf(h.names[k]); const v = r[k];
      store[h.names[k]].push(v === null ? null : v * f);
    }
  }
  const keep = 6000;
  if (store.t.length > keep) { const cut = store.t.length - keep; for (const k of Object.keys(store)) store[k].splice(0, cut); }
}
function redrawCharts() {
  if (!store.t || !store.t.length) return;
  const win = Number($("window").value), t1 = store.t[store.t.length - 1];
  let i0 = store.t.findIndex((t) => t >= t1 - win); if (i0 < 0) i0 = 0;
  const t = store.t.slice(i0).map((x) => x - t1);
  CHARTS.forEach((c, k) => {
    const data = [t, ...c.names.map((n) => (store[n] || []).slice(i0))];
    if (data.slice(1).every((d) => d.length === t.length)) plots[k].setData(data);
  });
}
setInterval(redrawCharts, 100);
$("add-btn").addEventListener("click", () => {
  const n = $("add-name").value.trim();
  if (!info || !info.measurements.some((m) => m.name === n)) { $("last-action").textContent = `no measurement ${n}`; return; }
  const added = CHARTS[CHARTS.length - 1];
  if (!added.names.includes(n)) { added.names.push(n); buildCharts(); }
});

// ---- live stream ---------------------------------------------------------------------------
let socket = null;
function connect() {
  socket = new WebSocket((location.protocol === "https:" ? "wss://" : "ws://") + location.host + "/ws");
  socket.onopen = () => { $("conn").textContent = "live"; socket.send(JSON.stringify({charts: chartNames()})); };
  socket.onclose = () => { $("conn").textContent = "stream lost — reconnecting"; setTimeout(connect, 1000); };
  socket.onmessage = (ev) => {
    const doc = JSON.parse(ev.data);
    if (doc.t === "history") { appendRows(doc, true); return; }
    if (doc.v) {
      Object.assign(live, doc.v);
      lastStep = live["tm.step_counter"];
      drawPfd(); showLive();
    }
    if (doc.h && doc.h.rows.length) appendRows(doc.h, false);
    if (doc.s) showSlow(doc.s);
  };
}

// ---- calibration -----------------------------------------------------------------------------
async function loadParams() {
  const doc = await (await fetch("/api/params")).json();
  const body = $("params").querySelector("tbody"); body.innerHTML = "";
  for (const p of doc.params) {
    const tr = document.createElement("tr");
    tr.dataset.name = p.name;
    if (p.value !== p.active) tr.className = "pending";
    tr.innerHTML = `<td>${p.name}</td><td>${p.unit}</td><td class="num">${p.lo}</td><td class="num">${p.hi}</td>` +
      `<td class="num cur">${p.active}</td><td class="num pend">${p.value !== p.active ? p.value : ""}</td>`;
    const tdIn = document.createElement("td"), tdBtn = document.createElement("td");
    if (!p.command) {
      const input = document.createElement("input"); input.type = "number"; input.step = "any";
      input.min = p.lo; input.max = p.hi; input.value = p.value; input.className = "edit";
      const btn = document.createElement("button"); btn.textContent = "apply"; btn.className = "apply";
      btn.addEventListener("click", async () => {
        const v = Number(input.value);
        if (!Number.isFinite(v) || v < p.lo || v > p.hi || input.value.trim() === "") {
          input.classList.add("bad");
          $("last-action").textContent = `set ${p.name}: ${input.value} outside [${p.lo}, ${p.hi}] (not sent)`;
          return;
        }
        input.classList.remove("bad");
        const res = await act("set", {name: p.name, value: v});
        if (res.ok) setTimeout(loadParams, 100);
      });
      tdIn.appendChild(input); tdBtn.appendChild(btn);
    } else tdIn.textContent = "operator command (buttons, stick)";
    tr.appendChild(tdIn); tr.appendChild(tdBtn); body.appendChild(tr);
  }
}

// ---- wiring --------------------------------------------------------------------------------
$("disarm").addEventListener("click", disarm);
$("btn-disarm").addEventListener("click", disarm);
$("arm").addEventListener("click", () => { $("confirm").hidden = false; $("confirm-arm").focus(); });
$("confirm-cancel").addEventListener("click", () => { $("confirm").hidden = true; });
$("confirm-arm").addEventListener("click", () => { $("confirm").hidden = true; act("arm"); });
$("ack").addEventListener("click", () => act("ack"));
$("reset").addEventListener("click", () => act("reset"));
$("ctrl-on").addEventListener("click", () => act("ctrl", {on: true}));
$("ctrl-off").addEventListener("click", () => act("ctrl", {on: false}));
$("gla-on").addEventListener("click", () => act("gla", {on: true}));
$("gla-off").addEventListener("click", () => act("gla", {on: false}));
$("rec-start").addEventListener("click", () => act("record_start", {name: $("rec-name").value}));
$("rec-stop").addEventListener("click", () => act("record_stop"));
for (const b of document.querySelectorAll(".scn")) b.addEventListener("click", () => act("scenario", {number: Number(b.dataset.n)}));
$("params-refresh").addEventListener("click", loadParams);

(async function start() {
  info = await (await fetch("/api/info")).json();
  stickLimit = info.stick_limit_rad_s;
  slider.min = -stickLimit * DEG; slider.max = stickLimit * DEG;
  $("target").textContent = "target " + info.target;
  $("names").innerHTML = info.measurements.map((m) => `<option value="${m.name}">`).join("");
  if (!TOKEN) $("readonly").hidden = false;
  buildCharts(); drawPfd(); connect(); loadParams();
})();
