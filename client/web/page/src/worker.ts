// The worker's screen (page "/worker/<id>"), a tablet beside the table. It finds the running execution on the
// real clock (ListExecutions, every 1 s while none runs), connects as worker <id> (POST /api/worker/connect)
// and shows the task dispatched to this person: the slot and its colour in big type and on a picture of the
// table, the cubes they may take, the window; Start, Done (with the cube taken) and Refuse; what comes next.
// It reconnects by itself: after a reconnect the server sends again every dispatch not yet started.

import { ApiError, call, canOperate, describe, liveExecution, LiveStream, openStream, post, type LinkState } from "./api";
import { resolveCaller } from "./auth";
import { heldCubes, keptChoice, otherCubes } from "./cube_choice";
import { byId, fill, h } from "./dom";
import { cssColour, fixed, num, objectColour, relativeSeconds, shortTask, slotColour, slotOfTask, windowText } from "./format";
import { LiveScene } from "./scene_live";
import { SceneView } from "./scene_view";
import type {
  CallerInfo,
  ConnectWorkerRequest,
  ConnectWorkerResponse,
  Execution,
  ExecutionResponse,
  ListExecutionsResponse,
  TaskEventKind,
  TimeInterval,
  WatchExecutionResponse,
} from "./types";

/** The worker id from the path: "/worker/human" -> "human". */
export function workerIdFromPath(path: string): string {
  const match = /^\/worker\/([^/]+)\/?$/.exec(path);
  return match ? decodeURIComponent(match[1]!) : "";
}

const workerId = workerIdFromPath(location.pathname);

interface Offer {
  taskId: string;
  startWindow: TimeInterval | undefined;
  endWindow: TimeInterval | undefined;
  choices: string[];
  chosen: string;
  started: boolean;
  /** "I took another cube" was pressed: the other free cubes that fit are listed. */
  showOthers: boolean;
}

interface Pending {
  sequence: number;
  kind: TaskEventKind;
  taskId: string;
  body: ConnectWorkerRequest;
  resent: boolean;
}

let caller: CallerInfo | null = null;
let executionId = "";
let execution: Execution | null = null;
let session = "";
let streamAbort: AbortController | null = null;
const offers = new Map<string, Offer>(); // in dispatch order
let pending: Pending | null = null;
let lastSequence = 0;
// Execution time: the server's now_s, moved on by this page's clock.
let clock = { nowS: 0, at: performance.now() };
let notice = "";
let noticeIsError = false;

const picture = new SceneView({ orientation: "human", fit: "table", robot: false, human: false, label: "The table: the cubes you may take are ringed" });
const mosaic = new SceneView({ orientation: "human", fit: "mosaic", robot: false, human: false, label: "The mosaic: your slot has a thick frame" });
const scene = new LiveScene({
  loaded: (model) => {
    picture.render(model);
    mosaic.render(model);
    render();
  },
  changed: (_model, change) => {
    picture.changed(change.kind, change.subject ?? "");
    mosaic.changed(change.kind, change.subject ?? "");
    // A cube taken, placed or moved changes which cubes the person may say they took.
    if (change.kind?.startsWith("SCENE_CHANGE_KIND_OBJECT_") || change.kind?.startsWith("SCENE_CHANGE_KIND_SLOT_")) render();
  },
  state: (state) => {
    sceneLink = state;
  },
});
// The scene stream tells whether the server is there: the screen asks for nothing while it is not (each
// refused call would be an error on the browser's console).
let sceneLink: LinkState = "connecting";

function executionNow(): number {
  return clock.nowS + (performance.now() - clock.at) / 1000;
}

/**
 * Sets the execution's clock from GetExecution, timed from just before the call: the screen's clock then runs a
 * call's latency ahead of the server's, never behind (the server refuses a report stamped before its
 * dispatch). Taken again at every (re)connect.
 */
async function takeClock(id: string): Promise<Execution | undefined> {
  const before = performance.now();
  const got = await call<ExecutionResponse>("tandem.v1.ExecutionService/GetExecution", { executionId: id });
  if (got.execution) clock = { nowS: num(got.execution.nowS), at: before };
  return got.execution;
}

