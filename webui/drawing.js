// Small SVG drawings: an arrangement of the table (four positions, stacks, the arm) and the
// plot of the belief over steps.

import { CUBE_FILL, PLOT_COLOURS, SCENE_COLOURS } from "./colours.js";

const SVG = "http://www.w3.org/2000/svg";

function el(name, attrs = {}, parent = null) {
  const node = document.createElementNS(SVG, name);
  for (const [k, v] of Object.entries(attrs)) node.setAttribute(k, v);
  if (parent) parent.appendChild(node);
  return node;
}

/** In words, e.g. "arm at 2 holding red; 1: blue on green; 3: -". */
export function describeState(state) {
  const piles = state.stacks
    .map((s, i) => (s.length ? `${i + 1}: ${s.length === 2 ? `${s[1]} on ${s[0]}` : s[0]}` : null))
    .filter(Boolean);
  const hand = state.held ? `, holding ${state.held}` : "";
  return `arm at ${state.arm + 1}${hand}; ${piles.length ? piles.join("; ") : "no cubes on the table"}`;
}

/** An SVG drawing of a state: 4 columns, stacks bottom-up, the gripper over the arm position. */
export function drawState(state, { width = 96 } = {}) {
  const cube = 14;
  const gap = 24;
  const W = 4 * gap + 4;
  const H = 64;
  const svg = el("svg", { viewBox: `0 0 ${W} ${H}`, width, height: (width * H) / W, role: "img" });
  el("title", {}, svg).textContent = describeState(state);
  const floor = H - 6;
  el("rect", { x: 0, y: floor, width: W, height: 4, fill: SCENE_COLOURS.table, rx: 1 }, svg);
  state.stacks.forEach((stack, p) => {
    const x = 2 + p * gap + (gap - cube) / 2;
    el("rect", { x: x - 2, y: floor - 1, width: cube + 4, height: 1.5, fill: SCENE_COLOURS.spot }, svg);
    stack.forEach((colour, level) => {
      el("rect", {
        x, y: floor - (level + 1) * cube, width: cube, height: cube - 1,
        fill: CUBE_FILL[colour], rx: 2, "data-cube": colour,
      }, svg);
    });
  });
  // The gripper: a bracket above the arm's position, the held cube inside it.
  const ax = 2 + state.arm * gap + gap / 2;
  el("path", {
    d: `M${ax - 9} 14 V8 H${ax + 9} V14 M${ax} 8 V1`,
    stroke: SCENE_COLOURS.dark, "stroke-width": 2, fill: "none",
  }, svg);
  if (state.held) {
    el("rect", { x: ax - cube / 2, y: 9, width: cube, height: cube - 1, fill: CUBE_FILL[state.held], rx: 2, "data-cube": state.held }, svg);
  }
  return svg;
}

/** A line plot of the top probability (and the secret goal's) over the answered steps. */
export function drawPlot(points, { width = 300, height = 110, threshold = 0.9 } = {}) {
  const pad = { l: 30, r: 8, t: 8, b: 20 };
  const svg = el("svg", { viewBox: `0 0 ${width} ${height}`, width, height, role: "img" });
  el("title", {}, svg).textContent = "Probability of the most likely goal over steps";
  const n = Math.max(1, points.length);
  const X = (i) => pad.l + ((width - pad.l - pad.r) * i) / Math.max(1, n);
  const Y = (p) => pad.t + (height - pad.t - pad.b) * (1 - p);
  for (const p of [0, 0.5, 1]) {
    el("line", { x1: pad.l, x2: width - pad.r, y1: Y(p), y2: Y(p), stroke: "#ddd" }, svg);
    const t = el("text", { x: pad.l - 4, y: Y(p) + 3, "text-anchor": "end", "font-size": 9, fill: "#666" }, svg);
    t.textContent = `${p * 100}%`;
  }
  el("line", {
    x1: pad.l, x2: width - pad.r, y1: Y(threshold), y2: Y(threshold),
    stroke: PLOT_COLOURS.threshold, "stroke-dasharray": "3 3",
  }, svg);
  const label = el("text", { x: width - pad.r, y: height - 6, "text-anchor": "end", "font-size": 9, fill: "#666" }, svg);
  label.textContent = `steps answered: ${points.length}`;
  const line = (key, colour, dash) => {
    const pts = [[0, null]].concat(points.map((pt) => [pt.step, pt[key]])).filter(([, v]) => v !== null && v !== undefined);
    if (pts.length === 0) return;
    el("polyline", {
      points: pts.map(([s, v]) => `${X(s)},${Y(v)}`).join(" "),
      fill: "none", stroke: colour, "stroke-width": 2, "stroke-dasharray": dash || "none",
      "data-series": key,
    }, svg);
  };
  line("confidence", PLOT_COLOURS.confidence);
  line("secret_p", PLOT_COLOURS.secret, "5 3");
  return svg;
}
