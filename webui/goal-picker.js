// The secret goal picker: a drawing of the table with cubes you place. Choose a cube, then a
// position (or the hand); then where the arm ends. The line below says the goal in words.

import { CUBE_FILL } from "./colours.js";
import { $ } from "./dom.js";
import { describeState } from "./drawing.js";

const picker = { selected: "red", arm: 0, held: null, stacks: [["red"], ["green"], ["blue"], []] };
let colours = [];

export function setUpPicker(cubeColours) {
  colours = cubeColours;
  renderPicker();
}

function renderPicker() {
  const palette = $("palette");
  palette.replaceChildren();
  for (const c of colours) {
    const b = document.createElement("button");
    b.type = "button";
    b.className = `cube-pick ${picker.selected === c ? "selected" : ""}`;
    b.style.setProperty("--c", CUBE_FILL[c]);
    b.textContent = c;
    b.setAttribute("aria-pressed", String(picker.selected === c));
    b.addEventListener("click", () => { picker.selected = c; renderPicker(); });
    palette.appendChild(b);
  }
  const grid = $("picker-grid");
  grid.replaceChildren();
  for (let p = 0; p < 4; p++) {
    const col = document.createElement("div");
    col.className = "pcol";
    const arm = document.createElement("button");
    arm.type = "button";
    arm.className = `parm ${picker.arm === p ? "here" : ""}`;
    arm.textContent = picker.arm === p ? (picker.held ? `arm, holding ${picker.held}` : "arm here") : "arm";
    arm.setAttribute("aria-label", `Put the arm at position ${p + 1}`);
    arm.addEventListener("click", () => { picker.arm = p; renderPicker(); });
    const hand = document.createElement("button");
    hand.type = "button";
    hand.className = "phand";
    hand.textContent = "in the hand";
    hand.setAttribute("aria-label", `Put the ${picker.selected} cube in the hand, over position ${p + 1}`);
    hand.addEventListener("click", () => { place(picker.selected, "hand"); picker.arm = p; renderPicker(); });
    const stack = document.createElement("button");
    stack.type = "button";
    stack.className = "pstack";
    stack.setAttribute("aria-label", `Put the ${picker.selected} cube on position ${p + 1} (now: ${picker.stacks[p].join(" then ") || "empty"})`);
    for (const c of [...picker.stacks[p]].reverse()) {
      const cube = document.createElement("span");
      cube.className = "pcube";
      cube.style.background = CUBE_FILL[c];
      stack.appendChild(cube);
    }
    const label = document.createElement("span");
    label.className = "plabel";
    label.textContent = String(p + 1);
    stack.appendChild(label);
    stack.addEventListener("click", () => { place(picker.selected, p); renderPicker(); });
    col.append(arm, hand, stack);
    grid.appendChild(col);
  }
  $("picker-preview").replaceChildren(document.createTextNode(`Your goal: ${describeState(pickerState())}`));
}

function place(colour, where) {
  for (const s of picker.stacks) {
    const i = s.indexOf(colour);
    if (i >= 0) s.splice(i, 1);
  }
  if (picker.held === colour) picker.held = null;
  if (where === "hand") {
    if (picker.held) picker.stacks.find((s) => s.length < 2).push(picker.held);
    picker.held = colour;
  } else if (picker.stacks[where].length < 2) {
    picker.stacks[where].push(colour);
  } else {
    // Full: the new cube goes on the bottom cube, the top one moves to the first free place.
    const top = picker.stacks[where].pop();
    picker.stacks[where].push(colour);
    picker.stacks.find((s) => s.length < 2).push(top);
  }
}

export function pickerState() {
  return { arm: picker.arm, held: picker.held, stacks: picker.stacks.map((s) => [...s]) };
}