function nextSequence(): number {
  // Increasing across reloads of this page too: a report's sequence is never one an earlier report had.
  lastSequence = Math.max(lastSequence + 1, Date.now());
  return lastSequence;
}

// ---------------------------------------------------------------------------------------------------------
// Finding the execution and holding the stream

function showLink(state: LinkState | "searching" | "ended", detail = ""): void {
  const element = byId("connection");
  element.dataset["state"] = state;
  element.textContent =
    state === "connected" ? "connected" : state === "connecting" ? "connecting…" : state === "searching" ? "waiting for an execution" : state === "ended" ? "execution ended" : "reconnecting…";
  element.title = detail || state;
}

function setStatus(text: string): void {
  byId("status-line").textContent = text;
}

function say(text: string, error = false): void {
  notice = text;
  noticeIsError = error;
  render();
}

/** The newest running execution on the real clock; polls every 1 s until there is one. */
async function findExecution(): Promise<Execution> {
  showLink("searching");
  for (;;) {
    if (sceneLink !== "connected") {
      setStatus("Waiting for the server…");
      await new Promise((resolve) => setTimeout(resolve, 250));
      continue;
    }
    try {
      const list = await call<ListExecutionsResponse>("tandem.v1.ExecutionService/ListExecutions", { pageSize: 20 });
      const runningOnes = (list.executions ?? []).filter((e) => e.state === "EXECUTION_STATE_RUNNING");
      const real = runningOnes.find((e) => e.clock === "CLOCK_MODE_REAL" || e.clock === "CLOCK_MODE_UNSPECIFIED" || e.clock === undefined);
      if (real?.id) return real;
      setStatus(
        runningOnes.length > 0
          ? `Execution ${runningOnes[0]!.id} runs on a virtual clock: a person works in real time, so this screen does not join it. Waiting for one on the real clock…`
          : "No execution is running. Waiting for one to start…",
      );
    } catch (error) {
      setStatus(`Cannot list the executions: ${describe(error)}. Trying again…`);
    }
    await new Promise((resolve) => setTimeout(resolve, 1000));
  }
}

/** One ConnectWorker stream, read to its end. */
async function runSession(target: Execution): Promise<"stopped" | "broken"> {
  executionId = target.id ?? "";
  showLink("connecting");
  try {
    const current = await takeClock(executionId);
    if (current) execution = current;
  } catch (error) {
    say(`Cannot read execution ${executionId}: ${describe(error)}`, true);
    return "broken";
  }
  setStatus(`Connecting to execution ${executionId} as ${workerId}…`);
  const abort = new AbortController();
  streamAbort = abort;
  let stopped = false;
  const watcher = watchExecution(executionId);
  try {
    const status = await openStream<ConnectWorkerResponse>(
      "/api/worker/connect",
      { executionId, workerId },
      {
        onOpen: () => {
          showLink("connected");
          setStatus(`Connected to execution ${executionId} as ${workerId}. Waiting for a task…`);
          // Dispatches not yet started come again: the offers are rebuilt from them and the execution.
          for (const [id, offer] of offers) if (!offer.started) offers.delete(id);
          render();
        },
        onSession: (id) => {
          session = id;
        },
        onMessage: (message) => {
          if (message.stop) stopped = true;
          take(message);
        },
      },
      abort.signal,
    );
    if (stopped || status.code === 5 || status.code === 9) return "stopped";
    showLink("disconnected", status.message);
    return "broken";
  } catch (error) {
    if (abort.signal.aborted) return "broken";
    const apiError = error instanceof ApiError ? error : null;
    showLink("disconnected", describe(error));
    say(`Not connected: ${describe(error)}`, true);
    // The execution is gone or no longer takes workers: look for the next one.
    if (apiError && (apiError.status === 404 || apiError.status === 409 || apiError.status === 400)) return "stopped";
    return "broken";
  } finally {
    session = "";
    streamAbort = null;
    watcher.stop();
    abort.abort();
    if (pending) {
      // Not answered on this stream: if the server took it, the execution shows it; if not, do it again.
      pending = null;
    }
  }
}

/** WatchExecution of the joined execution: the clock, the tasks' states and what comes next. */
function watchExecution(id: string): LiveStream<WatchExecutionResponse> {
  return liveExecution(id, takeExecution, { onEnd: () => "stop" }).start();
}

