// The teaching page: start or resume a session, answer the robot by voice or with the known
// buttons, and watch what it believes. Talks to the HTTP API only (see /docs).

import { MIN_SECONDS, Recorder, microphoneProblem, probeMicrophone } from "./audio.js";
import { CUBE_FILL, describeState, drawPlot, drawState } from "./drawing.js";

const $ = (id) => document.getElementById(id);
const CONFIDENT = 0.9;
const MEANING_COLOURS = {
  correct: "#1a9850", wrong: "#d73027",
  left: "#7b3294", right: "#0f8b8d", grasp: "#e08a1e", release: "#316ecd",
};
const BUTTON_LABELS = { correct: "Correct", wrong: "Wrong", left: "Left", right: "Right", grasp: "Grasp", release: "Release" };
const DID = { left: "moved left", right: "moved right", grasp: "grasped", release: "released" };
const TRIED = {
  left: "tried to move left, but could not go further",
  right: "tried to move right, but could not go further",
  grasp: "tried to grasp, but there was nothing it could take",
  release: "tried to release, but had nothing to put down (or the stack was full)",
};

const app = {
  config: null,
  session: null,
  steps: [],
  micProblem: null,
  busy: false,
  recorder: null,
  recording: false,
  pressing: false,
  sessions: [],
};

// ---------------------------------------------------------------------------------------------
// Talking to the server. Every failure becomes a sentence in the page.

class ApiError extends Error {
  constructor(status, detail) {
    super(detail);
    this.status = status;
  }
}

async function api(method, path, body) {
  const init = { method, headers: {} };
  if (body instanceof FormData) {
    init.body = body;
  } else if (body !== undefined) {
    init.body = JSON.stringify(body);
    init.headers["Content-Type"] = "application/json";
  }
  let response;
  try {
    response = await fetch(path, init);
  } catch (e) {
    throw new ApiError(0, "The Parlance server does not answer. Is `parlance serve` still running?");
  }
  if (response.status === 204) return null;
  const text = await response.text();
  let data = null;
  try {
    data = text ? JSON.parse(text) : null;
  } catch (e) {
    data = null;
  }
  if (!response.ok) {
    const detail = data && typeof data.detail === "string" ? data.detail
      : `The server answered ${response.status} ${response.statusText}${text && !data ? `: ${text.slice(0, 200)}` : ""}.`;
    throw new ApiError(response.status, detail);
  }
  return data;
}

function showError(message) {
  $("error-text").textContent = message;
  $("error").hidden = false;
}

function clearError() {
  $("error").hidden = true;
  $("error-text").textContent = "";
}

function say(message) {
  $("message").textContent = message;
}

async function guarded(fn) {
  try {
    clearError();
    return await fn();
  } catch (e) {
    showError(e.message || String(e));
    return undefined;
  }
}

window.addEventListener("error", (e) => showError(`Something went wrong in the page: ${e.message}`));
window.addEventListener("unhandledrejection", (e) => showError(`Something went wrong in the page: ${e.reason && e.reason.message ? e.reason.message : e.reason}`));

// ---------------------------------------------------------------------------------------------
// A session on screen.

async function openSession(id) {
  const session = await api("GET", `/api/sessions/${encodeURIComponent(id)}`);
  app.session = session;
  app.steps = [];
  history.replaceState(null, "", `#session=${encodeURIComponent(id)}`);
  localStorage.setItem("parlance.session", id);
  $("teach").hidden = false;
  render();
  await Promise.all([loadScene(), loadSteps(), loadReused(), checkWords()]);
}

function render() {
  const s = app.session;
  $("session-title").hidden = false;
  $("session-name").textContent = s.name;
  const modality = { words: "words only", buttons: "buttons only", both: "words and buttons" }[s.modality];
  $("session-mode").textContent = `${s.frame} · ${modality}${s.reused_from ? ` · words of ${nameOf(s.reused_from)}` : ""}`;
  const failed = s.previous_state.index === s.state.index;
  $("did-action").textContent = failed ? TRIED[s.action] : `${DID[s.action]}`;
  $("prompt-text").textContent = s.frame === "feedback"
    ? "Was that right for your task? Answer with your word for “correct” or for “wrong”."
    : "What should it do next for your task? Answer with your word for left, right, grasp or release.";
  $("step-count").textContent = String(s.step);
  renderButtons();
  renderBelief();
  updateSpeak();
}

