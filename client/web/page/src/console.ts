// The console (page "/"): the cell live from WatchScene, the newest execution live from WatchExecution (its
// metrics, Gantt chart and event log), and the operator's controls: plan the stored mosaic, start an
// execution, cancel it, resume one a server's stop interrupted. A viewer sees everything and can press
// nothing.

import { call, canOperate, describe, liveExecution, LiveStream, onUnauthenticated, setToken, type LinkState } from "./api";
import { askForToken, resolveCaller } from "./auth";
import { byId, fill, h } from "./dom";
import {
  cssColour,
  enumWords,
  eventIsWarning,
  eventWords,
  fixed,
  isTerminal,
  num,
  position,
  shortTask,
  slotColour,
  slotOfTask,
} from "./format";
import { GanttChart } from "./gantt";
import { LiveScene, type SceneModel } from "./scene_live";
import { SceneView } from "./scene_view";
import {
  CLOCK_MODES,
  PROCESS_STRATEGIES,
  type CallerInfo,
  type ComputeFkResponse,
  type Execution,
  type ExecutionResponse,
  type ListExecutionsResponse,
  type PlanProcessResponse,
  type ProcessPlan,
  type WatchExecutionResponse,
} from "./types";

// ---------------------------------------------------------------------------------------------------------
// State

let caller: CallerInfo | null = null;
let execution: Execution | null = null;
let watched: { id: string; stream: LiveStream<WatchExecutionResponse> } | null = null;
let busy = "";
let sceneLink: LinkState = "connecting";
let firstDrawn = false;
// Safety holds seen as the metrics' safety stop time grows: the history has no event of its own for them.
const holds = new Map<string, { timeS: number; heldS: number }[]>();

const cellView = new SceneView({ orientation: "above", fit: "cell", robot: true, human: true, label: "The cell from above" });
const mosaicView = new SceneView({ orientation: "above", fit: "mosaic", robot: false, human: false, label: "The mosaic: slots and cubes" });
const gantt = new GanttChart();

const scene = new LiveScene({
  loaded: (model) => {
    cellView.render(model);
    mosaicView.render(model);
    updateArrow();
    summariseScene(model);
    requestFk(model);
    if (!firstDrawn) {
      firstDrawn = true;
      performance.mark("tandem-scene-drawn");
      document.body.dataset["sceneDrawn"] = "true";
    }
  },
  changed: (model, change) => {
    const kind = change.kind;
    cellView.changed(kind, change.subject ?? "");
    mosaicView.changed(kind, change.subject ?? "");
    if (kind === "SCENE_CHANGE_KIND_ROBOT_MOVED") requestFk(model);
    if (kind?.startsWith("SCENE_CHANGE_KIND_SLOT_") || kind?.startsWith("SCENE_CHANGE_KIND_OBJECT_")) summariseScene(model);
  },
  state: (state, detail) => {
    sceneLink = state;
    showConnection(state, detail);
    if (state === "connected") void pollExecutions();
  },
});

// ---------------------------------------------------------------------------------------------------------
// Connection and caller

function showConnection(state: LinkState, detail: string): void {
  const element = byId("connection");
  element.dataset["state"] = state;
  element.textContent = state === "connected" ? "connected" : state === "connecting" ? "connecting…" : "disconnected";
  element.title = detail || state;
  const why = byId("connection-detail");
  why.textContent = state === "disconnected" && detail ? detail : "";
}

function showCaller(): void {
  const element = byId("caller");
  if (!caller) {
    element.textContent = "";
    return;
  }
  element.textContent = caller.accessControl ? `${caller.name || "caller"} (${caller.role})` : "access control off: everyone is admin";
  element.dataset["role"] = caller.role;
  byId("change-token").hidden = !caller.accessControl;
  updateControls();
}

let resolving: Promise<void> | null = null;

/** Asks who this page is (once at a time), with the token dialog when the server wants a token. */
function refreshCaller(): Promise<void> {
  resolving ??= resolveCaller((why) => showConnection("disconnected", why))
    .then((found) => {
      caller = found;
      showCaller();
    })
    .finally(() => {
      resolving = null;
    });
  return resolving;
}

