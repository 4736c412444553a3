// A session on screen: the robot's move and the prompt, the known buttons, the belief (with
// "I can't tell yet" and the first-answers notice), the history and the reused words.

import { api, sessionPath } from "./api.js";
import { MEANING_COLOURS } from "./colours.js";
import { $, showError } from "./dom.js";
import { describeState, drawPlot, drawState } from "./drawing.js";
import { CONFIDENT, app, nameOf } from "./state.js";

export const BUTTON_LABELS = { correct: "Correct", wrong: "Wrong", left: "Left", right: "Right", grasp: "Grasp", release: "Release" };
const DID = { left: "moved left", right: "moved right", grasp: "grasped", release: "released" };
const TRIED = {
  left: "tried to move left, but could not go further",
  right: "tried to move right, but could not go further",
  grasp: "tried to grasp, but there was nothing it could take",
  release: "tried to release, but had nothing to put down (or the stack was full)",
};
// Until the robot can read the words, a session taught with words looks still: say why.
const EARLY_ANSWERS = 10;
const pct = (p, digits = 0) => `${(p * 100).toFixed(digits)}%`;

/** Redraws everything that comes from the Session JSON; `onAnswer({button})` for the buttons. */
export function render(onAnswer) {
  const s = app.session;
  $("session-title").hidden = false;
  $("session-name").textContent = s.name;
  const modality = { words: "words only", buttons: "buttons only", both: "words and buttons" }[s.modality];
  $("session-mode").textContent = `${s.frame} · ${modality}${s.reused_from ? ` · words of ${nameOf(s.reused_from)}` : ""}`;
  const failed = s.previous_state.index === s.state.index;
  $("did-action").textContent = failed ? TRIED[s.action] : DID[s.action];
  $("prompt-text").textContent = s.frame === "feedback"
    ? "Was that right for your task? Answer with your word for “correct” or for “wrong”."
    : "What should it do next for your task? Answer with your word for left, right, grasp or release.";
  $("step-count").textContent = String(s.step);
  $("undo").disabled = app.busy || s.step === 0;
  renderButtons(onAnswer);
  renderBelief();
}

function renderButtons(onAnswer) {
  const box = $("buttons");
  box.replaceChildren();
  for (const name of app.session.buttons) {
    const b = document.createElement("button");
    b.type = "button";
    b.textContent = BUTTON_LABELS[name] || name;
    b.className = `known known-${name}`;
    b.dataset.button = name;
    b.disabled = app.busy;
    b.addEventListener("click", () => onAnswer({ button: name }));
    box.appendChild(b);
  }
  box.hidden = app.session.buttons.length === 0;
}

/** "I can't tell yet": the learner's mass on no task (`belief.unknown`), and, while the words
 * are still unknown, what the robot is doing. */
function renderFirstAnswers() {
  const s = app.session;
  const unknown = typeof s.belief.unknown === "number" ? s.belief.unknown : null;
  const line = $("unknown");
  line.hidden = unknown === null;
  if (unknown !== null) {
    line.dataset.value = String(unknown);
    $("unknown-text").textContent = `I can't tell yet: ${pct(unknown)}`;
    $("unknown-bar").style.width = `${Math.max(0, Math.min(100, unknown * 100))}%`;
  }
  const early = s.words && !s.reused_from && s.belief.confidence < 0.5
    && (s.step < EARLY_ANSWERS || (unknown !== null && unknown > 0.5));
  $("first-answers").hidden = !early;
  if (early) {
    $("first-answers-text").textContent = s.step < EARLY_ANSWERS
      ? `Learning what your words mean — keep answering; about ${EARLY_ANSWERS} answers (${s.step} so far).`
      : "Still learning what your words mean — keep answering, the same word for the same meaning.";
  }
}

/** When the answers stop moving the belief: say which goals the robot cannot tell apart yet,
 * rather than asking the same question again (`belief.torn`, issue 21). */
