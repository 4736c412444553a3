// Speaking to the robot: hold to speak (mouse, touch, space bar), or hands-free listening that
// hears each word by itself after the robot's move. The microphone is asked for only when the
// person first speaks or switches hands-free on.

import { MIN_SECONDS, Recorder, knownMicrophoneProblem, microphoneProblem, wavOf } from "./audio.js";
import { $, clearError, say, showError } from "./dom.js";
import { VoiceDetector } from "./listening.js";
import { app } from "./state.js";

const HANDS_FREE_KEY = "parlance.handsFree";
export const MOVE_PAUSE_MS = 1300; // the robot's move animates for at most ~1.2 s: listen after it
const REOPEN_MS = 12000; // heard nothing for this long: reopen the microphone (a device that stalled)

const mic = {
  problem: null,
  recorder: null,   // hold to speak
  recording: false,
  pressing: false,
  releasedEarly: false,
  handsFree: localStorage.getItem(HANDS_FREE_KEY) === "1",
  listener: null,   // hands-free: {recorder, detector, quiet: timer}
  listening: false,
  pausedUntil: 0,
  resumeTimer: null,
  onWord: null,     // async (wav) => posts the answer
};

const wordsUsable = () => !!(app.session && app.session.words && !mic.problem);

/** What the microphone line says and whether the controls can be used now. */
export function updateSpeak() {
  const speak = $("speak");
  const s = app.session;
  $("speak-box").hidden = !(s && s.words);
  speak.disabled = !wordsUsable() || (app.busy && !mic.recording);
  speak.classList.toggle("recording", mic.recording);
  speak.setAttribute("aria-pressed", mic.recording ? "true" : "false");
  $("speak-label").textContent = mic.recording ? "Recording… release to send" : app.busy ? "Thinking…" : "Hold to speak";
  const toggle = $("hands-free");
  toggle.checked = mic.handsFree;
  toggle.disabled = !wordsUsable();
  document.body.dataset.listening = mic.listening ? "true" : "false";
  if (!mic.recording && !mic.listening) setLevel(null);
}

function setMicState(text, warn = false) {
  const state = $("mic-state");
  state.textContent = text;
  state.className = `small mic-state ${warn ? "warn" : ""}`;
}

function setLevel(level) {
  const bar = $("meter-bar");
  const meter = $("meter");
  if (!level) {
    bar.style.width = "0%";
    meter.classList.remove("dead", "live");
    meter.setAttribute("aria-valuenow", "0");
    if (!mic.recording && !mic.listening) setMicState("");
    return;
  }
  if (!mic.recording && !mic.listening) return; // a last chunk arriving after the release
  // dB scale: -60 dBFS .. 0 dBFS.
  const db = level.rms > 0 ? 20 * Math.log10(level.rms) : -120;
  const pct = Math.max(0, Math.min(100, ((db + 60) / 60) * 100));
  bar.style.width = `${level.dead ? 0 : Math.max(2, pct)}%`;
  meter.classList.toggle("dead", level.dead);
  meter.classList.toggle("live", !level.dead);
  meter.setAttribute("aria-valuenow", String(Math.round(pct)));
  if (level.dead) setMicState("No signal at all from the microphone: is it muted or unplugged?", true);
  else if (mic.recording) setMicState(pct < 15 ? "Recording — the room is quiet; say your word." : "Recording — hearing you.");
}

/** On opening a session: only what is known without asking (the permission is asked later). */
export async function checkWords() {
  const s = app.session;
  const off = $("words-off");
  stopListening();
  if (!s.words) {
    mic.problem = null;
    off.hidden = false;
    off.textContent = "This session is taught with the buttons only; words are off.";
    updateSpeak();
    return;
  }
  mic.problem = await knownMicrophoneProblem();
  showMicProblem();
  resumeListening(0);
}

function showMicProblem() {
  const off = $("words-off");
  const s = app.session;
  if (mic.problem) {
    stopListening();
    off.hidden = false;
    off.textContent = mic.problem + (s.buttons.length === 0
      ? " This session takes words only: start a new session with buttons to go on." : "");
  } else if (s.words) {
    off.hidden = true;
  }
  updateSpeak();
}

// ---------------------------------------------------------------------------------------------
// Hold to speak.

async function pressSpeak() {
  if (mic.pressing || mic.recording || app.busy || !wordsUsable()) return;
  stopListening();
  mic.pressing = true;
  mic.releasedEarly = false;
  clearError();
  say("");
  if (!mic.recorder) mic.recorder = new Recorder(setLevel);
  try {
    await mic.recorder.start();
  } catch (e) {
    mic.pressing = false;
    mic.problem = microphoneProblem(e);
    showMicProblem();
    return;
  }
  mic.recording = true;
  setMicState("Recording — say your word.");
  updateSpeak();
  if (mic.releasedEarly) releaseSpeak();
}