// ---------------------------------------------------------------------------------------------------------
// The cell

let fkBusy = false;
let fkAgain = false;

/** The robot's links at the scene's configuration (RobotService/ComputeFk); one call in flight at a time. */
function requestFk(model: SceneModel): void {
  const configuration = model.scene.robot;
  if (!configuration?.positions?.length) {
    cellView.setRobot(null);
    return;
  }
  if (fkBusy) {
    fkAgain = true;
    return;
  }
  fkBusy = true;
  call<ComputeFkResponse>("tandem.v1.RobotService/ComputeFk", { configuration, allLinks: true })
    .then((response) => {
      const points = (response.links ?? []).map((link) => position(link.pose));
      if (response.tool?.pose) points.push(position(response.tool.pose));
      cellView.setRobot(points);
      byId("robot-note").textContent = "";
    })
    .catch((error: unknown) => {
      byId("robot-note").textContent = `robot not drawn: ${describe(error)}`;
    })
    .finally(() => {
      fkBusy = false;
      if (fkAgain) {
        fkAgain = false;
        requestFk(scene.model);
      }
    });
}

function summariseScene(model: SceneModel): void {
  const slots = [...model.slots.values()];
  const filled = slots.filter((slot) => (slot.filledBy ?? "") !== "").length;
  byId("scene-name").textContent = model.scene.name ? `scene ${model.scene.name}` : "no scene";
  const summary = byId("scene-summary");
  summary.textContent = `${filled} of ${slots.length} slots filled · ${model.objects.size} objects · version ${model.version}`;
  summary.dataset["filled"] = String(filled);
  summary.dataset["slots"] = String(slots.length);
  const colours = new Map<string, number>();
  for (const slot of slots) colours.set(slotColour(slot), (colours.get(slotColour(slot)) ?? 0) + 1);
  fill(
    byId("legend"),
    ...[...colours.entries()].map(([colour, count]) =>
      h("li", {}, h("span", { class: "swatch", "data-color": colour, style: `background:${cssColour(colour)}` }), `${colour || "any"}: ${count} ${count === 1 ? "slot" : "slots"}`),
    ),
  );
}


/** The robot's running task: an arrow from the cube it picks to the slot of its task, and its tool's path. */
function updateArrow(): void {
  const robotWorkers = robotWorkerIds(execution?.plan);
  const task = (execution?.tasks ?? []).find(
    (t) => robotWorkers.has(t.workerId ?? "") && (t.status === "TASK_STATUS_RUNNING" || t.status === "TASK_STATUS_DISPATCHED") && t.objectId,
  );
  const slot = slotOfTask(task?.taskId);
  cellView.setTaskArrow(task?.objectId ?? null, slot ?? null, task?.toolPath ?? []);
  mosaicView.setTaskArrow(task?.objectId ?? null, slot ?? null);
}

/** Workers whose tokens are partially controllable (robots); "robot" when the plan says nothing. */
function robotWorkerIds(plan: ProcessPlan | undefined): Set<string> {
  const ids = new Set<string>();
  for (const timeline of plan?.timelines ?? []) {
    if (!timeline.workerId) continue;
    if ((timeline.tokens ?? []).some((t) => t.controllability === "CONTROLLABILITY_PARTIALLY_CONTROLLABLE")) ids.add(timeline.workerId);
  }
  if (ids.size === 0) ids.add("robot");
  return ids;
}

// ---------------------------------------------------------------------------------------------------------
// Executions

async function pollExecutions(): Promise<void> {
  if (sceneLink !== "connected") return;
  try {
    const list = await call<ListExecutionsResponse>("tandem.v1.ExecutionService/ListExecutions", { pageSize: 1 });
    const newest = list.executions?.[0];
    if (newest?.id && newest.id !== watched?.id) watch(newest.id);
    else if (!newest && !watched) showExecution(null);
  } catch {
    // The scene stream shows that the server is away; the next poll tries again.
  }
}