function takeExecution(next: Execution): void {
  execution = next;
  // A task of ours the server has as running is started here too (e.g. after a reload mid-task); a done one
  // is gone.
  for (const task of next.tasks ?? []) {
    if (task.workerId !== workerId || !task.taskId) continue;
    const offer = offers.get(task.taskId);
    // The execution's windows are the current ones: a task started later than its earliest start may end
    // later too.
    if (offer && task.startWindow) offer.startWindow = task.startWindow;
    if (offer && task.endWindow) offer.endWindow = task.endWindow;
    if (task.status === "TASK_STATUS_DONE") offers.delete(task.taskId);
    else if (task.status === "TASK_STATUS_RUNNING" && !offer) {
      offers.set(task.taskId, {
        taskId: task.taskId,
        startWindow: task.startWindow,
        endWindow: task.endWindow,
        choices: remembered(task.taskId),
        chosen: remembered(task.taskId)[0] ?? "",
        started: true,
        showOthers: false,
      });
    } else if (task.status === "TASK_STATUS_RUNNING" && offer && !offer.started && pending?.taskId !== task.taskId) {
      offer.started = true;
    }
  }
  render();
}

// A dispatch's cube choices, kept for this tab's life: a task taken up again after a reconnect or a reload
// (the server does not send a started task again) still offers them.
function remember(offer: Offer): void {
  try {
    sessionStorage.setItem(`tandem.choices.${executionId}.${offer.taskId}`, JSON.stringify(offer.choices));
  } catch {
    // Without storage the choices live in memory only.
  }
}

function remembered(taskId: string): string[] {
  try {
    const text = sessionStorage.getItem(`tandem.choices.${executionId}.${taskId}`);
    return text ? (JSON.parse(text) as string[]) : [];
  } catch {
    return [];
  }
}

function take(message: ConnectWorkerResponse): void {
  if (message.stop) {
    offers.clear();
    pending = null;
    say(`The execution ended${message.stopReason ? `: ${message.stopReason}` : "."}`);
    showLink("ended", message.stopReason ?? "");
    return;
  }
  if (message.acknowledgedSequence && num(message.acknowledgedSequence) > 0) {
    const sequence = num(message.acknowledgedSequence);
    if (pending && pending.sequence === sequence) {
      const offer = offers.get(pending.taskId);
      if (pending.kind === "TASK_EVENT_KIND_STARTED" && offer) offer.started = true;
      else offers.delete(pending.taskId);
      const words = pending.kind === "TASK_EVENT_KIND_STARTED" ? "started" : pending.kind === "TASK_EVENT_KIND_FINISHED" ? "done" : "refused";
      notice = `${shortTask(pending.taskId)} ${words}.`;
      noticeIsError = false;
      pending = null;
    }
    render();
    return;
  }
  if (message.rejected) {
    const sequence = num(message.rejected.sequence);
    const mine = pending && pending.sequence === sequence ? pending : null;
    if (mine && message.rejected.code === 14 && !mine.resent) {
      // Taken but not stored: the same report again, with the same sequence, is answered once stored.
      mine.resent = true;
      setTimeout(() => void send(mine), 500);
      return;
    }
    if (mine) pending = null;
    const reason = message.rejected.message || "no reason given";
    // The task stays open: a Done not taken (e.g. a cube the slot cannot hold, or one taken meanwhile) is
    // chosen again and sent again, with a new sequence.
    say(
      mine?.kind === "TASK_EVENT_KIND_FINISHED"
        ? `Done was not taken: ${reason}. Choose the cube you took and press Done again.`
        : `The server did not take that: ${reason}`,
      true,
    );
    return;
  }
  if (message.withdrawnTaskId) {
    offers.delete(message.withdrawnTaskId);
    if (pending?.taskId === message.withdrawnTaskId) pending = null;
    say(`Stop: ${shortTask(message.withdrawnTaskId)} was withdrawn${message.withdrawnReason ? ` (${message.withdrawnReason})` : ""}. Do not report it; a new task follows.`, true);
    return;
  }
  if (message.taskId) {
    const previous = offers.get(message.taskId);
    const choices = message.objectChoices ?? [];
    const offer: Offer = {
      taskId: message.taskId,
      startWindow: message.startWindow,
      endWindow: message.endWindow,
      choices,
      chosen: previous && choices.includes(previous.chosen) ? previous.chosen : choices[0] ?? "",
      started: false,
      showOthers: false,
    };
    offers.set(message.taskId, offer);
    remember(offer);
    notice = "";
    render();
  }
}

