// Who the page is for the server (GET /api/caller), and the token dialog: when the server wants a token and the
// page has none (role "none" with access control on), it asks for one, stores it and asks again.

import { describe, getCaller, getToken, setToken } from "./api";
import { h } from "./dom";
import type { CallerInfo } from "./types";

let dialog: HTMLDialogElement | null = null;

function tokenDialog(): HTMLDialogElement {
  if (dialog) return dialog;
  const input = h("input", {
    id: "token-input",
    type: "password",
    name: "token",
    autocomplete: "current-password",
    required: true,
    spellcheck: "false",
  });
  const note = h("p", { id: "token-note", class: "token-note" });
  const form = h(
    "form",
    { method: "dialog", id: "token-form" },
    h("h2", {}, "This server wants an access token"),
    note,
    h("label", { for: "token-input" }, "Access token"),
    input,
    h("div", { class: "dialog-buttons" }, h("button", { type: "submit", id: "token-submit", class: "primary" }, "Use token")),
  );
  dialog = h("dialog", { id: "token-dialog", "aria-labelledby": "token-title" }, form);
  form.querySelector("h2")?.setAttribute("id", "token-title");
  document.body.append(dialog);
  return dialog;
}

/** Shows the dialog; resolves with the token typed. */
export function askForToken(why: string): Promise<string> {
  const element = tokenDialog();
  const input = element.querySelector<HTMLInputElement>("#token-input")!;
  const note = element.querySelector<HTMLParagraphElement>("#token-note")!;
  const form = element.querySelector<HTMLFormElement>("#token-form")!;
  note.textContent = why;
  input.value = "";
  return new Promise((resolve) => {
    const submitted = (event: SubmitEvent): void => {
      const token = input.value.trim();
      if (!token) {
        event.preventDefault();
        return;
      }
      form.removeEventListener("submit", submitted);
      resolve(token);
    };
    form.addEventListener("submit", submitted);
    if (!element.open) element.showModal();
    input.focus();
  });
}

export function tokenDialogOpen(): boolean {
  return dialog?.open === true;
}

/**
 * The caller, once the server knows it: retries while tandem-web or the server cannot be reached (`onWait`
 * says why), and asks for a token while the server wants one.
 */
export async function resolveCaller(onWait: (why: string) => void): Promise<CallerInfo> {
  let delay = 250;
  for (;;) {
    let caller: CallerInfo;
    try {
      caller = await getCaller();
    } catch (error) {
      onWait(describe(error));
      await new Promise((resolve) => setTimeout(resolve, delay));
      delay = Math.min(delay * 2, 4000);
      continue;
    }
    delay = 250;
    if (caller.role !== "none" || !caller.accessControl) return caller;
    const why = getToken()
      ? "The server does not know the token this page has. Type another one."
      : "Type the token you were given (it is kept in this browser).";
    setToken(await askForToken(why));
  }
}
