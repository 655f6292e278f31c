// The cell seen from above, in SVG: the table and obstacles, each slot with its label and required colour (as a
// fill and as a word), the cubes where the scene says they are, the robot's links, the human, and the running
// robot task's pick-to-place arrow. Drawn once per scene load; each change then updates its own element.

import { s, attrs } from "./dom";
import { cssColour, num, objectColour, position, slotColour, textOn, yaw } from "./format";
import type { SceneModel } from "./scene_live";
import type { HumanState, Obstacle, Pose, SceneObject, Slot, Vector3 } from "./types";

type Point = [number, number];
interface Point3 {
  x: number;
  y: number;
  z: number;
}

export interface SceneViewOptions {
  /**
   * "above": the cell frame as drawn from above, x to the right and y up (the robot at the bottom);
   * "human": turned half a turn, as the person at the table sees it (the robot across the table).
   */
  orientation: "above" | "human";
  /** What the view frames: the whole cell, the table, or the mosaic's slots. */
  fit: "cell" | "table" | "mosaic";
  robot: boolean;
  human: boolean;
  /** The view's accessible name. */
  label: string;
}

let instances = 0;

function rotate(q: Pose["orientation"], v: Point3): Point3 {
  if (!q) return v;
  const x = num(q.x), y = num(q.y), z = num(q.z), w = num(q.w, 1);
  // v' = v + w t + q × t with t = 2 q × v (q the vector part).
  const tx = 2 * (y * v.z - z * v.y);
  const ty = 2 * (z * v.x - x * v.z);
  const tz = 2 * (x * v.y - y * v.x);
  return {
    x: v.x + w * tx + (y * tz - z * ty),
    y: v.y + w * ty + (z * tx - x * tz),
    z: v.z + w * tz + (x * ty - y * tx),
  };
}