// ---------------------------------------------------------------------------------------------------------
// Reports

async function send(report: Pending): Promise<void> {
  if (!session) {
    pending = null;
    say("Not connected: the report was not sent. Reconnecting…", true);
    return;
  }
  try {
    await post(`/api/worker/send/${encodeURIComponent(session)}`, report.body);
  } catch (error) {
    if (pending === report) pending = null;
    if (error instanceof ApiError && error.status === 404) {
      say("The connection was lost before the report went out. Reconnecting…", true);
      streamAbort?.abort();
    } else {
      say(`The report was not sent: ${describe(error)}`, true);
    }
  }
}

function report(kind: TaskEventKind, offer: Offer): void {
  if (pending || !session) return;
  const sequence = nextSequence();
  const body: ConnectWorkerRequest = {
    executionId,
    workerId,
    taskId: offer.taskId,
    event: kind,
    // Execution time, as the server checks it (a report before its task's dispatch is refused).
    timeS: executionNow(),
    sequence: String(sequence),
  };
  if (kind === "TASK_EVENT_KIND_FINISHED" && offer.chosen) body.objectId = offer.chosen;
  pending = { sequence, kind, taskId: offer.taskId, body, resent: false };
  notice = "";
  render();
  void send(pending);
}

// ---------------------------------------------------------------------------------------------------------
// Drawing

function currentOffer(): Offer | undefined {
  // A started task first (one finishes what it started), else the first dispatched.
  for (const offer of offers.values()) if (offer.started) return offer;
  return offers.values().next().value;
}

function render(): void {
  const offer = currentOffer();
  const current = byId("current");
  const operate = caller !== null && canOperate(caller.role);
  byId("read-only-note").hidden = caller === null || operate;
  const noticeElement = byId("report-status");
  noticeElement.textContent = pending ? "Sending…" : notice;
  noticeElement.classList.toggle("error", !pending && noticeIsError);
  if (!offer) {
    current.hidden = true;
    current.dataset["taskId"] = "";
    byId("idle").hidden = false;
    picture.setHighlight("", []);
    mosaic.setHighlight("", []);
    renderNext(undefined);
    return;
  }
  current.hidden = false;
  byId("idle").hidden = true;
  current.dataset["taskId"] = offer.taskId;
  current.dataset["started"] = offer.started ? "true" : "false";
  const label = slotOfTask(offer.taskId);
  const slot = label ? scene.model.slots.get(label) : undefined;
  const colour = slotColour(slot);
  byId("task-slot").textContent = label ?? offer.taskId;
  byId("task-kind").textContent = label ? "Place a cube in slot" : "Task";
  const swatch = byId("task-swatch");
  swatch.style.background = cssColour(colour);
  swatch.dataset["color"] = colour;
  byId("task-colour").textContent = colour || "any colour";
  byId("task-colour").dataset["color"] = colour;
  updateWindows();

  // The cube taken: the offered one(s) and, once started, the other free cubes that fit the slot.
  const others = offer.started ? otherCubes(scene.model.objects.values(), slot, offer.choices, heldCubes(execution?.tasks, offer.taskId)) : [];
  const kept = keptChoice(offer.chosen, offer.choices, others);
  if (kept !== offer.chosen) {
    if (!pending) {
      notice = `${offer.chosen} is no longer free (taken or moved): choose the cube you took.`;
      noticeIsError = true;
      noticeElement.textContent = notice;
      noticeElement.classList.add("error");
    }
    offer.chosen = kept;
  }
  renderChoices(offer, others);
  const chosenOther = offer.chosen !== "" && !offer.choices.includes(offer.chosen);
  byId("cube-hint").textContent = chosenOther
    ? `You took ${offer.chosen}: Done reports it.`
    : offer.choices.length === 0
      ? "Take any free cube of this colour."
      : offer.choices.length === 1
        ? `Take ${offer.choices[0]} (marked on the picture).`
        : `Take one of the ${offer.choices.length} marked cubes.`;

  const start = byId<HTMLButtonElement>("start");
  const done = byId<HTMLButtonElement>("done");
  const refuse = byId<HTMLButtonElement>("refuse");
  const can = operate && pending === null && session !== "";
  start.disabled = !can || offer.started;
  done.disabled = !can || !offer.started;
  refuse.disabled = !can || offer.started;
  start.hidden = offer.started;
  done.hidden = !offer.started;
  const ringed = offer.chosen && !offer.choices.includes(offer.chosen) ? [...offer.choices, offer.chosen] : offer.choices;
  picture.setHighlight(label ?? "", ringed);
  mosaic.setHighlight(label ?? "", ringed);
  renderNext(offer);
}