function renderTorn() {
  const torn = app.session.belief.torn || [];
  $("torn").hidden = torn.length < 2;
  if (torn.length < 2) return;
  const names = torn.map(({ goal }) => `“${describeState(goal)}”`);
  const more = (app.session.belief.torn_count || torn.length) - torn.length;
  const list = names.slice(0, -1).join(", ") + " or " + names[names.length - 1]
    + (more > 0 ? ` (and ${more} more)` : "");
  $("torn-text").textContent = `I cannot tell these goals apart yet: ${list}. My next moves try `
    + "to separate them — keep answering as before.";
}

/** What the robot believes of the teacher (`belief.reliability`): the share of their answers
 * that agree with each other (with the task it believes), once that is more than its prior. */
function renderReliability() {
  const r = app.session.belief.reliability;
  const line = $("reliability");
  line.hidden = !r;
  if (!r) return;
  line.dataset.value = String(r.agreement);
  line.dataset.shown = String(r.shown);
  line.textContent = r.shown
    ? `Your answers agree with each other ${pct(r.agreement)} of the time.`
    : "How often your answers agree with each other: not known yet.";
  line.title = "The share of your answers that fit the task the robot believes. "
    + "The answers that do not are marked in the history.";
}

function renderBelief() {
  const s = app.session;
  const list = $("belief");
  list.replaceChildren();
  s.belief.top.forEach(({ goal, p }, i) => {
    const li = document.createElement("li");
    li.className = "goal";
    li.dataset.goal = goal.index;
    li.dataset.p = p;  // full precision, for scripts: early on every shown value reads 0.16 %
    if (s.secret_goal && goal.index === s.secret_goal.index) li.classList.add("secret");
    li.appendChild(drawState(goal, { width: 72 }));
    const info = document.createElement("div");
    info.className = "goal-info";
    const bar = document.createElement("div");
    bar.className = "bar";
    const fill = document.createElement("div");
    fill.style.width = `${Math.max(1, p * 100)}%`;
    bar.appendChild(fill);
    const text = document.createElement("span");
    text.className = "p";
    // Early on every goal is near 1/624 = 0.16 %: two decimals there show the belief moving.
    text.textContent = pct(p, p < 0.01 ? 2 : p < 0.1 ? 1 : 0);
    const words = document.createElement("span");
    words.className = "small muted";
    words.textContent = (i === 0 ? "most likely: " : "") + describeState(goal)
      + (li.classList.contains("secret") ? " — your secret goal" : "");
    info.append(bar, text, words);
    li.appendChild(info);
    list.appendChild(li);
  });
  const c = s.belief.confidence;
  const secret = s.secret_p !== null && s.secret_p !== undefined ? ` · your secret goal: ${pct(s.secret_p)}` : "";
  $("confidence").textContent = `Confidence ${pct(c)}${secret}`;
  $("confidence").dataset.value = String(c);
  $("confident").hidden = !(c > CONFIDENT);
  renderFirstAnswers();
  renderReliability();
  renderTorn();
  const width = Math.max(240, Math.round($("plot").clientWidth || 400));
  $("plot").replaceChildren(drawPlot(s.belief_history || [], { width, height: 96 }));
  $("secret-legend").hidden = !s.secret_goal;
}

export async function loadSteps() {
  const s = app.session;
  const steps = await api("GET", sessionPath(s.id, "/steps"));
  if (!app.session || app.session.id !== s.id) return;
  app.steps = steps;
  const body = $("history").querySelector("tbody");
  body.replaceChildren();
  for (const step of [...steps].reverse()) {
    const tr = document.createElement("tr");
    tr.dataset.step = String(step.n);
    const failed = step.previous_state.index === step.state.index;
    for (const text of [String(step.n + 1), failed ? `${step.action} (failed)` : step.action]) {
      const td = document.createElement("td");
      td.textContent = text;
      tr.appendChild(td);
    }
    const rec = document.createElement("td");
    if (step.has_audio) rec.appendChild(playButton(step.audio_url, `Play your word of step ${step.n + 1}`));
    else rec.textContent = "—";
    tr.appendChild(rec);
    const button = document.createElement("td");
    button.textContent = step.button ? BUTTON_LABELS[step.button] || step.button : "—";
    tr.appendChild(button);
    const meaning = document.createElement("td");
    // A button pressed alone is known, not guessed; the robot's doubt is of the teacher (the flag).
    meaning.appendChild(step.known ? meaningChip(step.meaning, undefined, " (button)")
      : meaningChip(step.meaning, step.meaning_p[step.meaning]));
    if (step.flagged) meaning.appendChild(mistakeFlag(step, step.n === steps.length - 1));
    tr.classList.toggle("flagged", Boolean(step.flagged));
    tr.appendChild(meaning);
    body.appendChild(tr);
  }
  if (steps.length === 0) {
    const tr = document.createElement("tr");
    const td = document.createElement("td");
    td.colSpan = 5;
    td.className = "muted";
    td.textContent = "No answers yet. Watch the robot's move, then answer it.";
    tr.appendChild(td);
    body.appendChild(tr);
  }
}

