// The teaching page: start or resume a session, answer the robot by voice or with the known
// buttons, and watch what it believes. Talks to the HTTP API only (see /docs). This module only
// wires the others together: api.js (the server), account.js (who is signed in),
// session-view.js (a session on screen),
// teaching.js (answer, undo, show me), speak.js and listening.js (the microphone),
// sessions-dialog.js, goal-picker.js, scene-frame.js, colours.js (every colour), drawing.js.

import { signIn, setUpAccount } from "./account.js";
import { api, sessionPath } from "./api.js";
import { applyColours } from "./colours.js";
import { $, clearError, guarded, showError } from "./dom.js";
import { setUpPicker } from "./goal-picker.js";
import { resetView } from "./scene-frame.js";
import { openDialog, refreshSessions, setUpDialog } from "./sessions-dialog.js";
import { setUpSpeak } from "./speak.js";
import { app } from "./state.js";
import { answer, closeSession, openSession, showMe, undo } from "./teaching.js";

window.addEventListener("error", (e) => showError(`Something went wrong in the page: ${e.message}`));
window.addEventListener("unhandledrejection", (e) => showError(`Something went wrong in the page: ${e.reason && e.reason.message ? e.reason.message : e.reason}`));

function setUpKeys() {
  // Ctrl+Z (Cmd+Z) withdraws the latest answer, except while typing in a form.
  document.addEventListener("keydown", (e) => {
    if (!(e.ctrlKey || e.metaKey) || e.shiftKey || e.altKey || e.key.toLowerCase() !== "z") return;
    if (e.target.closest && e.target.closest("input[type=text], input:not([type]), select, textarea, dialog[open]")) return;
    if ($("teach").hidden) return;
    e.preventDefault();
    undo();
  });
}

async function main() {
  applyColours();
  $("error-close").addEventListener("click", clearError);
  $("show-me").addEventListener("click", showMe);
  $("undo").addEventListener("click", undo);
  $("reset-view").addEventListener("click", () => guarded(() => resetView(app.session)));
  setUpSpeak({ onWord: (wav) => answer({ wav }) });
  setUpKeys();
  try {
    app.config = await api("GET", "/api/config");
    await signIn(app.config);
  } catch (e) {
    showError(e.message);
    return;
  }
  setUpAccount({ onDeleted: async () => { closeSession(); await refreshSessions(); openDialog(); } });
  $("delete-session").addEventListener("click", () => guarded(async () => {
    const s = app.session;
    if (!s || !confirm(`Delete the session “${s.name}” and its recordings? This cannot be undone.`)) return;
    await api("DELETE", sessionPath(s.id));
    closeSession();
    await refreshSessions();
    openDialog();
  }));
  setUpPicker(app.config.colours);
  setUpDialog();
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