function watch(id: string): void {
  watched?.stream.stop();
  const stream = liveExecution(id, showExecution, {
    onEnd: () => (isTerminal(execution?.state) && execution?.id === id ? "stop" : "retry"),
    onState: (state) => {
      byId("execution-link").textContent = state === "connected" ? "live" : state === "connecting" ? "connecting…" : "reconnecting…";
      byId("execution-link").dataset["state"] = state;
    },
  });
  watched = { id, stream };
  stream.start();
}

function showExecution(next: Execution | null): void {
  if (next && execution && execution.id === next.id) trackHolds(execution, next);
  execution = next;
  const state = byId("execution-state");
  const summary = byId("execution-summary");
  if (!next) {
    state.textContent = "none";
    state.dataset["state"] = "";
    summary.textContent = "No execution yet: plan the mosaic and start one.";
    gantt.render(null);
    fill(byId("metrics"));
    fill(byId("event-log"));
    updateControls();
    return;
  }
  const stateName = next.state ?? "EXECUTION_STATE_UNSPECIFIED";
  state.textContent = stateName.replace("EXECUTION_STATE_", "");
  state.dataset["state"] = stateName;
  summary.textContent =
    `execution ${next.id} · ${enumWords(next.clock, "CLOCK_MODE_")} clock · now ${fixed(num(next.nowS))} s` +
    (next.failure ? ` · ${next.failure}` : "");
  summary.dataset["executionId"] = next.id ?? "";
  showMetrics(next);
  gantt.render(next);
  showLog(next);
  updateArrow();
  updateControls();
}

function trackHolds(before: Execution, after: Execution): void {
  const was = num(before.metrics?.safetyStopTimeS);
  const now = num(after.metrics?.safetyStopTimeS);
  if (now > was + 1e-3) {
    const list = holds.get(after.id ?? "") ?? [];
    list.push({ timeS: num(after.nowS), heldS: now - was });
    holds.set(after.id ?? "", list);
  }
}

function showMetrics(next: Execution): void {
  const m = next.metrics ?? {};
  const process = num(m.processTimeS);
  const planned = num(m.plannedMakespanS);
  const over = planned > 0 ? ` (${process >= planned ? "+" : ""}${fixed((100 * (process - planned)) / planned, 0)} %)` : "";
  const rows: [string, string, string][] = [
    ["processTimeS", "Process time vs planned makespan", `${fixed(process)} s of ${fixed(planned)} s planned${process > 0 ? over : ""}`],
    ["robotHumanTime", "Robot / human time", `${fixed(num(m.robotTimeS))} s / ${fixed(num(m.humanTimeS))} s`],
    ["idleTimePercent", "Idle time", `${fixed(num(m.idleTimePercent))} %`],
    ["concurrentTimePercent", "Concurrent time", `${fixed(num(m.concurrentTimePercent))} %`],
    ["safetyStopTimeS", "Safety stop", `${fixed(num(m.safetyStopTimeS))} s`],
    ["robotDistanceRad", "Robot distance", `${fixed(num(m.robotDistanceRad), 2)} rad`],
    ["replans", "Replans", String(m.replans ?? 0)],
    ["tasksOutsideBounds", "Tasks outside their bounds", String(m.tasksOutsideBounds ?? 0)],
  ];
  fill(byId("metrics"), ...rows.flatMap(([key, name, value]) => [h("dt", {}, name), h("dd", { "data-metric": key }, value)]));
}