function renderButtons() {
  const box = $("buttons");
  box.replaceChildren();
  for (const name of app.session.buttons) {
    const b = document.createElement("button");
    b.type = "button";
    b.textContent = BUTTON_LABELS[name] || name;
    b.className = `known known-${name}`;
    b.dataset.button = name;
    b.disabled = app.busy;
    b.addEventListener("click", () => answer({ button: name }));
    box.appendChild(b);
  }
  box.hidden = app.session.buttons.length === 0;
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
    text.textContent = `${(p * 100).toFixed(p < 0.01 ? 2 : p < 0.1 ? 1 : 0)}%`;
    const words = document.createElement("span");
    words.className = "small muted";
    words.textContent = (i === 0 ? "most likely: " : "") + describeState(goal)
      + (li.classList.contains("secret") ? " — your secret goal" : "");
    info.append(bar, text, words);
    li.appendChild(info);
    list.appendChild(li);
  });
  const c = s.belief.confidence;
  const secret = s.secret_p !== null && s.secret_p !== undefined
    ? ` · your secret goal: ${(s.secret_p * 100).toFixed(0)}%` : "";
  $("confidence").textContent = `Confidence ${(c * 100).toFixed(0)}%${secret}`;
  $("confidence").dataset.value = String(c);
  $("confident").hidden = !(c > CONFIDENT);
  const width = Math.max(240, Math.round($("plot").clientWidth || 400));
  $("plot").replaceChildren(drawPlot(s.belief_history || [], { width, height: 96 }));
  $("secret-legend").hidden = !s.secret_goal;
}

