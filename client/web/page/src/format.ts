// Small pure helpers shared by both pages: numbers from the JSON mapping, names in words, colours.

import type { JsonDouble, Pose, Slot, SceneObject, TimeInterval } from "./types";

/** A JSON-mapping double as a number ("Infinity" and friends included); `fallback` when absent or unreadable. */
export function num(value: JsonDouble | undefined | null, fallback = 0): number {
  if (value === undefined || value === null) return fallback;
  if (typeof value === "number") return value;
  if (value === "Infinity") return Infinity;
  if (value === "-Infinity") return -Infinity;
  const parsed = Number(value);
  return Number.isNaN(parsed) && value !== "NaN" ? fallback : parsed;
}

/** A number with `digits` decimals, "∞" for an infinite one, "–" for none. */
export function fixed(value: number | undefined, digits = 1): string {
  if (value === undefined || Number.isNaN(value)) return "–";
  if (!Number.isFinite(value)) return value > 0 ? "∞" : "−∞";
  return value.toFixed(digits);
}

export function position(pose: Pose | undefined): { x: number; y: number; z: number } {
  const p = pose?.position;
  return { x: num(p?.x), y: num(p?.y), z: num(p?.z) };
}

/** Rotation about z (radians) of a pose's quaternion: the heading seen from above. */
export function yaw(pose: Pose | undefined): number {
  const q = pose?.orientation;
  if (!q) return 0;
  const x = num(q.x), y = num(q.y), z = num(q.z), w = num(q.w, 1);
  return Math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z));
}

/** The slot a mosaic task places into: "PickPlace_B3" -> "B3" (core/process/mosaic_model.cc). */
export function slotOfTask(taskId: string | undefined): string | undefined {
  const prefix = "PickPlace_";
  if (!taskId || !taskId.startsWith(prefix) || taskId.length === prefix.length) return undefined;
  return taskId.slice(prefix.length);
}

/** A task's short name: the slot label for a mosaic task, the id otherwise. */
export function shortTask(taskId: string | undefined): string {
  return slotOfTask(taskId) ?? taskId ?? "";
}

/** The colour a slot requires, or an object carries, by name ("blue"); "" without one. */
export function colourName(tags: Record<string, string> | undefined): string {
  return tags?.["color"] ?? tags?.["colour"] ?? "";
}

export function slotColour(slot: Slot | undefined): string {
  return colourName(slot?.requiredTags);
}

export function objectColour(object: SceneObject | undefined): string {
  return colourName(object?.tags);
}

// Colours the scenes use, as drawn; any other name is drawn as CSS knows it, or grey when CSS does not.
const KNOWN: Record<string, string> = {
  blue: "#1f5fbf",
  orange: "#f08a24",
  white: "#f7f7f2",
  red: "#d03030",
  green: "#2f9e44",
  yellow: "#f2d22e",
  black: "#222222",
  grey: "#888888",
  gray: "#888888",
};

export function cssColour(name: string): string {
  const known = KNOWN[name.toLowerCase()];
  if (known) return known;
  if (name && typeof CSS !== "undefined" && CSS.supports("color", name)) return name;
  return "#9a9a9a";
}

/** Dark text on light colours, light text on dark ones. */
export function textOn(name: string): string {
  const light = new Set(["white", "yellow", "orange"]);
  return light.has(name.toLowerCase()) ? "#111111" : "#ffffff";
}

/** An enum value without its type's prefix, in lower case words: "EXECUTION_STATE_RUNNING" -> "running". */
export function enumWords(value: string | undefined, prefix: string): string {
  if (!value) return "unknown";
  const bare = value.startsWith(prefix) ? value.slice(prefix.length) : value;
  return bare.toLowerCase().replace(/_/g, " ");
}

const EVENT_WORDS: Record<string, string> = {
  EXECUTION_EVENT_KIND_DISPATCHED: "dispatched",
  EXECUTION_EVENT_KIND_STARTED: "started",
  EXECUTION_EVENT_KIND_FINISHED: "finished",
  EXECUTION_EVENT_KIND_FAILED: "failed",
  EXECUTION_EVENT_KIND_REFUSED: "refused",
  EXECUTION_EVENT_KIND_OVERRUN: "overrun",
  EXECUTION_EVENT_KIND_ACTION_RETRY: "robot action retried",
  EXECUTION_EVENT_KIND_REALLOCATED: "re-allocated",
  EXECUTION_EVENT_KIND_REPLANNED: "replanned",
  EXECUTION_EVENT_KIND_SUCCEEDED: "succeeded",
  EXECUTION_EVENT_KIND_ABORTED: "aborted",
  EXECUTION_EVENT_KIND_CANCELLED: "cancelled",
  EXECUTION_EVENT_KIND_REOPENED: "reopened",
  EXECUTION_EVENT_KIND_WITHDRAWN: "withdrawn",
};

export function eventWords(kind: string | undefined): string {
  return (kind && EVENT_WORDS[kind]) ?? enumWords(kind, "EXECUTION_EVENT_KIND_");
}

/** Events a supervisor should notice, drawn in the log's warning colour. */
export function eventIsWarning(kind: string | undefined): boolean {
  return [
    "EXECUTION_EVENT_KIND_FAILED",
    "EXECUTION_EVENT_KIND_REFUSED",
    "EXECUTION_EVENT_KIND_OVERRUN",
    "EXECUTION_EVENT_KIND_ACTION_RETRY",
    "EXECUTION_EVENT_KIND_REALLOCATED",
    "EXECUTION_EVENT_KIND_REPLANNED",
    "EXECUTION_EVENT_KIND_ABORTED",
    "EXECUTION_EVENT_KIND_CANCELLED",
    "EXECUTION_EVENT_KIND_REOPENED",
    "EXECUTION_EVENT_KIND_WITHDRAWN",
  ].includes(kind ?? "");
}

export function isTerminal(state: string | undefined): boolean {
  return (
    state === "EXECUTION_STATE_SUCCEEDED" ||
    state === "EXECUTION_STATE_FAILED" ||
    state === "EXECUTION_STATE_CANCELLED" ||
    state === "EXECUTION_STATE_INTERRUPTED"
  );
}

/** Seconds from now in words: "in 4 s", "now", "3 s ago"; "any time" for an infinite bound. */
export function relativeSeconds(at: number, now: number): string {
  if (!Number.isFinite(at)) return at > 0 ? "any time" : "any time before";
  const delta = at - now;
  if (Math.abs(delta) < 0.5) return "now";
  const amount = Math.abs(delta) < 10 ? Math.abs(delta).toFixed(1) : Math.round(Math.abs(delta)).toString();
  return delta > 0 ? `in ${amount} s` : `${amount} s ago`;
}

/** When to start (or finish), relative to now: "now, within 12 s", "in 3.5 s to 6.2 s", "in 3.0 s or later", ... */
export function windowText(window: TimeInterval | undefined, now: number): string {
  if (!window) return "any time";
  const low = num(window.lowerS);
  const high = num(window.upperS, Infinity);
  const from = low - now < 0.5 ? "now" : relativeSeconds(low, now);
  if (!Number.isFinite(high)) return from === "now" ? "now or later (no deadline)" : `${from} or later (no deadline)`;
  if (high < now) return `now: the window closed ${relativeSeconds(high, now).replace(" ago", "")} ago`;
  const until = relativeSeconds(high, now);
  if (from === "now") return until === "now" ? "now" : `now, within ${until.replace(/^in /, "")}`;
  return `${from} to ${until.replace(/^in /, "")}`;
}