function hull(points: Point[]): Point[] {
  const sorted = [...points].sort((a, b) => a[0] - b[0] || a[1] - b[1]);
  if (sorted.length < 3) return sorted;
  const cross = (o: Point, a: Point, b: Point): number => (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
  const lower: Point[] = [];
  for (const p of sorted) {
    while (lower.length >= 2 && cross(lower[lower.length - 2]!, lower[lower.length - 1]!, p) <= 1e-12) lower.pop();
    lower.push(p);
  }
  const upper: Point[] = [];
  for (const p of [...sorted].reverse()) {
    while (upper.length >= 2 && cross(upper[upper.length - 2]!, upper[upper.length - 1]!, p) <= 1e-12) upper.pop();
    upper.push(p);
  }
  return [...lower.slice(0, -1), ...upper.slice(0, -1)];
}

/** The footprint (cell x, y) of a box of full extents `size` at `pose`: its corners' convex hull from above. */
function boxFootprint(pose: Pose | undefined, size: Vector3 | undefined): Point[] {
  const c = position(pose);
  const hx = num(size?.x) / 2, hy = num(size?.y) / 2, hz = num(size?.z) / 2;
  const corners: Point[] = [];
  for (const sx of [-1, 1])
    for (const sy of [-1, 1])
      for (const sz of [-1, 1]) {
        const r = rotate(pose?.orientation, { x: sx * hx, y: sy * hy, z: sz * hz });
        corners.push([c.x + r.x, c.y + r.y]);
      }
  return hull(corners);
}

export class SceneView {
  readonly svg: SVGSVGElement;
  private readonly id = ++instances;
  private readonly layers: Record<
    "obstacles" | "slots" | "arrows" | "cubes" | "slotText" | "robot" | "human",
    SVGGElement
  >;
  private readonly slotNodes = new Map<string, { rect: SVGRectElement; group: SVGGElement; text: SVGGElement }>();
  private readonly cubeNodes = new Map<string, SVGGElement>();
  private model: SceneModel | null = null;
  private side = 0.05;
  private highlightSlot = "";
  private highlightCubes = new Set<string>();
  private arrow: { objectId: string; slotLabel: string } | null = null;
  private toolPath: { x: number; y: number }[] = [];
  private robotPoints: Point3[] | null = null;

  constructor(private readonly options: SceneViewOptions) {
    this.svg = s("svg", {
      class: `scene-view scene-${options.fit}`,
      role: "img",
      "aria-label": options.label,
      preserveAspectRatio: "xMidYMid meet",
      viewBox: "-1 -1 2 2",
    });
    const arrowHead = `arrow-head-${this.id}`;
    this.svg.append(
      s(
        "defs",
        {},
        s(
          "marker",
          { id: arrowHead, viewBox: "0 0 10 10", refX: 8, refY: 5, markerWidth: 6, markerHeight: 6, orient: "auto-start-reverse" },
          s("path", { d: "M 0 0 L 10 5 L 0 10 z", class: "arrow-head" }),
        ),
      ),
    );
    this.layers = {
      obstacles: s("g", { class: "layer-obstacles" }),
      slots: s("g", { class: "layer-slots" }),
      cubes: s("g", { class: "layer-cubes" }),
      slotText: s("g", { class: "layer-slot-text", "aria-hidden": "true" }),
      arrows: s("g", { class: "layer-arrows", "data-marker": arrowHead }),
      robot: s("g", { class: "layer-robot" }),
      human: s("g", { class: "layer-human" }),
    };
    for (const layer of Object.values(this.layers)) this.svg.append(layer);
  }

  // Cell (x, y) to drawing coordinates.
  private at(x: number, y: number): Point {
    return this.options.orientation === "above" ? [x, -y] : [-x, y];
  }

  private points(footprint: Point[]): string {
    return footprint.map(([x, y]) => this.at(x, y).map((v) => v.toFixed(4)).join(",")).join(" ");
  }

  /** Draws the whole scene anew. */
  render(model: SceneModel): void {
    this.model = model;
    for (const layer of Object.values(this.layers)) layer.replaceChildren();
    this.slotNodes.clear();
    this.cubeNodes.clear();
    const slots = model.sortedSlots();
    this.side = this.slotSide(model, slots);
    for (const obstacle of model.scene.obstacles ?? []) this.layers.obstacles.append(this.obstacle(obstacle));
    for (const slot of slots) this.updateSlot(slot.label);
    for (const object of model.objects.values()) this.updateObject(object.id);
    this.drawRobot();
    this.setHuman(model.scene.human);
    this.drawArrow();
    this.fitView(model, slots);
    this.svg.dataset["sceneVersion"] = String(model.version);
    this.svg.dataset["slots"] = String(slots.length);
  }

  /** The scene changed: redraws what the change touched. */
  changed(kind: string | undefined, subject: string): void {
    if (!this.model) return;
    if (kind?.startsWith("SCENE_CHANGE_KIND_OBJECT_")) {
      this.updateObject(subject);
      // Placing a cube (or taking it out) fills (or empties) its slot: filled_by follows the objects.
      for (const label of this.model.touchedSlots) this.updateSlot(label);
      if (this.arrow?.objectId === subject) this.drawArrow();
    } else if (kind?.startsWith("SCENE_CHANGE_KIND_SLOT_")) {
      this.updateSlot(subject);
      this.svg.dataset["slots"] = String(this.model.slots.size);
    } else if (kind === "SCENE_CHANGE_KIND_HUMAN_MOVED") {
      this.setHuman(this.model.scene.human);
    }
    this.svg.dataset["sceneVersion"] = String(this.model.version);
  }

  private slotSide(model: SceneModel, slots: Slot[]): number {
    let cube = 0;
    for (const object of model.objects.values()) cube = Math.max(cube, num(object.size?.x), num(object.size?.y));
    let pitch = Infinity;
    for (let i = 0; i < slots.length; ++i)
      for (let j = i + 1; j < slots.length; ++j) {
        const a = position(slots[i]!.pose), b = position(slots[j]!.pose);
        const d = Math.max(Math.abs(a.x - b.x), Math.abs(a.y - b.y));
        if (d > 1e-6) pitch = Math.min(pitch, d);
      }
    const wanted = cube > 0 ? cube * 1.1 : 0.05;
    return Number.isFinite(pitch) ? Math.min(wanted, pitch * 0.94) : wanted;
  }

  private fitView(model: SceneModel, slots: Slot[]): void {
    const xs: number[] = [];
    const ys: number[] = [];
    const add = (x: number, y: number, margin = 0): void => {
      for (const [dx, dy] of [[-margin, -margin], [margin, margin]] as Point[]) {
        const [px, py] = this.at(x + dx, y + dy);
        xs.push(px);
        ys.push(py);
      }
    };
    const fit = this.options.fit;
    if (fit === "mosaic" && slots.length > 0) {
      for (const slot of slots) {
        const p = position(slot.pose);
        add(p.x, p.y, this.side);
      }
    } else {
      for (const obstacle of model.scene.obstacles ?? []) {
        if (fit === "table" && obstacle.id !== "table") continue;
        for (const [x, y] of this.footprint(obstacle)) add(x, y);
      }
      for (const object of model.objects.values()) {
        const p = position(object.pose);
        add(p.x, p.y, this.side);
      }
      for (const slot of slots) {
        const p = position(slot.pose);
        add(p.x, p.y, this.side);
      }
      if (fit === "cell") {
        const base = position(model.scene.robotBase);
        add(base.x, base.y, 0.15);
        if (this.options.human && model.scene.human) {
          const human = position(model.scene.human.pose);
          add(human.x, human.y, 0.3);
        }
      }
    }
    if (xs.length === 0) {
      attrs(this.svg, { viewBox: "-1 -1 2 2" });
      return;
    }
    const pad = fit === "mosaic" ? this.side * 0.3 : 0.04;
    const minX = Math.min(...xs) - pad, maxX = Math.max(...xs) + pad;
    const minY = Math.min(...ys) - pad, maxY = Math.max(...ys) + pad;
    attrs(this.svg, { viewBox: [minX, minY, maxX - minX, maxY - minY].map((v) => v.toFixed(4)).join(" ") });
  }

  private footprint(obstacle: Obstacle): Point[] {
    const shape = obstacle.shape;
    if (shape?.box) return boxFootprint(obstacle.pose, shape.box.size);
    const c = position(obstacle.pose);
    const circle = (r: number): Point[] => [[c.x - r, c.y - r], [c.x + r, c.y + r]];
    if (shape?.sphere) return circle(num(shape.sphere.radius));
    if (shape?.cylinder) {
      const r = num(shape.cylinder.radius);
      const axis = rotate(obstacle.pose?.orientation, { x: 0, y: 0, z: 1 });
      if (Math.abs(axis.z) > 0.999) return circle(r);
      return boxFootprint(obstacle.pose, { x: 2 * r, y: 2 * r, z: num(shape.cylinder.length) });
    }
    return [];
  }

  private obstacle(obstacle: Obstacle): SVGElement {
    const shape = obstacle.shape;
    const kind = obstacle.id === "table" ? "table" : "obstacle";
    const title = s("title", {}, obstacle.id);
    const c = position(obstacle.pose);
    const [cx, cy] = this.at(c.x, c.y);
    const circle = (r: number): SVGElement =>
      s("circle", { cx, cy, r, class: kind, "data-obstacle": obstacle.id }, title);
    if (shape?.sphere) return circle(num(shape.sphere.radius));
    if (shape?.cylinder) {
      const axis = rotate(obstacle.pose?.orientation, { x: 0, y: 0, z: 1 });
      if (Math.abs(axis.z) > 0.999) return circle(num(shape.cylinder.radius));
    }
    return s("polygon", { points: this.points(this.footprint(obstacle)), class: kind, "data-obstacle": obstacle.id }, title);
  }

  /** (Re)draws one slot from the model; removes it when the model has none by that label. */
  updateSlot(label: string): void {
    const slot = this.model?.slots.get(label);
    const existing = this.slotNodes.get(label);
    if (!slot) {
      existing?.group.remove();
      existing?.text.remove();
      this.slotNodes.delete(label);
      return;
    }
    const colour = slotColour(slot);
    const p = position(slot.pose);
    const [cx, cy] = this.at(p.x, p.y);
    const side = this.side;
    let node = existing;
    if (!node) {
      const rect = s("rect", { class: "slot-square", "vector-effect": "non-scaling-stroke" });
      const group = s("g", { class: "slot" }, rect, s("title", {}));
      const text = s("g", { class: "slot-text" });
      node = { rect, group, text };
      this.slotNodes.set(label, node);
      this.layers.slots.append(group);
      this.layers.slotText.append(text);
    }
    const filled = (slot.filledBy ?? "") !== "";
    attrs(node.group, {
      "data-slot": label,
      "data-color": colour,
      "data-filled": filled ? "true" : "false",
      "data-filled-by": slot.filledBy ?? "",
      class: `slot${filled ? " filled" : ""}${label === this.highlightSlot ? " highlight" : ""}`,
    });
    attrs(node.rect, { x: cx - side / 2, y: cy - side / 2, width: side, height: side, fill: cssColour(colour) });
    const title = node.group.querySelector("title");
    if (title) title.textContent = `slot ${label}: ${colour || "any colour"}${filled ? `, filled by ${slot.filledBy}` : ", empty"}`;
    const ink = filled ? textOn(objectColour(this.model?.objects.get(slot.filledBy ?? "")) || colour) : textOn(colour);
    node.text.replaceChildren(
      s("text", { x: cx, y: cy - side * 0.06, "font-size": side * 0.34, class: "slot-label", fill: ink }, label),
      s("text", { x: cx, y: cy + side * 0.3, "font-size": side * 0.22, class: "slot-colour", fill: ink }, colour || "any"),
    );
  }

  /** Where a cube is drawn: in its slot when placed, at its pose otherwise. */
  private cubePlace(object: SceneObject): Pose | undefined {
    if (object.state === "OBJECT_STATE_PLACED" && object.slotLabel) {
      const slot = this.model?.slots.get(object.slotLabel);
      if (slot?.pose) return { position: slot.pose.position, orientation: object.pose?.orientation };
    }
    return object.pose;
  }

  /** (Re)draws one object from the model; removes it when the model has none by that id. */
  updateObject(id: string): void {
    const object = this.model?.objects.get(id);
    const existing = this.cubeNodes.get(id);
    if (!object) {
      existing?.remove();
      this.cubeNodes.delete(id);
      return;
    }
    const colour = objectColour(object);
    const state =
      object.state === "OBJECT_STATE_PLACED" ? "placed" : object.state === "OBJECT_STATE_GRASPED" ? "grasped" : "free";
    const group = existing ?? s("g", {});
    if (!existing) {
      this.cubeNodes.set(id, group);
      this.layers.cubes.append(group);
    }
    const pose = this.cubePlace(object);
    const size = state === "placed" ? { x: this.side * 0.82, y: this.side * 0.82, z: 0 } : object.size;
    const p = position(pose);
    const [cx, cy] = this.at(p.x, p.y);
    const classes = ["cube", state];
    if (this.highlightCubes.has(id)) classes.push("choice");
    attrs(group, {
      class: classes.join(" "),
      "data-object": id,
      "data-x": p.x.toFixed(3),
      "data-y": p.y.toFixed(3),
      "data-state": state,
      "data-color": colour,
      "data-in-slot": state === "placed" ? object.slotLabel ?? "" : undefined,
    });
    const children: SVGElement[] = [
      s("polygon", {
        points: this.points(boxFootprint(pose, size)),
        fill: cssColour(colour),
        class: "cube-body",
        "vector-effect": "non-scaling-stroke",
      }),
      s("title", {}, `${id}: ${colour || "no colour"}, ${state}${state === "placed" ? ` in ${object.slotLabel}` : ""}`),
    ];
    if (state !== "placed") {
      const side = Math.max(num(object.size?.x), 0.02);
      children.push(
        s("text", { x: cx, y: cy + side * 0.09, "font-size": side * 0.26, class: "cube-colour", fill: textOn(colour) }, colour),
      );
    }
    group.replaceChildren(...children);
  }

  /** The robot's link origins (cell frame), root to tool; null hides it. */
  setRobot(points: Point3[] | null): void {
    this.robotPoints = points;
    this.drawRobot();
  }

  private drawRobot(): void {
    const layer = this.layers.robot;
    layer.replaceChildren();
    if (!this.options.robot || !this.model) return;
    const base = position(this.model.scene.robotBase);
    const [bx, by] = this.at(base.x, base.y);
    layer.append(
      s("rect", { x: bx - 0.06, y: by - 0.06, width: 0.12, height: 0.12, class: "robot-base", "vector-effect": "non-scaling-stroke" }),
    );
    const points = this.robotPoints;
    if (!points || points.length === 0) {
      layer.dataset["links"] = "0";
      return;
    }
    const drawn = points.map((p) => this.at(p.x, p.y));
    layer.append(
      s("polyline", {
        points: drawn.map(([x, y]) => `${x.toFixed(4)},${y.toFixed(4)}`).join(" "),
        class: "robot-arm",
        "vector-effect": "non-scaling-stroke",
      }),
    );
    for (const [x, y] of drawn) layer.append(s("circle", { cx: x, cy: y, r: 0.012, class: "robot-joint" }));
    const [tx, ty] = drawn[drawn.length - 1]!;
    layer.append(s("circle", { cx: tx, cy: ty, r: 0.02, class: "robot-tool" }));
    layer.append(s("text", { x: bx, y: by + (this.options.orientation === "above" ? 0.1 : -0.08), class: "robot-name", "font-size": 0.045 }, "robot"));
    layer.dataset["links"] = String(points.length);
  }

  setHuman(human: HumanState | undefined): void {
    const layer = this.layers.human;
    layer.replaceChildren();
    if (!this.options.human || !human?.pose) return;
    const p = position(human.pose);
    const heading = yaw(human.pose);
    const [cx, cy] = this.at(p.x, p.y);
    const [hx, hy] = this.at(p.x + Math.cos(heading) * 0.32, p.y + Math.sin(heading) * 0.32);
    layer.append(
      s(
        "g",
        { class: "human", "data-human-x": p.x.toFixed(3), "data-human-y": p.y.toFixed(3), "data-human-yaw": heading.toFixed(3) },
        s("title", {}, `human at x ${p.x.toFixed(2)} m, y ${p.y.toFixed(2)} m`),
        s("circle", { cx, cy, r: 0.2, class: "human-body", "vector-effect": "non-scaling-stroke" }),
        s("line", { x1: cx, y1: cy, x2: hx, y2: hy, class: "human-heading", "vector-effect": "non-scaling-stroke" }),
        s("text", { x: cx, y: cy + 0.015, class: "human-name", "font-size": 0.06 }, "human"),
      ),
    );
  }

  /** The running robot task: an arrow from the cube it picks to its slot, and the path its tool follows
   * (seen from above); nulls and an empty path clear them. */
  setTaskArrow(objectId: string | null, slotLabel: string | null, toolPath: Vector3[] = []): void {
    this.arrow = objectId && slotLabel ? { objectId, slotLabel } : null;
    this.toolPath = toolPath.map((p) => ({ x: num(p.x), y: num(p.y) }));
    this.drawArrow();
  }

  private drawArrow(): void {
    const layer = this.layers.arrows;
    layer.replaceChildren();
    if (this.toolPath.length >= 2) {
      const points = this.toolPath.map((p) => this.at(p.x, p.y).join(",")).join(" ");
      layer.append(
        s(
          "polyline",
          { points, class: "tool-path", "vector-effect": "non-scaling-stroke", "data-points": String(this.toolPath.length) },
          s("title", {}, "the path of the robot's tool in its running task"),
        ),
      );
    }
    const arrow = this.arrow;
    const object = arrow ? this.model?.objects.get(arrow.objectId) : undefined;
    const slot = arrow ? this.model?.slots.get(arrow.slotLabel) : undefined;
    if (!arrow || !object || !slot) return;
    const a = position(object.pose), b = position(slot.pose);
    const [x1, y1] = this.at(a.x, a.y);
    const [x2, y2] = this.at(b.x, b.y);
    layer.append(
      s(
        "line",
        {
          x1, y1, x2, y2,
          class: "task-arrow",
          "marker-end": `url(#${layer.dataset["marker"] ?? ""})`,
          "vector-effect": "non-scaling-stroke",
          "data-arrow-object": arrow.objectId,
          "data-arrow-slot": arrow.slotLabel,
        },
        s("title", {}, `robot: ${arrow.objectId} to ${arrow.slotLabel}`),
      ),
    );
  }

  /** Marks one slot and the cubes that may go there (the worker screen). */
  setHighlight(slotLabel: string, objectIds: string[]): void {
    const before = [this.highlightSlot, ...this.highlightCubes];
    this.highlightSlot = slotLabel;
    this.highlightCubes = new Set(objectIds);
    if (!this.model) return;
    for (const label of new Set([before[0] ?? "", slotLabel])) if (label) this.updateSlot(label);
    for (const id of new Set([...before.slice(1), ...objectIds])) this.updateObject(id);
  }
}