async function loadSteps() {
  const s = app.session;
  const steps = await api("GET", `/api/sessions/${s.id}/steps`);
  if (app.session !== s && app.session.id !== s.id) return;
  app.steps = steps;
  const body = $("history").querySelector("tbody");
  body.replaceChildren();
  for (const step of [...steps].reverse()) {
    const tr = document.createElement("tr");
    tr.dataset.step = String(step.n);
    const failed = step.previous_state.index === step.state.index;
    const cells = [
      String(step.n + 1),
      failed ? `${step.action} (failed)` : step.action,
    ];
    for (const text of cells) {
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
    meaning.appendChild(meaningChip(step.meaning, step.meaning_p[step.meaning]));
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

function meaningChip(meaning, p) {
  const chip = document.createElement("span");
  chip.className = "chip";
  chip.dataset.meaning = meaning;
  chip.style.setProperty("--c", MEANING_COLOURS[meaning] || "#555");
  chip.textContent = p === undefined ? meaning : `${meaning} ${(p * 100).toFixed(0)}%`;
  return chip;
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

async function loadReused() {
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
    steps = await api("GET", `/api/sessions/${s.reused_from}/steps`);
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

async function loadScene() {
  const s = app.session;
  const frame = $("scene");
  let info = null;
  try {
    info = await api("POST", `/api/sessions/${s.id}/scene`);
  } catch (e) {
    showError(`The 3D scene could not be found: ${e.message}`);
  }
  if (!info || info.port === null) {
    frame.hidden = true;
    $("scene-off").hidden = false;
    return;
  }
  const host = location.hostname.includes(":") ? `[${location.hostname}]` : location.hostname;
  const ws = `ws://${host}:${info.port}${info.path}`;
  const url = `http://${host}:${info.port}/?websocket=${ws}`;
  if (frame.dataset.src !== url) {
    frame.dataset.src = url;
    frame.src = url;
  }
  frame.hidden = false;
  $("scene-off").hidden = true;
}

// ---------------------------------------------------------------------------------------------
// Answering.

async function answer({ button = null, wav = null }) {
  if (app.busy || !app.session) return;
  const s = app.session;
  const form = new FormData();
  form.append("step", String(s.step));
  if (button) form.append("button", button);
  if (wav) form.append("audio", wav, `step-${s.step}.wav`);
  setBusy(true);
  say(wav ? "Listening to your word…" : "");
  try {
    clearError();
    const updated = await api("POST", `/api/sessions/${s.id}/instructions`, form);
    app.session = updated;
    render();
    say("");
    await Promise.all([loadSteps(), api("POST", `/api/sessions/${updated.id}/scene`)]);
  } catch (e) {
    if (e.status === 409) {
      showError(`${e.message} The page now shows the current step.`);
      await guarded(() => openSession(s.id));
    } else if (e.status === 422 && wav) {
      showError(`Your recording was not used: ${e.message} Nothing changed; try again.`);
    } else {
      showError(e.message);
    }
    say("");
  } finally {
    setBusy(false);
  }
}

function setBusy(busy) {
  app.busy = busy;
  document.querySelectorAll("#buttons button").forEach((b) => (b.disabled = busy));
  $("show-me").disabled = busy;
  updateSpeak();
}

async function checkWords() {
  const s = app.session;
  const off = $("words-off");
  if (!s.words) {
    app.micProblem = null;
    off.hidden = false;
    off.textContent = "This session is taught with the buttons only; words are off.";
    updateSpeak();
    return;
  }
  app.micProblem = await probeMicrophone();
  showMicProblem();
}

function showMicProblem() {
  const off = $("words-off");
  const s = app.session;
  if (app.micProblem) {
    off.hidden = false;
    off.textContent = app.micProblem + (s.buttons.length === 0
      ? " This session takes words only: start a new session with buttons to go on." : "");
  } else if (s.words) {
    off.hidden = true;
  }
  updateSpeak();
}

function updateSpeak() {
  const speak = $("speak");
  const s = app.session;
  const usable = !!(s && s.words && !app.micProblem);
  $("speak-box").hidden = !(s && s.words);
  speak.disabled = !usable || (app.busy && !app.recording);
  speak.classList.toggle("recording", app.recording);
  speak.setAttribute("aria-pressed", app.recording ? "true" : "false");
  $("speak-label").textContent = app.recording ? "Recording… release to send" : app.busy ? "Thinking…" : "Hold to speak";
  if (!app.recording) setLevel(null);
}

function setLevel(level) {
  if (level && !app.recording) return; // a last chunk arriving after the release
  const bar = $("meter-bar");
  const meter = $("meter");
  const state = $("mic-state");
  if (!level) {
    bar.style.width = "0%";
    meter.classList.remove("dead", "live");
    meter.setAttribute("aria-valuenow", "0");
    if (!app.recording) state.textContent = "";
    return;
  }
  // dB scale: -60 dBFS .. 0 dBFS.
  const db = level.rms > 0 ? 20 * Math.log10(level.rms) : -120;
  const pct = Math.max(0, Math.min(100, ((db + 60) / 60) * 100));
  bar.style.width = `${level.dead ? 0 : Math.max(2, pct)}%`;
  meter.classList.toggle("dead", level.dead);
  meter.classList.toggle("live", !level.dead);
  meter.setAttribute("aria-valuenow", String(Math.round(pct)));
  state.textContent = level.dead
    ? "No signal at all from the microphone: is it muted or unplugged?"
    : pct < 15 ? "Recording — the room is quiet; say your word." : "Recording — hearing you.";
  state.className = `small ${level.dead ? "warn" : ""}`;
}

async function pressSpeak() {
  if (app.pressing || app.recording || app.busy || !app.session || !app.session.words || app.micProblem) return;
  app.pressing = true;
  app.releasedEarly = false;
  clearError();
  say("");
  if (!app.recorder) app.recorder = new Recorder(setLevel);
  try {
    await app.recorder.start();
  } catch (e) {
    app.pressing = false;
    app.micProblem = microphoneProblem(e);
    showMicProblem();
    return;
  }
  app.recording = true;
  $("mic-state").textContent = "Recording — say your word.";
  updateSpeak();
  if (app.releasedEarly) releaseSpeak();
}

async function releaseSpeak() {
  if (!app.pressing) return;
  if (!app.recording) {
    app.releasedEarly = true; // the microphone is still opening: stop as soon as it is open
    return;
  }
  app.pressing = false;
  app.recording = false;
  updateSpeak();
  const heldFor = (performance.now() - app.recorder.started) / 1000;
  let take;
  try {
    take = await app.recorder.stop();
  } catch (e) {
    showError(`The recording failed: ${e.message}`);
    return;
  }
  if (heldFor < MIN_SECONDS || take.seconds < MIN_SECONDS) {
    showError(`That recording was too short (${take.seconds.toFixed(2)} s): hold the speak button down while you say the word, then release. Nothing changed.`);
    return;
  }
  if (take.peak === 0) {
    showError("The microphone sent only silence (is it muted?). Nothing changed.");
    return;
  }
  app.lastRecording = { seconds: take.seconds, peak: take.peak, bytes: take.wav.size, releasedAt: Date.now() };
  await answer({ wav: take.wav });
}

function setUpSpeak() {
  const speak = $("speak");
  speak.addEventListener("pointerdown", (e) => {
    if (e.button !== 0) return;
    e.preventDefault();
    speak.setPointerCapture(e.pointerId);
    pressSpeak();
  });
  const up = () => releaseSpeak();
  speak.addEventListener("pointerup", up);
  speak.addEventListener("pointercancel", up);
  speak.addEventListener("lostpointercapture", up);
  speak.addEventListener("contextmenu", (e) => e.preventDefault());
  // The space bar (and Enter on the focused control) hold to speak, anywhere but in a form.
  const typing = (t) => t && (t.closest("input, select, textarea, dialog[open]") || t.isContentEditable);
  document.addEventListener("keydown", (e) => {
    const key = e.code === "Space" || (e.key === "Enter" && e.target === speak);
    if (!key || typing(e.target) || $("teach").hidden) return;
    if (e.code === "Space" && e.target !== speak && e.target.closest && e.target.closest("button, a, summary")) return;
    e.preventDefault();
    if (!e.repeat) pressSpeak();
  });
  document.addEventListener("keyup", (e) => {
    if (e.code === "Space" || e.key === "Enter") {
      if (app.pressing) {
        e.preventDefault();
        releaseSpeak();
      }
    }
  });
  speak.addEventListener("click", (e) => e.preventDefault());
}

// ---------------------------------------------------------------------------------------------
// Show me.

async function showMe() {
  const s = app.session;
  setBusy(true);
  try {
    clearError();
    const updated = await api("POST", `/api/sessions/${s.id}/goal`);
    app.session = updated;
    render();
    const moves = updated.shown.actions.length ? updated.shown.actions.join(", ") : "nothing (it is already there)";
    say(`The robot went to the goal it finds most likely: ${describeState(updated.shown.goal)} (moves: ${moves}). If that is not your task, keep teaching.`);
  } catch (e) {
    showError(e.message);
  } finally {
    setBusy(false);
  }
}

// ---------------------------------------------------------------------------------------------
// Sessions: list, new, resume, rename, delete, export, import.

function nameOf(id) {
  const found = app.sessions.find((x) => x.id === id);
  return found ? found.name : id;
}

async function refreshSessions() {
  app.sessions = await api("GET", "/api/sessions");
  const list = $("session-list");
  list.replaceChildren();
  const reuse = $("reuse-from");
  const keep = reuse.value;
  reuse.replaceChildren(new Option("— none, learn new words —", ""));
  for (const s of app.sessions) {
    const li = document.createElement("li");
    li.dataset.session = s.id;
    const title = document.createElement("span");
    title.className = "s-name";
    title.textContent = s.name;
    const meta = document.createElement("span");
    meta.className = "small muted";
    meta.textContent = ` ${s.frame}, ${s.modality}, ${s.step} steps${s.confidence != null ? `, ${(s.confidence * 100).toFixed(0)}% sure` : ""}`;
    const actions = document.createElement("span");
    actions.className = "s-actions";
    const mk = (label, fn, aria) => {
      const b = document.createElement("button");
      b.type = "button";
      b.className = "link";
      b.textContent = label;
      b.setAttribute("aria-label", `${aria || label} “${s.name}”`);
      b.addEventListener("click", fn);
      actions.appendChild(b);
      return b;
    };
    mk("Resume", () => guarded(async () => { closeDialog(); await openSession(s.id); }));
    mk("Rename", () => guarded(async () => {
      const name = prompt("New name for this session:", s.name);
      if (name === null) return;
      await api("PATCH", `/api/sessions/${s.id}`, { name });
      await refreshSessions();
      if (app.session && app.session.id === s.id) await openSession(s.id);
    }));
    mk("New task with these words", () => {
      reuse.value = s.id;
      document.querySelector(`input[name=frame][value=${s.frame}]`).checked = true;
      if (document.querySelector("input[name=modality]:checked").value === "buttons") {
        document.querySelector("input[name=modality][value=both]").checked = true;
      }
      $("start").focus();
    }, "Start a new task with the words of");
    const exp = document.createElement("a");
    exp.href = `/api/sessions/${s.id}/export`;
    exp.className = "link";
    exp.textContent = "Export";
    exp.setAttribute("download", "");
    exp.setAttribute("aria-label", `Export “${s.name}”`);
    actions.appendChild(exp);
    mk("Delete", () => guarded(async () => {
      if (!confirm(`Delete the session “${s.name}” and its recordings?`)) return;
      await api("DELETE", `/api/sessions/${s.id}`);
      if (app.session && app.session.id === s.id) {
        app.session = null;
        $("teach").hidden = true;
        $("session-title").hidden = true;
        history.replaceState(null, "", location.pathname);
        localStorage.removeItem("parlance.session");
      }
      await refreshSessions();
    }));
    li.append(title, meta, actions);
    list.appendChild(li);
    if (s.step > 0 && s.modality !== "buttons") reuse.appendChild(new Option(`${s.name} (${s.frame})`, s.id));
  }
  if (app.sessions.length === 0) {
    const li = document.createElement("li");
    li.className = "muted";
    li.textContent = "None yet.";
    list.appendChild(li);
  }
  if ([...reuse.options].some((o) => o.value === keep)) reuse.value = keep;
}

function openDialog() {
  const d = $("sessions-dialog");
  if (!d.open) d.showModal();
  guarded(refreshSessions);
}

function closeDialog() {
  const d = $("sessions-dialog");
  if (d.open) d.close();
}

// The secret goal picker: a drawing of the table with cubes you place.
const picker = { selected: "red", arm: 0, held: null, stacks: [["red"], ["green"], ["blue"], []] };

function renderPicker() {
  const palette = $("palette");
  palette.replaceChildren();
  for (const c of app.config.colours) {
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

function pickerState() {
  return { arm: picker.arm, held: picker.held, stacks: picker.stacks.map((s) => [...s]) };
}

async function startSession(event) {
  event.preventDefault();
  const form = new FormData($("new-form"));
  const body = { frame: form.get("frame"), modality: form.get("modality") };
  if (form.get("reuse_from")) body.reuse_from = form.get("reuse_from");
  if ($("use-secret").checked) body.secret_goal = pickerState();
  await guarded(async () => {
    const session = await api("POST", "/api/sessions", body);
    closeDialog();
    await refreshSessions();
    await openSession(session.id);
    $("speak").disabled ? $("buttons").querySelector("button")?.focus() : $("speak").focus();
  });
}

async function importSession(event) {
  const file = event.target.files[0];
  if (!file) return;
  const form = new FormData();
  form.append("archive", file);
  await guarded(async () => {
    const session = await api("POST", "/api/sessions/import", form);
    await refreshSessions();
    closeDialog();
    await openSession(session.id);
    say(`Imported “${session.name}”.`);
  });
  event.target.value = "";
}

// ---------------------------------------------------------------------------------------------

async function main() {
  $("error-close").addEventListener("click", clearError);
  $("open-sessions").addEventListener("click", openDialog);
  $("close-dialog").addEventListener("click", closeDialog);
  $("new-form").addEventListener("submit", startSession);
  $("import").addEventListener("change", importSession);
  $("show-me").addEventListener("click", showMe);
  $("use-secret").addEventListener("change", () => { $("picker").hidden = !$("use-secret").checked; });
  setUpSpeak();
  try {
    app.config = await api("GET", "/api/config");
  } catch (e) {
    showError(e.message);
    return;
  }
  renderPicker();
  await guarded(refreshSessions);
  const fromHash = new URLSearchParams(location.hash.slice(1)).get("session");
  const last = fromHash || localStorage.getItem("parlance.session");
  if (last && app.sessions.some((s) => s.id === last)) {
    await guarded(() => openSession(last));
  } else {
    openDialog();
  }
  document.body.dataset.ready = "true";
}

main();
