// The secret goal picker: a drawing of the table with cubes you place. Choose a cube, then a
// position (or the hand); then where the arm ends. Each click says what it did, and the line
// below says the whole goal in words.

import { CUBE_FILL } from "./colours.js";
import { $ } from "./dom.js";
import { describeState } from "./drawing.js";

const picker = { selected: "red", arm: 0, held: null, stacks: [["red"], ["green"], ["blue"], []], said: "" };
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
    arm.addEventListener("click", () => { picker.arm = p; picker.said = `The arm ends over position ${p + 1}.`; renderPicker(); });
    const hand = document.createElement("button");
    hand.type = "button";
    hand.className = "phand";
    hand.textContent = "in the hand";
    hand.setAttribute("aria-label", `Put the ${picker.selected} cube in the hand, over position ${p + 1}`);
    hand.addEventListener("click", () => {
      place(picker.selected, "hand");
      picker.arm = p;
      picker.said = `The arm holds ${picker.selected}, over position ${p + 1}.`;
      renderPicker();
    });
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
    stack.addEventListener("click", () => { picker.said = place(picker.selected, p); renderPicker(); });
    col.append(arm, hand, stack);
    grid.appendChild(col);
  }
  $("picker-preview").replaceChildren(document.createTextNode(`Your goal: ${describeState(pickerState())}`));
  $("picker-said").textContent = picker.said;
}

/** Moves a cube; returns what happened, in a sentence (a full stack pushes its top cube on). */
function place(colour, where) {
  for (const s of picker.stacks) {
    const i = s.indexOf(colour);
    if (i >= 0) s.splice(i, 1);
  }
  if (picker.held === colour) picker.held = null;
  if (where === "hand") {
    if (picker.held) picker.stacks.find((s) => s.length < 2).push(picker.held);
    picker.held = colour;
    return "";
  }
  const stack = picker.stacks[where];
  if (stack.length < 2) {
    stack.push(colour);
    return `${cap(colour)} is now on position ${where + 1}${stack.length === 2 ? `, on ${stack[0]}` : ""}.`;
  }
  // Full: the new cube goes on the bottom cube, the top one moves to the first free place.
  const top = stack.pop();
  stack.push(colour);
  const free = picker.stacks.findIndex((s) => s.length < 2);
  picker.stacks[free].push(top);
  return `${cap(colour)} is now on position ${where + 1}, on ${stack[0]}; ${top} moved to position ${free + 1}.`;
}

const cap = (word) => word.charAt(0).toUpperCase() + word.slice(1);

export function pickerState() {
  return { arm: picker.arm, held: picker.held, stacks: picker.stacks.map((s) => [...s]) };
}
