// Teaching: open a session, answer the robot (a word or a button), undo the latest answer, and
// "Show me". Each call goes to the server and redraws from its answer.

import { api, sessionPath } from "./api.js";
import { $, clearError, guarded, say, showError } from "./dom.js";
import { describeState } from "./drawing.js";
import { loadScene } from "./scene-frame.js";
import { loadReused, loadSteps, render } from "./session-view.js";
import { checkWords, resumeListening, stopListening, updateSpeak } from "./speak.js";
import { app } from "./state.js";

const show = () => render(answer);

export async function openSession(id) {
  const session = await api("GET", sessionPath(id));
  app.session = session;
  app.steps = [];
  history.replaceState(null, "", `#session=${encodeURIComponent(id)}`);
  localStorage.setItem("parlance.session", id);
  $("teach").hidden = false;
  show();
  await Promise.all([loadScene(session), loadSteps(), loadReused(), checkWords()]);
}

export function closeSession() {
  stopListening();
  app.session = null;
  $("teach").hidden = true;
  $("session-title").hidden = true;
  history.replaceState(null, "", location.pathname);
  localStorage.removeItem("parlance.session");
}

function setBusy(busy) {
  app.busy = busy;
  document.querySelectorAll("#buttons button").forEach((b) => (b.disabled = busy));
  $("show-me").disabled = busy;
  $("undo").disabled = busy || !app.session || app.session.step === 0;
  updateSpeak();
}

/** A newer Session from the server: draw it, its history, and move the robot. */
async function showUpdated(updated) {
  app.session = updated;
  show();
  await Promise.all([loadSteps(), api("POST", sessionPath(updated.id, "/scene"))]);
}

export async function answer({ button = null, wav = null }) {
  if (app.busy || !app.session) return;
  const s = app.session;
  const form = new FormData();
  form.append("step", String(s.step));
  if (button) form.append("button", button);
  if (wav) form.append("audio", wav, `step-${s.step}.wav`);
  stopListening();
  setBusy(true);
  say(wav ? "Listening to your word…" : "");
  let moved = false;
  try {
    clearError();
    await showUpdated(await api("POST", sessionPath(s.id, "/instructions"), form));
    moved = true;
    say("");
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
    resumeListening(moved ? undefined : 0);
  }
}

/** Withdraws the latest answer: the server deletes that step and rebuilds the learner. */
export async function undo() {
  if (app.busy || !app.session || app.session.step === 0) return;
  const s = app.session;
  stopListening();
  setBusy(true);
  try {
    clearError();
    await showUpdated(await api("POST", sessionPath(s.id, "/undo"), { step: s.step }));
    say(`Your answer to step ${s.step} was withdrawn: the robot shows that move again.`);
  } catch (e) {
    if (e.status === 409) {
      showError(`${e.message} The page now shows the current step.`);
      await guarded(() => openSession(s.id));
    } else {
      showError(e.message);
    }
  } finally {
    setBusy(false);
    resumeListening();
  }
}

export async function showMe() {
  const s = app.session;
  stopListening();
  setBusy(true);
  try {
    clearError();
    const updated = await api("POST", sessionPath(s.id, "/goal"));
    app.session = updated;
    show();
    const moves = updated.shown.actions.length ? updated.shown.actions.join(", ") : "nothing (it is already there)";
    say(`The robot went to the goal it finds most likely: ${describeState(updated.shown.goal)} (moves: ${moves}). If that is not your task, keep teaching.`);
  } catch (e) {
    showError(e.message);
  } finally {
    setBusy(false);
  }
}