function showLog(next: Execution): void {
  type Line = { timeS: number; kind: string; words: string; what: string; detail: string; warning: boolean };
  const lines: Line[] = (next.history ?? []).map((event) => ({
    timeS: num(event.timeS),
    kind: event.kind ?? "",
    words: eventWords(event.kind),
    what: [event.taskId ? `task ${shortTask(event.taskId)}` : "", event.workerId ? `(${event.workerId})` : ""].filter(Boolean).join(" "),
    detail: event.detail ?? "",
    warning: eventIsWarning(event.kind),
  }));
  for (const hold of holds.get(next.id ?? "") ?? []) {
    lines.push({
      timeS: hold.timeS,
      kind: "safety-hold",
      words: "safety hold",
      what: "robot",
      detail: `held ${fixed(hold.heldS)} s by speed-and-separation monitoring`,
      warning: true,
    });
  }
  // Newest first; the history is in order, so a stable sort keeps same-time events as they came, reversed.
  const ordered = lines.map((line, index) => ({ line, index })).sort((a, b) => b.line.timeS - a.line.timeS || b.index - a.index);
  fill(
    byId("event-log"),
    ...ordered.map(({ line }) =>
      h(
        "li",
        { "data-kind": line.kind, class: line.warning ? "warning" : "" },
        h("span", { class: "log-time" }, `${fixed(line.timeS)} s`),
        h("span", { class: "log-kind" }, line.words),
        h("span", { class: "log-what" }, line.what),
        h("span", { class: "log-detail" }, line.detail),
      ),
    ),
  );
  byId("event-count").textContent = `${lines.length} events`;
}

// ---------------------------------------------------------------------------------------------------------
// Operator controls

function running(): boolean {
  return execution !== null && !isTerminal(execution.state);
}

function updateControls(): void {
  const operate = caller !== null && canOperate(caller.role);
  const readOnly = caller !== null && !operate;
  byId("read-only-note").hidden = !readOnly;
  const plan = byId<HTMLButtonElement>("plan-mosaic");
  const start = byId<HTMLButtonElement>("start-execution");
  const cancel = byId<HTMLButtonElement>("cancel-execution");
  plan.disabled = !operate || busy !== "";
  start.disabled = !operate || busy !== "" || running();
  cancel.disabled = !operate || busy !== "" || !running();
  const resume = byId<HTMLButtonElement>("resume-execution");
  resume.hidden = execution?.state !== "EXECUTION_STATE_INTERRUPTED";
  resume.disabled = !operate || busy !== "" || resume.hidden;
  byId<HTMLSelectElement>("strategy").disabled = !operate;
  byId<HTMLSelectElement>("clock").disabled = !operate;
  start.title = running() ? "an execution is running" : "";
}

function setBusy(what: string): void {
  busy = what;
  byId("control-status").textContent = what ? `${what}…` : "";
  byId("control-status").dataset["busy"] = what ? "true" : "false";
  updateControls();
}

function report(text: string, error = false): void {
  const element = byId("control-status");
  element.textContent = text;
  element.classList.toggle("error", error);
}

async function planMosaic(): Promise<void> {
  setBusy("planning the mosaic");
  const strategy = byId<HTMLSelectElement>("strategy").value;
  try {
    const response = await call<PlanProcessResponse>("tandem.v1.PlannerService/PlanProcess", { mosaic: {}, strategy });
    setBusy("");
    showPlan(response);
    report("planned");
  } catch (error) {
    setBusy("");
    report(describe(error), true);
  }
}

function showPlan(response: PlanProcessResponse): void {
  const makespan = num(response.plan?.objectives?.makespanS);
  const lower = num(response.lowerBoundS);
  const gap = lower > 0 ? (100 * (makespan - lower)) / lower : NaN;
  const workers = (response.plan?.timelines ?? []).filter((t) => t.workerId);
  const element = byId("plan-result");
  fill(
    element,
    h(
      "dl",
      { class: "plan-figures" },
      h("dt", {}, "Makespan"),
      h("dd", { "data-plan": "makespan" }, `${fixed(makespan)} s`),
      h("dt", {}, "Lower bound"),
      h("dd", { "data-plan": "lower-bound" }, `${fixed(lower)} s`),
      h("dt", {}, "Gap"),
      h("dd", { "data-plan": "gap" }, Number.isNaN(gap) ? "–" : `${fixed(gap)} %`),
      h("dt", {}, "Planning time"),
      h("dd", {}, `${fixed(num(response.statistics?.planningTimeS), 2)} s${response.statistics?.searchComplete ? " (search complete)" : ""}`),
      h("dt", {}, "Robot durations"),
      h("dd", {}, enumWords(response.durationsSource, "DURATIONS_SOURCE_")),
    ),
    h("h3", {}, "Allocation"),
    h(
      "ul",
      { class: "allocation" },
      ...workers.map((timeline) => {
        const tasks = (timeline.tokens ?? []).map((t) => shortTask(t.value));
        return h(
          "li",
          { "data-worker": timeline.workerId ?? "", "data-tasks": String(tasks.length) },
          h("strong", {}, `${timeline.workerId}: ${tasks.length} tasks`),
          ` ${tasks.join(", ")}`,
        );
      }),
    ),
  );
  element.dataset["planned"] = "true";
}

