// The page's few shared DOM helpers: find an element, show an error, say a message.

export const $ = (id) => document.getElementById(id);

export function showError(message) {
  $("error-text").textContent = message;
  $("error").hidden = false;
}

export function clearError() {
  $("error").hidden = true;
  $("error-text").textContent = "";
}

export function say(message) {
  $("message").textContent = message;
}

/** Runs `fn`; any failure becomes the error line instead of an exception. */
export async function guarded(fn) {
  try {
    clearError();
    return await fn();
  } catch (e) {
    showError(e.message || String(e));
    return undefined;
  }
}

/** A button with a label and a click handler. */
export function button(label, onClick, { className = "", aria = null } = {}) {
  const b = document.createElement("button");
  b.type = "button";
  b.textContent = label;
  if (className) b.className = className;
  if (aria) b.setAttribute("aria-label", aria);
  b.addEventListener("click", onClick);
  return b;
}