/** One big labelled button per cube: its id and colour word; the chosen one pressed. */
function cubeButton(offer: Offer, id: string, offered: boolean): HTMLButtonElement {
  const colour = objectColour(scene.model.objects.get(id));
  const button = h(
    "button",
    {
      type: "button",
      class: `choice${id === offer.chosen ? " chosen" : ""}`,
      "aria-pressed": id === offer.chosen ? "true" : "false",
      "data-object": id,
      "data-offered": offered ? "true" : "false",
      disabled: pending !== null,
    },
    h("span", { class: "swatch", style: `background:${cssColour(colour)}` }),
    `${id}${colour ? ` (${colour})` : ""}`,
  );
  button.addEventListener("click", () => {
    offer.chosen = id;
    render();
  });
  return button;
}

/**
 * The choice of the cube taken: shown when several are offered, or once the task is started and another
 * free cube fits ("I took another cube" lists them). Drawn again only when what it shows changes, so that a
 * button is not replaced under a finger.
 */
function renderChoices(offer: Offer, others: ReturnType<typeof otherCubes>): void {
  const choices = byId("cube-choices");
  const visible = offer.choices.length > 1 || others.length > 0;
  const expanded = others.length > 0 && (offer.showOthers || others.some((o) => o.id === offer.chosen));
  const key = JSON.stringify([offer.taskId, offer.started, offer.choices, others.map((o) => [o.id, objectColour(o)]), offer.chosen, expanded, pending !== null]);
  if (!visible) {
    choices.hidden = true;
    choices.replaceChildren();
    choices.dataset["key"] = "";
    return;
  }
  choices.hidden = false;
  if (choices.dataset["key"] === key) return;
  choices.dataset["key"] = key;
  const colour = slotColour(slotOfTask(offer.taskId) ? scene.model.slots.get(slotOfTask(offer.taskId)!) : undefined);
  const toggle =
    others.length > 0
      ? h(
          "button",
          {
            type: "button",
            id: "other-cubes-toggle",
            class: "choice other-toggle",
            "aria-expanded": expanded ? "true" : "false",
            "aria-controls": "other-cubes",
            disabled: pending !== null,
          },
          "I took another cube",
        )
      : null;
  toggle?.addEventListener("click", () => {
    offer.showOthers = !expanded;
    if (!offer.showOthers && !offer.choices.includes(offer.chosen)) offer.chosen = offer.choices[0] ?? "";
    render();
  });
  fill(
    choices,
    h("p", { class: "choice-title", id: "choice-title" }, offer.started ? "The cube you took:" : "The cube you take:"),
    ...offer.choices.map((id) => cubeButton(offer, id, true)),
    toggle,
    expanded
      ? h(
          "div",
          { id: "other-cubes", class: "other-cubes", role: "group", "aria-label": `Other free ${colour || "fitting"} cubes` },
          h("p", { class: "choice-title" }, `Other free ${colour ? `${colour} ` : ""}cubes that fit this slot:`),
          ...others.map((o) => cubeButton(offer, o.id, false)),
        )
      : null,
  );
}