async function startExecution(): Promise<void> {
  setBusy("starting an execution (planning the mosaic)");
  const processStrategy = byId<HTMLSelectElement>("strategy").value;
  const clock = byId<HTMLSelectElement>("clock").value;
  try {
    const response = await call<ExecutionResponse>("tandem.v1.ExecutionService/StartExecution", { mosaic: {}, processStrategy, clock });
    setBusy("");
    report(`started ${response.execution?.id ?? ""}`);
    if (response.execution?.id) {
      showExecution(response.execution);
      watch(response.execution.id);
    }
  } catch (error) {
    setBusy("");
    report(describe(error), true);
  }
}

async function cancelExecution(): Promise<void> {
  if (!execution?.id) return;
  setBusy("cancelling");
  try {
    const response = await call<ExecutionResponse>("tandem.v1.ExecutionService/CancelExecution", { executionId: execution.id });
    setBusy("");
    report(`cancelled ${execution.id}`);
    if (response.execution) showExecution(response.execution);
  } catch (error) {
    setBusy("");
    report(describe(error), true);
  }
}

// An execution the server's stop interrupted goes on under its id: its done tasks kept, the rest planned
// anew (ResumeExecution); the worker screens join it as they join any running execution.
async function resumeExecution(): Promise<void> {
  if (!execution?.id) return;
  const id = execution.id;
  setBusy("resuming (planning the rest)");
  try {
    const response = await call<ExecutionResponse>("tandem.v1.ExecutionService/ResumeExecution", { executionId: id });
    setBusy("");
    report(`resumed ${id}`);
    if (response.execution) showExecution(response.execution);
    watch(id);
  } catch (error) {
    setBusy("");
    report(describe(error), true);
  }
}

function setUpControls(): void {
  const strategy = byId<HTMLSelectElement>("strategy");
  fill(strategy, ...PROCESS_STRATEGIES.map((name) => h("option", { value: name }, enumWords(name, "PROCESS_STRATEGY_"))));
  const clock = byId<HTMLSelectElement>("clock");
  fill(clock, ...CLOCK_MODES.map((name) => h("option", { value: name, selected: name === "CLOCK_MODE_REAL" }, enumWords(name, "CLOCK_MODE_"))));
  byId("plan-mosaic").addEventListener("click", () => void planMosaic());
  byId("start-execution").addEventListener("click", () => void startExecution());
  byId("cancel-execution").addEventListener("click", () => void cancelExecution());
  byId("resume-execution").addEventListener("click", () => void resumeExecution());
  byId("change-token").addEventListener("click", () => {
    void askForToken("Type another token for this browser.").then((token) => {
      setToken(token);
      void refreshCaller();
    });
  });
  updateControls();
}

// ---------------------------------------------------------------------------------------------------------

async function main(): Promise<void> {
  byId("cell-view").append(cellView.svg);
  byId("mosaic-view").append(mosaicView.svg);
  byId("gantt").append(gantt.svg);
  gantt.render(null);
  setUpControls();
  showConnection("connecting", "");
  onUnauthenticated(() => {
    void refreshCaller();
  });
  await refreshCaller();
  scene.start();
  // A newer execution (started elsewhere) is taken up within 2 s.
  setInterval(() => void pollExecutions(), 2000);
}

void main();
