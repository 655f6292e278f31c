// Which cubes the worker screen lists as "I took another cube" (src/cube_choice.ts).
import { test } from "node:test";
import assert from "node:assert/strict";
import { hasRequiredTags, heldCubes, keptChoice, otherCubes } from "../src/cube_choice.ts";

const at = (x, y) => ({ position: { x, y, z: 0.775 }, orientation: { x: 0, y: 0, z: 0, w: 1 } });
const cube = (id, color, x, y, state = "OBJECT_STATE_FREE", slotLabel) => ({
  id,
  kind: "OBJECT_KIND_CUBE",
  tags: { color },
  pose: at(x, y),
  state,
  ...(slotLabel ? { slotLabel } : {}),
});
// mosaic-4's cubes, and slot B2 (blue).
const objects = () => [
  cube("cube-blue-01", "blue", -0.4, 0.43),
  cube("cube-blue-02", "blue", 0.4, 0.43),
  cube("cube-orange-01", "orange", 0.0, 0.26),
  cube("cube-white-01", "white", 0.0, 0.86),
];
const B2 = { label: "B2", pose: at(0.03, 0.58), requiredTags: { color: "blue" } };
const ids = (list) => list.map((o) => o.id);

test("hasRequiredTags: every required key with its value; no requirement takes any tags", () => {
  assert.equal(hasRequiredTags({ color: "blue" }, { color: "blue" }), true);
  assert.equal(hasRequiredTags({ color: "blue", size: "s" }, { color: "blue" }), true);
  assert.equal(hasRequiredTags({ color: "orange" }, { color: "blue" }), false);
  assert.equal(hasRequiredTags({ color: "blue" }, { color: "blue", size: "s" }), false);
  assert.equal(hasRequiredTags(undefined, { color: "blue" }), false);
  assert.equal(hasRequiredTags(undefined, undefined), true);
  assert.equal(hasRequiredTags({ color: "white" }, {}), true);
});

test("otherCubes lists the free cubes with the slot's tags, not the offered one", () => {
  assert.deepEqual(ids(otherCubes(objects(), B2, ["cube-blue-02"], new Set())), ["cube-blue-01"]);
  // Nothing of another colour, even free.
  assert.deepEqual(ids(otherCubes(objects(), { ...B2, requiredTags: { color: "white" } }, ["cube-white-01"], new Set())), []);
});

test("otherCubes leaves out placed and grasped cubes and those another task in flight holds", () => {
  const scene = objects();
  scene[0] = cube("cube-blue-01", "blue", -0.4, 0.43, "OBJECT_STATE_PLACED", "A1");
  assert.deepEqual(ids(otherCubes(scene, B2, ["cube-blue-02"], new Set())), []);
  scene[0] = cube("cube-blue-01", "blue", -0.4, 0.43, "OBJECT_STATE_GRASPED");
  assert.deepEqual(ids(otherCubes(scene, B2, ["cube-blue-02"], new Set())), []);
  assert.deepEqual(ids(otherCubes(objects(), B2, ["cube-blue-02"], new Set(["cube-blue-01"]))), []);
  // No state (unknown) is not free.
  assert.deepEqual(ids(otherCubes([{ id: "c", tags: { color: "blue" }, pose: at(0, 0) }], B2, [], new Set())), []);
});

test("otherCubes: nearest to the slot first, then by id; none without a slot", () => {
  const scene = [...objects(), cube("cube-blue-03", "blue", 0.1, 0.6), cube("cube-blue-04", "blue", 0.1, 0.56), cube("cube-blue-00", "blue", 0.1, 0.56)];
  assert.deepEqual(ids(otherCubes(scene, B2, [], new Set())), ["cube-blue-00", "cube-blue-04", "cube-blue-03", "cube-blue-02", "cube-blue-01"]);
  assert.deepEqual(otherCubes(scene, undefined, [], new Set()), []);
});

test("heldCubes: the cubes of the other tasks dispatched or running, not done or pending ones, not this task's", () => {
  const tasks = [
    { taskId: "PickPlace_A1", workerId: "robot", status: "TASK_STATUS_RUNNING", objectId: "cube-blue-01" },
    { taskId: "PickPlace_A2", workerId: "robot", status: "TASK_STATUS_DISPATCHED", objectId: "cube-orange-01" },
    { taskId: "PickPlace_B1", workerId: "robot", status: "TASK_STATUS_DONE", objectId: "cube-white-01" },
    { taskId: "PickPlace_B3", workerId: "robot", status: "TASK_STATUS_PENDING", objectId: "cube-red-01" },
    { taskId: "PickPlace_B2", workerId: "human", status: "TASK_STATUS_RUNNING", objectId: "cube-blue-02" },
    { taskId: "PickPlace_C1", workerId: "human", status: "TASK_STATUS_RUNNING", objectId: "" },
  ];
  assert.deepEqual([...heldCubes(tasks, "PickPlace_B2")].sort(), ["cube-blue-01", "cube-orange-01"]);
  assert.deepEqual([...heldCubes(undefined, "PickPlace_B2")], []);
});

test("keptChoice keeps a cube still offered or listed, else falls back to the first offered", () => {
  const others = [cube("cube-blue-01", "blue", -0.4, 0.43)];
  assert.equal(keptChoice("cube-blue-01", ["cube-blue-02"], others), "cube-blue-01");
  assert.equal(keptChoice("cube-blue-02", ["cube-blue-02"], []), "cube-blue-02");
  // Taken meanwhile: no longer listed.
  assert.equal(keptChoice("cube-blue-01", ["cube-blue-02"], []), "cube-blue-02");
  assert.equal(keptChoice("", ["cube-blue-02"], others), "cube-blue-02");
  assert.equal(keptChoice("cube-blue-01", [], []), "");
});
