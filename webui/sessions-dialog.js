// The sessions dialog: start a new session (frame, modality, reused words, how the robot picks
// its moves, a secret goal), and list, resume, rename, export, delete or import sessions.

import { api, sessionPath } from "./api.js";
import { $, guarded, say } from "./dom.js";
import { pickerState } from "./goal-picker.js";
import { frameLabel } from "./session-view.js";
import { app } from "./state.js";
import { closeSession, openSession } from "./teaching.js";

const SELECTION_LABELS = {
  egreedy: "Mostly its best guess, sometimes something new (ε-greedy)",
  greedy: "Always its best guess",
  random: "At random",
  uncertainty: "What it is least sure about",
};

export function setUpDialog() {
  $("open-sessions").addEventListener("click", openDialog);
  $("close-dialog").addEventListener("click", closeDialog);
  $("new-form").addEventListener("submit", startSession);
  $("import").addEventListener("change", importSession);
  $("use-secret").addEventListener("change", () => { $("picker").hidden = !$("use-secret").checked; });
  renderSelections();
}

/** The robot's ways of choosing its moves, from /api/config (the default first, checked). */
function renderSelections() {
  const choices = app.config.action_selections || [];
  const box = $("selection-choices");
  box.replaceChildren();
  $("selection").hidden = choices.length < 2;
  const fallback = app.config.default_action_selection || choices[0];
  for (const name of [fallback, ...choices.filter((c) => c !== fallback)]) {
    const label = document.createElement("label");
    const input = document.createElement("input");
    input.type = "radio";
    input.name = "action_selection";
    input.value = name;
    input.checked = name === fallback;
    label.append(input, ` ${SELECTION_LABELS[name] || name}${name === fallback ? " (default)" : ""}`);
    box.appendChild(label);
  }
}

export async function refreshSessions() {
  app.sessions = await api("GET", "/api/sessions");
  const list = $("session-list");
  list.replaceChildren();
  const reuse = $("reuse-from");
  const keep = reuse.value;
  reuse.replaceChildren(new Option("— none, learn new words —", ""));
  for (const s of app.sessions) {
    list.appendChild(sessionItem(s, reuse));
    if (s.step > 0 && s.modality !== "buttons") reuse.appendChild(new Option(`${s.name} (${frameLabel(s)})`, s.id));
  }
  if (app.sessions.length === 0) {
    const li = document.createElement("li");
    li.className = "muted";
    li.textContent = "None yet.";
    list.appendChild(li);
  }
  if ([...reuse.options].some((o) => o.value === keep)) reuse.value = keep;
}

function sessionItem(s, reuse) {
  const li = document.createElement("li");
  li.dataset.session = s.id;
  const title = document.createElement("span");
  title.className = "s-name";
  title.textContent = s.name;
  const meta = document.createElement("span");
  meta.className = "small muted";
  meta.textContent = ` ${frameLabel(s)}, ${s.modality}, ${s.step} steps${s.confidence != null ? `, ${(s.confidence * 100).toFixed(0)}% sure` : ""}`;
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
  };
  mk("Resume", () => guarded(async () => { closeDialog(); await openSession(s.id); }));
  mk("Rename", () => guarded(async () => {
    const name = prompt("New name for this session:", s.name);
    if (name === null) return;
    await api("PATCH", sessionPath(s.id), { name });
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
  exp.href = sessionPath(s.id, "/export");
  exp.className = "link";
  exp.textContent = "Export";
  exp.setAttribute("download", "");
  exp.setAttribute("aria-label", `Export “${s.name}”`);
  actions.appendChild(exp);
  mk("Delete", () => guarded(async () => {
    if (!confirm(`Delete the session “${s.name}” and its recordings?`)) return;
    await api("DELETE", sessionPath(s.id));
    if (app.session && app.session.id === s.id) closeSession();
    await refreshSessions();
  }));
  li.append(title, meta, actions);
  return li;
}

export function openDialog() {
  const d = $("sessions-dialog");
  if (!d.open) d.showModal();
  guarded(refreshSessions);
}

function closeDialog() {
  const d = $("sessions-dialog");
  if (d.open) d.close();
}

async function startSession(event) {
  event.preventDefault();
  const form = new FormData($("new-form"));
  const body = { frame: form.get("frame"), modality: form.get("modality") };
  if (form.get("reuse_from")) body.reuse_from = form.get("reuse_from");
  if (form.get("action_selection") && !$("selection").hidden) body.action_selection = form.get("action_selection");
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
