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
// The prompt follows the frame the robot reads you in; while it is working that out
// (frame "auto", issue 24), it asks for either way of teaching.
const PROMPTS = {
  feedback: "Was that right for your task? Answer with your word for “correct” or for “wrong”.",
  guidance: "What should it do next for your task? Answer with your word for left, right, grasp or release.",
  open: "Say whether that was right, or what it should do next (left, right, grasp, release) — in your own words, one way throughout.",
};
const WAYS = {
  feedback: "give feedback — you say whether each move was right",
  guidance: "give guidance — you say what it should do next",
};

/** The frame the robot reads the teacher in: the known one, or the one it has settled on
 * (`belief.settled_frame`); null while it is still working it out. */
export function readingFrame(s) {
  if (s.belief && s.belief.settled_frame !== undefined) return s.belief.settled_frame;
  return s.frame === "auto" ? null : s.frame;
}

/** The session's frame as the page names it (a session list's summary has no belief). */
export function frameLabel(s) {
  if (s.frame !== "auto") return s.frame;
  if (!s.belief) return "the robot works out how you teach";
  const settled = readingFrame(s);
  return settled ? `${settled} (worked out)` : "working out how you teach";
}

/** Redraws everything that comes from the Session JSON; `onAnswer({button})` for the buttons. */
export function render(onAnswer) {
  const s = app.session;
  $("session-title").hidden = false;
  $("session-name").textContent = s.name;
  const modality = { words: "words only", buttons: "buttons only", both: "words and buttons" }[s.modality];
  $("session-mode").textContent = `${frameLabel(s)} · ${modality}${s.reused_from ? ` · words of ${nameOf(s.reused_from)}` : ""}`;
  const failed = s.previous_state.index === s.state.index;
  $("did-action").textContent = failed ? TRIED[s.action] : DID[s.action];
  $("prompt-text").textContent = PROMPTS[readingFrame(s) || "open"];
  $("step-count").textContent = String(s.step);
  $("undo").disabled = app.busy || s.step === 0;
  renderButtons(onAnswer);
  renderBelief();
}

/** The buttons to show: the session's; with the frame inferred, once settled, only that frame's
 * (while it is open, every frame's: a press tells the robot the frame at once, Eq. 6). */
function shownButtons(s) {
  const settled = readingFrame(s);
  const own = s.frame === "auto" && settled && app.config ? app.config.frames[settled] : null;
  return own ? s.buttons.filter((b) => own.includes(b)) : s.buttons;
}

function renderButtons(onAnswer) {
  const box = $("buttons");
  box.replaceChildren();
  const names = shownButtons(app.session);
  for (const name of names) {
    const b = document.createElement("button");
    b.type = "button";
    b.textContent = BUTTON_LABELS[name] || name;
    b.className = `known known-${name}`;
    b.dataset.button = name;
    b.disabled = app.busy;
    b.addEventListener("click", () => onAnswer({ button: name }));
    box.appendChild(b);
  }
  box.hidden = names.length === 0;
  box.classList.toggle("many", names.length > 4);  // both frames': three a row on a phone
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
 * rather than asking the same question again (`belief.torn`, issue 21). The message goes into
 * a live region that is always there (a region that appears with its text is not announced by
 * every screen reader), and only when it says something new: once, not after every answer. */
function renderTorn() {
  const torn = app.session.belief.torn || [];
  let text = "";
  if (torn.length >= 2) {
    const names = torn.map(({ goal }) => `“${describeState(goal)}”`);
    const more = (app.session.belief.torn_count || torn.length) - torn.length;
    const list = names.slice(0, -1).join(", ") + " or " + names[names.length - 1]
      + (more > 0 ? ` (and ${more} more)` : "");
    text = `I cannot tell these goals apart yet: ${list}. My next moves try `
      + "to separate them — keep answering as before.";
  }
  const region = $("torn");
  if (region.textContent === text) return;
  if (!text) {
    region.replaceChildren();
    return;
  }
  const notice = document.createElement("p");
  notice.className = "notice";
  notice.id = "torn-text";
  notice.textContent = text;
  region.replaceChildren(notice);
}

/** With the frame inferred: which way the robot thinks you teach and how sure it is
 * (`belief.frames`, q(frame)); hidden for a session whose frame is known. The sentence is a
 * live region changed only when the robot's view changes (open, leaning, settled), so a screen
 * reader says it then, not after every answer; the figures beside it are not announced. */
function renderFrame() {
  const s = app.session;
  const box = $("frame-belief");
  box.hidden = s.frame !== "auto";
  if (box.hidden) return;
  const frames = Object.entries(s.belief.frames || {}).sort((a, b) => b[1] - a[1]);
  const [top, p] = frames[0] || [null, 0];
  const settled = readingFrame(s);
  box.dataset.frame = top || "";
  box.dataset.p = String(p);
  box.dataset.settled = settled || "";
  const sure = `(${pct(p, p > 0.99 && p < 0.9995 ? 1 : 0)} sure)`;
  let text;
  let figures = sure;
  if (settled) {
    text = `The robot is sure you ${WAYS[settled]}; it reads your answers that way.`;
  } else if (!top || p < 0.6) {
    text = "The robot cannot tell yet whether you say if a move was right or what it should do next.";
    figures = frames.length ? `(${frames.map(([name, q]) => `${name} ${pct(q)}`).join(", ")})` : "";
  } else {
    text = `The robot thinks you ${WAYS[top]}; not settled yet.`;
  }
  if ($("frame-belief-text").textContent !== text) $("frame-belief-text").textContent = text;
  $("frame-belief-sure").textContent = figures;
  $("frame-bar").style.width = `${Math.max(0, Math.min(100, p * 100))}%`;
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
  renderFrame();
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