function updateWindows(): void {
  const offer = currentOffer();
  if (!offer) return;
  const now = executionNow();
  byId("task-window").textContent = offer.started
    ? "Started: press Done when the cube is in place"
    : `Start ${windowText(offer.startWindow, now)}`;
  byId("task-end-window").textContent = `Finish ${windowText(offer.endWindow, now)}`;
  // Seconds until the task may end at the earliest (negative once it may): for the browser test, which
  // works as a person would, never faster than the shortest duration.
  const current = byId("current");
  current.dataset["finishIn"] = (num(offer.endWindow?.lowerS) - now).toFixed(2);
  current.dataset["startIn"] = (num(offer.startWindow?.lowerS) - now).toFixed(2);
}

function renderNext(offer: Offer | undefined): void {
  const list = byId("next-tasks");
  const plan = execution?.plan;
  const origin = num(execution?.planOriginS);
  const statuses = new Map((execution?.tasks ?? []).map((t) => [t.taskId ?? "", t.status]));
  const timeline = (plan?.timelines ?? []).find((t) => t.workerId === workerId);
  const now = executionNow();
  const upcoming = [...(timeline?.tokens ?? [])]
    .filter((token) => token.value && token.value !== offer?.taskId && !offers.has(token.value))
    .filter((token) => {
      const status = statuses.get(token.value ?? "");
      return status !== "TASK_STATUS_DONE" && status !== "TASK_STATUS_RUNNING";
    })
    .sort((a, b) => num(a.expectedStartS) - num(b.expectedStartS))
    .slice(0, 5);
  if (upcoming.length === 0) {
    fill(list, h("li", { class: "none" }, execution ? "Nothing else planned for you." : "—"));
    return;
  }
  fill(
    list,
    ...upcoming.map((token) => {
      const label = slotOfTask(token.value);
      const colour = slotColour(label ? scene.model.slots.get(label) : undefined);
      const at = origin + num(token.expectedStartS);
      return h(
        "li",
        { "data-task": token.value ?? "" },
        h("span", { class: "swatch", style: `background:${cssColour(colour)}` }),
        h("span", { class: "next-slot" }, label ?? token.value ?? ""),
        h("span", { class: "next-colour" }, colour || "any colour"),
        h("span", { class: "next-when" }, `expected ${relativeSeconds(at, now)} (at ${fixed(at, 0)} s)`),
      );
    }),
  );
}

// ---------------------------------------------------------------------------------------------------------

async function main(): Promise<void> {
  byId("worker-name").textContent = workerId || "(no worker id)";
  document.title = `Tandem · ${workerId}`;
  byId("mosaic-zoom").append(mosaic.svg);
  byId("mosaic-picture").append(picture.svg);
  const start = byId<HTMLButtonElement>("start");
  const done = byId<HTMLButtonElement>("done");
  const refuse = byId<HTMLButtonElement>("refuse");
  start.addEventListener("click", () => {
    const offer = currentOffer();
    if (offer && !offer.started) report("TASK_EVENT_KIND_STARTED", offer);
  });
  done.addEventListener("click", () => {
    const offer = currentOffer();
    if (offer?.started) report("TASK_EVENT_KIND_FINISHED", offer);
  });
  refuse.addEventListener("click", () => {
    const offer = currentOffer();
    if (offer && !offer.started) report("TASK_EVENT_KIND_REFUSED", offer);
  });
  render();
  if (!workerId) {
    setStatus("This address names no worker: open /worker/<id>, e.g. /worker/human.");
    return;
  }
  setInterval(updateWindows, 500);
  caller = await resolveCaller((why) => setStatus(`Cannot reach the server: ${why}`));
  render();
  if (!canOperate(caller.role)) {
    setStatus(`This screen needs an operator's token to take tasks; this one is a ${caller.role}.`);
    showLink("disconnected", "read only");
    return;
  }
  scene.start();
  let failures = 0;
  for (;;) {
    const target = await findExecution();
    const began = performance.now();
    const outcome = await runSession(target);
    if (outcome === "stopped") {
      failures = 0;
      continue;
    }
    // A stream that broke soon after it opened backs off, up to 4 s.
    failures = performance.now() - began > 10000 ? 0 : failures + 1;
    const delay = Math.min(4000, 250 * 2 ** failures) * (0.75 + Math.random() * 0.5);
    await new Promise((resolve) => setTimeout(resolve, delay));
  }
}

void main();
