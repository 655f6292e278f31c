// The plan against reality: one row per worker of the current plan, each token as its expected span inside its
// flexible window (start window and end window drawn as bands), what happened (TaskProgress's actual start and
// end) drawn over it, replans as vertical lines, now as a line. The axis is execution time: the plan's times
// are relative to Execution.planOriginS. The plan the execution started with (Execution.initialPlan, its times
// from the execution's start) is drawn as a thin line under each row: planned against executed after replans.

import { s } from "./dom";
import { fixed, num, shortTask } from "./format";
import type { Execution, TaskProgress, Token } from "./types";

const WIDTH = 1000;
const LEFT = 86;
const RIGHT = 16;
const TOP = 32;
const ROW = 54;
const AXIS = 34;

function niceStep(range: number): number {
  const steps = [0.5, 1, 2, 5, 10, 15, 20, 30, 60, 120, 300, 600, 1200, 1800, 3600];
  for (const step of steps) if (range / step <= 10) return step;
  return 7200;
}

export class GanttChart {
  readonly svg: SVGSVGElement;

  constructor() {
    this.svg = s("svg", {
      class: "gantt",
      role: "img",
      "aria-label": "Gantt chart: the current plan per worker, what happened, replans",
      viewBox: `0 0 ${WIDTH} 120`,
      preserveAspectRatio: "xMinYMin meet",
    });
  }

  render(execution: Execution | null): void {
    this.svg.replaceChildren();
    if (!execution) {
      this.svg.setAttribute("viewBox", `0 0 ${WIDTH} 60`);
      this.svg.append(s("text", { x: 10, y: 34, class: "gantt-empty" }, "no execution yet"));
      this.svg.dataset["rows"] = "0";
      return;
    }
    const origin = num(execution.planOriginS);
    const now = num(execution.nowS);
    const timelines = (execution.plan?.timelines ?? []).filter((t) => (t.workerId ?? "") !== "");
    const workers: string[] = timelines.map((t) => t.workerId ?? "");
    const tasks = execution.tasks ?? [];
    for (const task of tasks) if (task.workerId && !workers.includes(task.workerId)) workers.push(task.workerId);
    const progress = new Map<string, TaskProgress>();
    for (const task of tasks) if (task.taskId) progress.set(task.taskId, task);
    const initial = (execution.initialPlan?.timelines ?? []).filter((t) => (t.workerId ?? "") !== "");
    const replans = (execution.history ?? []).filter((e) => e.kind === "EXECUTION_EVENT_KIND_REPLANNED").map((e) => num(e.timeS));

    // The axis: every expected end, observed time and replan, with a little room.
    let end = 1;
    for (const timeline of timelines)
      for (const token of timeline.tokens ?? []) end = Math.max(end, origin + num(token.expectedEndS));
    for (const timeline of initial) for (const token of timeline.tokens ?? []) end = Math.max(end, num(token.expectedEndS));
    for (const task of tasks) end = Math.max(end, num(task.actualEndS, -1), num(task.actualStartS, -1));
    for (const t of replans) end = Math.max(end, t);
    const running = execution.state === "EXECUTION_STATE_RUNNING";
    if (running) end = Math.max(end, now);
    end *= 1.05;
    const scale = (WIDTH - LEFT - RIGHT) / end;
    const x = (t: number): number => LEFT + Math.max(0, Math.min(end, t)) * scale;
    const height = TOP + workers.length * ROW + AXIS;
    this.svg.setAttribute("viewBox", `0 0 ${WIDTH} ${height}`);
    this.svg.dataset["rows"] = String(workers.length);

    workers.forEach((worker, row) => {
      const y = TOP + row * ROW;
      const group = s("g", { class: "gantt-row", "data-worker": worker });
      group.append(
        s("rect", { x: LEFT, y, width: WIDTH - LEFT - RIGHT, height: ROW - 6, class: `gantt-lane ${row % 2 ? "odd" : "even"}` }),
        s("text", { x: 8, y: y + ROW / 2, class: "gantt-worker" }, worker),
      );
      const timeline = timelines.find((t) => t.workerId === worker);
      for (const token of timeline?.tokens ?? []) group.append(this.token(token, origin, y, x, end));
      for (const token of initial.find((t) => t.workerId === worker)?.tokens ?? []) {
        const from = num(token.expectedStartS);
        const to = num(token.expectedEndS);
        group.append(
          s(
            "rect",
            { x: x(from), y: y + 40, width: Math.max(1, x(to) - x(from) - 1), height: 4, class: "gantt-initial", "data-task": token.value ?? "" },
            s("title", {}, `${token.value}: first planned ${fixed(from)}–${fixed(to)} s`),
          ),
        );
      }
      for (const task of tasks) {
        if (task.workerId !== worker) continue;
        const start = num(task.actualStartS, -1);
        if (start < 0) continue;
        const finish = num(task.actualEndS, -1);
        const stop = finish >= 0 ? finish : running ? now : start;
        group.append(
          s(
            "rect",
            {
              x: x(start),
              y: y + 25,
              width: Math.max(2, x(stop) - x(start)),
              height: 10,
              class: `gantt-actual${finish >= 0 ? "" : " running"}`,
              "data-task": task.taskId ?? "",
            },
            s("title", {}, `${task.taskId}: ran ${fixed(start)}–${finish >= 0 ? fixed(finish) : "now"} s`),
          ),
        );
      }
      this.svg.append(group);
    });

    // Axis and ticks.
    const axisY = TOP + workers.length * ROW + 4;
    const axis = s("g", { class: "gantt-axis" });
    axis.append(s("line", { x1: LEFT, y1: axisY, x2: WIDTH - RIGHT, y2: axisY }));
    const step = niceStep(end);
    for (let t = 0; t <= end + 1e-9; t += step) {
      axis.append(
        s("line", { x1: x(t), y1: axisY, x2: x(t), y2: axisY + 5 }),
        s("text", { x: x(t), y: axisY + 18, class: "gantt-tick" }, `${Number(t.toFixed(1))}`),
      );
    }
    axis.append(s("text", { x: WIDTH - RIGHT, y: axisY + 30, class: "gantt-unit" }, "execution time, s"));
    this.svg.append(axis);

    replans.forEach((t, index) => {
      // Labels of replans close together are staggered.
      const close = index > 0 && x(t) - x(replans[index - 1]!) < 52;
      this.svg.append(
        s(
          "g",
          { class: "gantt-replan", "data-replan": t.toFixed(2) },
          s("line", { x1: x(t), y1: TOP - 26, x2: x(t), y2: axisY }),
          s("text", { x: x(t) + 3, y: close && index % 2 ? TOP - 16 : TOP - 6 }, "replan"),
          s("title", {}, `replanned at ${fixed(t)} s`),
        ),
      );
    });
    if (running) {
      this.svg.append(
        s("g", { class: "gantt-now" }, s("line", { x1: x(now), y1: TOP - 4, x2: x(now), y2: axisY }), s("title", {}, `now: ${fixed(now)} s`)),
      );
    }
  }