function meaningChip(meaning, p, suffix = "") {
  const chip = document.createElement("span");
  chip.className = "chip";
  chip.dataset.meaning = meaning;
  chip.style.setProperty("--c", MEANING_COLOURS[meaning] || "#555");
  chip.textContent = (p === undefined ? meaning : `${meaning} ${pct(p)}`) + suffix;
  return chip;
}

/** "The robot thinks this answer was a mistake": the latest answer gets an undo of its own. */
function mistakeFlag(step, latest) {
  const flag = document.createElement("div");
  flag.className = "flag small";
  flag.dataset.testid = "mistake-flag";
  flag.textContent = `The robot thinks this answer was a mistake (${pct(step.mistake)}).`;
  if (latest) {
    const b = document.createElement("button");
    b.type = "button";
    b.textContent = "Undo it";
    b.setAttribute("aria-label", `Undo your answer to step ${step.n + 1}`);
    b.addEventListener("click", () => $("undo").click());
    flag.appendChild(b);
  } else {
    flag.append(" Undo withdraws answers from the latest back.");
  }
  return flag;
}

let player = null;
function playButton(url, label) {
  const b = document.createElement("button");
  b.type = "button";
  b.className = "play";
  b.textContent = "▶ play";
  b.setAttribute("aria-label", label);
  b.dataset.audio = url;
  b.addEventListener("click", () => {
    if (player) player.pause();
    player = new Audio(url);
    player.play().catch((e) => showError(`The recording could not be played: ${e.message}`));
  });
  return b;
}

export async function loadReused() {
  const box = $("reused");
  const s = app.session;
  box.replaceChildren();
  box.hidden = !s.reused_from;
  if (!s.reused_from) return;
  const head = document.createElement("p");
  head.innerHTML = "<b>Words reused</b> from session <span></span> — what the robot thinks each means:";
  head.querySelector("span").textContent = `“${nameOf(s.reused_from)}”`;
  box.appendChild(head);
  let steps;
  try {
    steps = await api("GET", sessionPath(s.reused_from, "/steps"));
  } catch (e) {
    const p = document.createElement("p");
    p.className = "small muted";
    p.textContent = e.status === 404 ? "That session was deleted; its learnt words still live in this one."
      : `Its words could not be listed: ${e.message}`;
    box.appendChild(p);
    return;
  }
  const byMeaning = new Map();
  for (const step of steps) {
    if (!step.has_audio) continue;
    if (!byMeaning.has(step.meaning)) byMeaning.set(step.meaning, []);
    byMeaning.get(step.meaning).push(step);
  }
  const list = document.createElement("ul");
  list.className = "reused-list";
  list.dataset.testid = "reused-meanings";
  for (const [meaning, group] of byMeaning) {
    const li = document.createElement("li");
    li.dataset.meaning = meaning;
    li.appendChild(meaningChip(meaning));
    const count = document.createElement("span");
    count.className = "small muted";
    count.textContent = ` ${group.length} recording${group.length === 1 ? "" : "s"}: `;
    li.appendChild(count);
    for (const step of group.slice(0, 4)) li.appendChild(playButton(step.audio_url, `Play a word meaning ${meaning}`));
    list.appendChild(li);
  }
  if (byMeaning.size === 0) {
    const li = document.createElement("li");
    li.textContent = "That session has no recordings.";
    list.appendChild(li);
  }
  box.appendChild(list);
}
