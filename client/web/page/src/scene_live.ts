// The stored scene, kept live: GetScene when WatchScene (re)opens, then each change applied in place; an
// import reloads the whole scene.

import { call, LiveStream, type LinkState } from "./api";
import { num } from "./format";
import type { GetSceneResponse, Scene, SceneObject, Slot, WatchSceneResponse } from "./types";

/** The scene as the page knows it: the last GetScene with every later change applied. */
export class SceneModel {
  scene: Scene = {};
  version = -1;
  readonly objects = new Map<string, SceneObject>();
  readonly slots = new Map<string, Slot>();
  /** The slots whose filled_by the last applied change moved (a cube placed or taken out). */
  touchedSlots: string[] = [];

  load(scene: Scene | undefined): void {
    this.scene = scene ?? {};
    this.version = num(this.scene.version, 0);
    this.objects.clear();
    for (const object of this.scene.objects ?? []) this.objects.set(object.id, object);
    this.slots.clear();
    for (const slot of this.scene.slots ?? []) this.slots.set(slot.label, slot);
  }

  /**
   * Applies one change. "reload" for an import (the whole scene is new), "stale" for a change the loaded
   * scene already holds, "applied" otherwise.
   */
  apply(change: WatchSceneResponse): "reload" | "stale" | "applied" {
    const version = num(change.version, 0);
    if (version <= this.version) return "stale";
    if (change.kind === "SCENE_CHANGE_KIND_IMPORTED") return "reload";
    this.version = version;
    this.scene.version = change.version;
    this.touchedSlots = [];
    const subject = change.subject ?? "";
    switch (change.kind) {
      case "SCENE_CHANGE_KIND_OBJECT_CREATED":
      case "SCENE_CHANGE_KIND_OBJECT_UPDATED":
        if (change.object) this.placeObject(change.object.id, change.object);
        break;
      case "SCENE_CHANGE_KIND_OBJECT_DELETED":
        this.placeObject(subject, undefined);
        break;
      case "SCENE_CHANGE_KIND_SLOT_CREATED":
      case "SCENE_CHANGE_KIND_SLOT_UPDATED":
        if (change.slot) this.slots.set(change.slot.label, change.slot);
        break;
      case "SCENE_CHANGE_KIND_SLOT_DELETED":
        this.slots.delete(subject);
        break;
      case "SCENE_CHANGE_KIND_ROBOT_MOVED":
        if (change.robot) this.scene.robot = change.robot;
        break;
      case "SCENE_CHANGE_KIND_HUMAN_MOVED":
        if (change.human) this.scene.human = change.human;
        break;
      default:
        break;
    }
    this.scene.objects = [...this.objects.values()];
    this.scene.slots = [...this.slots.values()];
    return "applied";
  }

  /**
   * Sets (or, with undefined, deletes) an object. A slot's filled_by is derived from the objects placed in it
   * (the store keeps one column), so an object's change is also its slots' change: no slot change comes.
   */
  private placeObject(id: string, object: SceneObject | undefined): void {
    const before = this.objects.get(id);
    if (object) this.objects.set(id, object);
    else this.objects.delete(id);
    const placedIn = (o: SceneObject | undefined): string =>
      o && o.state === "OBJECT_STATE_PLACED" && o.slotLabel ? o.slotLabel : "";
    const was = placedIn(before);
    const now = placedIn(object);
    if (was === now) return;
    const left = was ? this.slots.get(was) : undefined;
    if (left && left.filledBy === id) {
      left.filledBy = "";
      this.touchedSlots.push(was);
    }
    const entered = now ? this.slots.get(now) : undefined;
    if (entered) {
      entered.filledBy = id;
      this.touchedSlots.push(now);
    }
  }

  /** Slots in label order: columns by letters, rows by number. */
  sortedSlots(): Slot[] {
    return [...this.slots.values()].sort((a, b) => a.label.localeCompare(b.label, undefined, { numeric: true }));
  }
}

export interface SceneListener {
  /** The whole scene was (re)loaded. */
  loaded(model: SceneModel): void;
  /** One change was applied. */
  changed(model: SceneModel, change: WatchSceneResponse): void;
  state(state: LinkState, detail: string): void;
}

/** WatchScene with GetScene on every (re)connect and import. */
export class LiveScene {
  readonly model = new SceneModel();
  private stream: LiveStream<WatchSceneResponse> | null = null;
  private reloading: Promise<void> | null = null;
  private pending: WatchSceneResponse[] = [];

  constructor(private readonly listener: SceneListener) {}

  start(): void {
    this.stream = new LiveStream<WatchSceneResponse>({
      path: "/api/stream/tandem.v1.SceneService/WatchScene",
      body: () => ({}),
      // Changes committed between the stream's start and GetScene's read are in both: apply() skips them.
      onOpen: async () => {
        await this.load();
      },
      onMessage: (change) => this.take(change),
      onState: (state, detail) => this.listener.state(state, detail),
      baseDelayMs: 200,
      maxDelayMs: 3000,
    }).start();
  }

  stop(): void {
    this.stream?.stop();
  }

  private async load(): Promise<void> {
    const response = await call<GetSceneResponse>("tandem.v1.SceneService/GetScene", {});
    this.model.load(response.scene);
    this.listener.loaded(this.model);
  }

  private take(change: WatchSceneResponse): void {
    if (this.reloading) {
      this.pending.push(change);
      return;
    }
    const result = this.model.apply(change);
    if (result === "applied") this.listener.changed(this.model, change);
    else if (result === "reload") this.reload();
  }

  private reload(): void {
    this.reloading = this.load()
      .catch(() => {
        // The stream is still open; its next reconnect loads again. Drop it now so that it does.
        this.stream?.reconnect();
      })
      .finally(() => {
        this.reloading = null;
        const pending = this.pending;
        this.pending = [];
        for (const change of pending) this.take(change);
      });
  }
}
