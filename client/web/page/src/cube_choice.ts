// Which cubes the worker screen lists for a started task, besides the one(s) the server offered: a person
// may take another cube that fits, and reports it in FINISHED's object_id (execution.proto). The server
// accepts a cube that exists, has every tag the slot requires, is in no slot, and that no other task in
// flight holds (core/execution/used_object.h); the screen lists only those, as far as the scene and the
// execution it sees tell.

import { position } from "./format";
import type { SceneObject, Slot, TaskProgress } from "./types";

/** True when `tags` has every key of `required` with the same value (no requirement: any tags). */
export function hasRequiredTags(tags: Record<string, string> | undefined, required: Record<string, string> | undefined): boolean {
  for (const [key, value] of Object.entries(required ?? {})) if (tags?.[key] !== value) return false;
  return true;
}

/**
 * The cubes another task in flight holds (dispatched or running, not `exceptTask`): the execution names the
 * cube a robot task's action picks; the server refuses them to anyone else.
 */
export function heldCubes(tasks: readonly TaskProgress[] | undefined, exceptTask: string): Set<string> {
  const held = new Set<string>();
  for (const task of tasks ?? []) {
    if (!task.objectId || task.taskId === exceptTask) continue;
    if (task.status === "TASK_STATUS_DISPATCHED" || task.status === "TASK_STATUS_RUNNING") held.add(task.objectId);
  }
  return held;
}

/**
 * The other cubes a person may take for `slot` instead of the `offered` ones: free, with the slot's required
 * tags, not offered, not held by another task in flight; the nearest to the slot first (then by id). None
 * without a slot (a task that is not a mosaic placement).
 */
export function otherCubes(
  objects: Iterable<SceneObject>,
  slot: Slot | undefined,
  offered: readonly string[],
  held: ReadonlySet<string>,
): SceneObject[] {
  if (!slot) return [];
  const at = position(slot.pose);
  const distance = (object: SceneObject): number => {
    const p = position(object.pose);
    return Math.hypot(p.x - at.x, p.y - at.y, p.z - at.z);
  };
  return [...objects]
    .filter((o) => o.id && o.state === "OBJECT_STATE_FREE" && !offered.includes(o.id) && !held.has(o.id))
    .filter((o) => hasRequiredTags(o.tags, slot.requiredTags))
    .sort((a, b) => distance(a) - distance(b) || a.id.localeCompare(b.id));
}

/**
 * The cube chosen once the lists change: `chosen` while it is still offered or listed, else the first
 * offered one ("" when none is).
 */
export function keptChoice(chosen: string, offered: readonly string[], others: readonly SceneObject[]): string {
  if (chosen && (offered.includes(chosen) || others.some((o) => o.id === chosen))) return chosen;
  return offered[0] ?? "";
}