async function releaseSpeak() {
  if (!mic.pressing) return;
  if (!mic.recording) {
    mic.releasedEarly = true; // the microphone is still opening: stop as soon as it is open
    return;
  }
  mic.pressing = false;
  mic.recording = false;
  updateSpeak();
  const heldFor = (performance.now() - mic.recorder.started) / 1000;
  let take;
  try {
    take = await mic.recorder.stop();
  } catch (e) {
    showError(`The recording failed: ${e.message}`);
    return;
  }
  if (heldFor < MIN_SECONDS || take.seconds < MIN_SECONDS) {
    showError(`That recording was too short (${take.seconds.toFixed(2)} s): hold the speak button down while you say the word, then release. Nothing changed.`);
    resumeListening(0);
    return;
  }
  if (take.peak === 0) {
    showError("The microphone sent only silence (is it muted?). Nothing changed.");
    resumeListening(0);
    return;
  }
  await mic.onWord(take.wav);
}

// ---------------------------------------------------------------------------------------------
// Hands-free: listen after each move, post the word once it has ended.

/** Listen again once the robot's move (about `delayMs`) is over, if hands-free is on. */
export function resumeListening(delayMs = MOVE_PAUSE_MS) {
  clearTimeout(mic.resumeTimer);
  mic.pausedUntil = performance.now() + delayMs;
  mic.resumeTimer = setTimeout(startListening, delayMs);
}

export function stopListening() {
  clearTimeout(mic.resumeTimer);
  if (mic.listener) closeListener(mic.listener);
  mic.listener = null;
  if (mic.listening) {
    mic.listening = false;
    setMicState("");
    updateSpeak();
  }
}

function closeListener(listener) {
  clearTimeout(listener.quiet);
  listener.recorder.close();
}

async function startListening() {
  if (!mic.handsFree || mic.listening || mic.recording || mic.pressing || app.busy || !wordsUsable()) return;
  if (performance.now() < mic.pausedUntil) return;
  const session = app.session;
  const listener = { recorder: null, detector: null, quiet: null };
  listener.recorder = new Recorder(setLevel, (pcm) => heard(listener, pcm));
  mic.listener = listener;
  mic.listening = true;
  updateSpeak();
  setMicState("Listening… say your word.");
  try {
    await listener.recorder.start();
  } catch (e) {
    mic.listening = false;
    mic.listener = null;
    mic.problem = microphoneProblem(e);
    showMicProblem();
    return;
  }
  if (mic.listener !== listener || app.session !== session) {
    closeListener(listener);
    return;
  }
  listener.detector = new VoiceDetector(listener.recorder.sampleRate, MIN_SECONDS);
  listener.quiet = setTimeout(() => reopen(listener), REOPEN_MS);
}

/** Nobody has spoken for a while: open the microphone afresh (cheap, and it unsticks a device
 * that stopped delivering sound); never while a word is being heard. */
function reopen(listener) {
  if (mic.listener !== listener) return;
  if (listener.detector && listener.detector.speaking) {
    listener.quiet = setTimeout(() => reopen(listener), REOPEN_MS);
    return;
  }
  stopListening();
  resumeListening(0);
}

function heard(listener, pcm) {
  if (mic.listener !== listener || !listener.detector) return;
  const event = listener.detector.push(pcm);
  if (!event) return;
  if (event.type === "start") {
    setMicState("Hearing you…");
  } else if (event.type === "short") {
    setMicState(`Listening… (that sound was too short for a word: ${event.seconds.toFixed(2)} s)`);
  } else if (event.type === "word") {
    closeListener(listener);
    mic.listener = null;
    mic.listening = false;
    updateSpeak();
    setMicState("Heard you.");
    wavOf(event.pcm, listener.recorder.sampleRate).then((wav) => mic.onWord(wav));
  }
}

function setHandsFree(on) {
  mic.handsFree = on;
  localStorage.setItem(HANDS_FREE_KEY, on ? "1" : "0");
  if (on) resumeListening(0);
  else stopListening();
  updateSpeak();
}

// ---------------------------------------------------------------------------------------------

/** Wires the speak control, the space bar and the hands-free toggle; `onWord(wav)` posts. */
export function setUpSpeak({ onWord }) {
  mic.onWord = onWord;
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
    if ((e.code === "Space" || e.key === "Enter") && mic.pressing) {
      e.preventDefault();
      releaseSpeak();
    }
  });
  speak.addEventListener("click", (e) => e.preventDefault());
  $("hands-free").addEventListener("change", (e) => setHandsFree(e.target.checked));
}