  private token(token: Token, origin: number, y: number, x: (t: number) => number, end: number): SVGElement {
    const startLow = origin + num(token.start?.lowerS);
    const startHigh = origin + num(token.start?.upperS, Infinity);
    const endLow = origin + num(token.end?.lowerS);
    const endHigh = origin + num(token.end?.upperS, Infinity);
    const expectedStart = origin + num(token.expectedStartS);
    const expectedEnd = origin + num(token.expectedEndS);
    const clip = (t: number): number => (Number.isFinite(t) ? t : end);
    const name = shortTask(token.value);
    return s(
      "g",
      { class: "gantt-token", "data-task": token.value ?? "" },
      s("title", {}, `${token.value}: start in [${fixed(startLow)}, ${fixed(startHigh)}] s, end in [${fixed(endLow)}, ${fixed(endHigh)}] s, expected ${fixed(expectedStart)}–${fixed(expectedEnd)} s`),
      // The whole flexible window, then the start and end windows as bands above and below.
      s("rect", { x: x(startLow), y: y + 4, width: Math.max(1, x(clip(endHigh)) - x(startLow)), height: ROW - 14, class: "gantt-window" }),
      s("rect", { x: x(startLow), y: y + 4, width: Math.max(1, x(clip(startHigh)) - x(startLow)), height: 5, class: "gantt-start-window" }),
      s("rect", { x: x(endLow), y: y + ROW - 15, width: Math.max(1, x(clip(endHigh)) - x(endLow)), height: 5, class: "gantt-end-window" }),
      s("rect", { x: x(expectedStart), y: y + 10, width: Math.max(1, x(expectedEnd) - x(expectedStart)), height: 28, class: "gantt-planned" }),
      s("text", { x: x(expectedStart) + 3, y: y + 21, class: "gantt-label" }, name),
    );
  }
}
