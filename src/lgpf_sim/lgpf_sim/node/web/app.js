// The LGPF live view: draws the state the server pushes on /ws and sends typed prompts back.
"use strict";
const arena = document.getElementById("arena");
const ctx = arena.getContext("2d");
const answer = document.getElementById("prompt-answer");
const link = document.getElementById("link");
let socket = null;

function showAnswer(state, text) {
  answer.dataset.state = state;
  answer.textContent = text;
}

// One frame: each kind of thing (goals, free robots, colliding robots, collision lines) is one path,
// stroked or filled once, so a thousand robots cost a thousand arcs and four draw calls.
function circles(points, px, radius) {
  ctx.beginPath();
  for (const [x, y] of points) {
    const [cx, cy] = px(x, y);
    ctx.moveTo(cx + radius, cy);
    ctx.arc(cx, cy, radius, 0, 2 * Math.PI);
  }
}

function draw(s) {
  const hw = s.arena.half_width, r = s.arena.radius, margin = 10;
  const scale = (arena.width - 2 * margin) / (2 * hw);
  const px = (x, y) => [margin + (x + hw) * scale, margin + (hw - y) * scale];
  ctx.clearRect(0, 0, arena.width, arena.height);
  ctx.strokeStyle = "#888";
  ctx.strokeRect(margin, margin, 2 * hw * scale, 2 * hw * scale);
  ctx.lineWidth = Math.min(2, Math.max(0.5, 0.3 * r * scale));
  ctx.strokeStyle = "#149628";
  circles(s.goals, px, r * scale);
  ctx.stroke();
  const hit = new Set(s.collisions.flat());
  const free = [], colliding = [];
  s.robots.forEach((p, i) => { if (p !== null) (hit.has(i) ? colliding : free).push(p); });
  ctx.fillStyle = "#285adc";
  circles(free, px, r * scale);
  ctx.fill();
  ctx.fillStyle = "#dc1e1e";
  circles(colliding, px, r * scale);
  ctx.fill();
  const drawn = free.length + colliding.length;
  ctx.strokeStyle = "#dc1e1e";
  ctx.beginPath();
  for (const [i, j] of s.collisions) {
    const [ax, ay] = px(...s.robots[i]), [bx, by] = px(...s.robots[j]);
    ctx.moveTo(ax, ay); ctx.lineTo(bx, by);
  }
  ctx.stroke();
  arena.dataset.robotsDrawn = drawn;
  arena.dataset.goalsDrawn = s.goals.length;
  arena.dataset.collisionsDrawn = s.collisions.length;
}

let chartDrawn = 0;
function chart(s) {
  // plotly is loaded after the page (defer) and redrawn at most once a second: the arena is the live part
  if (typeof Plotly === "undefined" || performance.now() - chartDrawn < 1000) return;
  chartDrawn = performance.now();
  const sets = new Map();
  for (const [t, c, k] of s.history) {
    const label = s.labels[k];
    if (!sets.has(k)) sets.set(k, { x: [], y: [], mode: "lines", name: label ? `${k}: ${label}` : `goal set ${k}` });
    sets.get(k).x.push(t); sets.get(k).y.push(c);
  }
  // plotly.js 2+ takes an axis title as { text }; a bare string is ignored
  const layout = { margin: { l: 50, r: 10, t: 10, b: 40 }, yaxis: { range: [0, 1.02], title: { text: "completion" } },
                   xaxis: { title: { text: "s since the view started" } }, showlegend: true,
                   legend: { orientation: "h", y: -0.3 } };
  Plotly.react("chart", [...sets.values()], layout, { displayModeBar: false, staticPlot: true });
}

function health(s) {
  const body = document.querySelector("#health tbody");
  body.replaceChildren(...Object.entries(s.health).map(([name, h]) => {
    const tr = document.createElement("tr");
    for (const [text, cls] of [[name, ""], [h.level, h.level], [h.message, ""]]) {
      const td = document.createElement("td");
      td.textContent = text; if (cls) td.className = cls; tr.appendChild(td);
    }
    tr.dataset.node = name; tr.dataset.level = h.level;
    return tr;
  }));
}

function render(s) {
  draw(s);
  document.getElementById("completion").textContent = s.completion === null ? "n/a" : s.completion.toFixed(2);
  document.getElementById("completion").dataset.value = s.completion === null ? "" : s.completion;
  const c = s.chain;
  document.getElementById("chain").textContent = c.shapes ? `shape ${c.shape} of ${c.shapes}: ${c.message}` : c.message;
  const shape = document.getElementById("shape");
  shape.textContent = s.label === null ? "none yet" : `"${s.label}" (goal set ${s.goal_sets})`;
  shape.dataset.label = s.label === null ? "" : s.label;
  const refusal = document.getElementById("refusal");
  refusal.textContent = s.refusal === null ? "none" : `"${s.refusal.prompt}": ${s.refusal.error}`;
  refusal.dataset.prompt = s.refusal === null ? "" : s.refusal.prompt;
  document.getElementById("robot-count").textContent = s.robots.filter(p => p !== null).length;
  document.getElementById("collisions").textContent = s.collisions.length;
  chart(s);
  health(s);
}

function connect() {
  socket = new WebSocket(`ws://${location.host}/ws`);
  socket.onopen = () => { link.textContent = "live"; link.className = "badge live"; };
  socket.onclose = () => { link.textContent = "disconnected; retrying"; link.className = "badge"; setTimeout(connect, 1000); };
  socket.onmessage = (event) => {
    const m = JSON.parse(event.data);
    if (m.type === "state") render(m);
    else if (m.type === "prompt_sent") showAnswer("sent", `sent: "${m.prompt}"; synthesizing…`);
    else if (m.type === "prompt_accepted") showAnswer("accepted", `"${m.prompt}": ${m.message}`);
    else if (m.type === "prompt_error") showAnswer("error", `refused: ${m.error}`);
  };
}

document.getElementById("prompt-form").addEventListener("submit", (event) => {
  event.preventDefault();
  const text = document.getElementById("prompt").value;
  if (!socket || socket.readyState !== WebSocket.OPEN) { showAnswer("error", "not connected to the view's server"); return; }
  socket.send(JSON.stringify({ prompt: text }));
});
connect();
