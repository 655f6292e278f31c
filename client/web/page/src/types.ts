// The tandem.v1 messages the page reads, in protobuf's JSON mapping (proto/tandem/v1/*.proto): lowerCamelCase
// names, enums as their names, int64 as strings, doubles as numbers or "Infinity"/"-Infinity"/"NaN". Every
// field is optional here: a message field that is unset is absent, and the page never trusts a field to be
// there.

/** A double in the JSON mapping: a number, or a string for the non-finite values. */
export type JsonDouble = number | string;

export interface Vector3 {
  x?: JsonDouble;
  y?: JsonDouble;
  z?: JsonDouble;
}

export interface Quaternion {
  x?: JsonDouble;
  y?: JsonDouble;
  z?: JsonDouble;
  w?: JsonDouble;
}

export interface Pose {
  position?: Vector3;
  orientation?: Quaternion;
}

export interface Shape {
  box?: { size?: Vector3 };
  cylinder?: { radius?: JsonDouble; length?: JsonDouble };
  sphere?: { radius?: JsonDouble };
}

export type ObjectState = "OBJECT_STATE_UNSPECIFIED" | "OBJECT_STATE_FREE" | "OBJECT_STATE_GRASPED" | "OBJECT_STATE_PLACED";

export interface SceneObject {
  id: string;
  kind?: string;
  tags?: Record<string, string>;
  pose?: Pose;
  size?: Vector3;
  state?: ObjectState;
  slotLabel?: string;
}

export interface Slot {
  label: string;
  pose?: Pose;
  requiredTags?: Record<string, string>;
  filledBy?: string;
}

export interface Obstacle {
  id: string;
  shape?: Shape;
  pose?: Pose;
}

export interface RobotConfiguration {
  jointNames?: string[];
  positions?: JsonDouble[];
}

export interface HumanState {
  pose?: Pose;
}

export interface Scene {
  name?: string;
  robotBase?: Pose;
  obstacles?: Obstacle[];
  objects?: SceneObject[];
  slots?: Slot[];
  robot?: RobotConfiguration;
  human?: HumanState;
  version?: string;
  guarded?: boolean;
}

export interface GetSceneResponse {
  scene?: Scene;
}

export type SceneChangeKind =
  | "SCENE_CHANGE_KIND_UNSPECIFIED"
  | "SCENE_CHANGE_KIND_IMPORTED"
  | "SCENE_CHANGE_KIND_OBJECT_CREATED"
  | "SCENE_CHANGE_KIND_OBJECT_UPDATED"
  | "SCENE_CHANGE_KIND_OBJECT_DELETED"
  | "SCENE_CHANGE_KIND_SLOT_CREATED"
  | "SCENE_CHANGE_KIND_SLOT_UPDATED"
  | "SCENE_CHANGE_KIND_SLOT_DELETED"
  | "SCENE_CHANGE_KIND_ROBOT_MOVED"
  | "SCENE_CHANGE_KIND_HUMAN_MOVED";

export interface WatchSceneResponse {
  version?: string;
  kind?: SceneChangeKind;
  subject?: string;
  object?: SceneObject;
  slot?: Slot;
  robot?: RobotConfiguration;
  human?: HumanState;
}

export interface LinkPose {
  link?: string;
  pose?: Pose;
}

export interface ComputeFkResponse {
  tool?: LinkPose;
  links?: LinkPose[];
}

// process.proto

export interface TimeInterval {
  lowerS?: JsonDouble;
  upperS?: JsonDouble;
}

export interface Token {
  value?: string;
  start?: TimeInterval;
  end?: TimeInterval;
  duration?: TimeInterval;
  controllability?: string;
  expectedStartS?: JsonDouble;
  expectedEndS?: JsonDouble;
}

export interface Timeline {
  stateVariable?: string;
  workerId?: string;
  tokens?: Token[];
}

export interface Objectives {
  makespanS?: JsonDouble;
  synergyS?: JsonDouble;
}

export interface ProcessPlan {
  timelines?: Timeline[];
  objectives?: Objectives;
}

export interface Worker {
  id?: string;
  kind?: string;
}

export interface ProcessModel {
  name?: string;
  workers?: Worker[];
  tasks?: { id?: string }[];
}

// planner.proto

export const PROCESS_STRATEGIES = [
  "PROCESS_STRATEGY_OPTIMIZED",
  "PROCESS_STRATEGY_DEPTH_FIRST",
  "PROCESS_STRATEGY_HR_BALANCING",
  "PROCESS_STRATEGY_WEIGHTED_A_STAR",
  "PROCESS_STRATEGY_FEASIBLE",
  "PROCESS_STRATEGY_FIXED_DURATION",
] as const;
export type ProcessStrategy = (typeof PROCESS_STRATEGIES)[number];

export interface PlanProcessResponse {
  plan?: ProcessPlan;
  lowerBoundS?: JsonDouble;
  statistics?: { planningTimeS?: JsonDouble; searchComplete?: boolean };
  model?: ProcessModel;
  durationsSource?: string;
}

// execution.proto

export const CLOCK_MODES = ["CLOCK_MODE_REAL", "CLOCK_MODE_VIRTUAL"] as const;
export type ClockMode = (typeof CLOCK_MODES)[number] | "CLOCK_MODE_UNSPECIFIED";

export type ExecutionState =
  | "EXECUTION_STATE_UNSPECIFIED"
  | "EXECUTION_STATE_RUNNING"
  | "EXECUTION_STATE_REPLANNING"
  | "EXECUTION_STATE_SUCCEEDED"
  | "EXECUTION_STATE_FAILED"
  | "EXECUTION_STATE_CANCELLED"
  | "EXECUTION_STATE_INTERRUPTED";

export interface ExecutionMetrics {
  processTimeS?: JsonDouble;
  robotTimeS?: JsonDouble;
  humanTimeS?: JsonDouble;
  idleTimePercent?: JsonDouble;
  concurrentTimePercent?: JsonDouble;
  safetyStopTimeS?: JsonDouble;
  robotDistanceRad?: JsonDouble;
  replans?: number;
  plannedMakespanS?: JsonDouble;
  tasksOutsideBounds?: number;
}

export type TaskStatus =
  | "TASK_STATUS_UNSPECIFIED"
  | "TASK_STATUS_PENDING"
  | "TASK_STATUS_DISPATCHED"
  | "TASK_STATUS_RUNNING"
  | "TASK_STATUS_DONE";

export interface TaskProgress {
  taskId?: string;
  workerId?: string;
  status?: TaskStatus;
  startWindow?: TimeInterval;
  endWindow?: TimeInterval;
  actualStartS?: JsonDouble;
  actualEndS?: JsonDouble;
  objectId?: string;
  /** A dispatched or running robot task: where its tool goes (cell frame). */
  toolPath?: Vector3[];
}

export interface ExecutionEvent {
  timeS?: JsonDouble;
  kind?: string;
  taskId?: string;
  workerId?: string;
  detail?: string;
}

export interface Execution {
  id?: string;
  state?: ExecutionState;
  plan?: ProcessPlan;
  metrics?: ExecutionMetrics;
  failure?: string;
  tasks?: TaskProgress[];
  history?: ExecutionEvent[];
  planOriginS?: JsonDouble;
  clock?: ClockMode;
  nowS?: JsonDouble;
  initialPlan?: ProcessPlan;
}

export interface ExecutionResponse {
  execution?: Execution;
}

export interface WatchExecutionResponse {
  execution?: Execution;
  description?: string;
}

export interface ListExecutionsResponse {
  executions?: Execution[];
  nextPageToken?: string;
}

export type TaskEventKind =
  | "TASK_EVENT_KIND_STARTED"
  | "TASK_EVENT_KIND_FINISHED"
  | "TASK_EVENT_KIND_FAILED"
  | "TASK_EVENT_KIND_REFUSED";

export interface ConnectWorkerRequest {
  executionId?: string;
  workerId?: string;
  taskId?: string;
  event?: TaskEventKind;
  timeS?: number;
  message?: string;
  objectId?: string;
  sequence?: string;
}

export interface ConnectWorkerResponse {
  taskId?: string;
  startWindow?: TimeInterval;
  endWindow?: TimeInterval;
  objectId?: string;
  stop?: boolean;
  stopReason?: string;
  objectChoices?: string[];
  acknowledgedSequence?: string;
  rejected?: { sequence?: string; code?: number; message?: string };
  withdrawnTaskId?: string;
  withdrawnReason?: string;
}

// The bridge's /api/caller (web_contract.md, "Auth").
export type Role = "none" | "viewer" | "operator" | "admin";

export interface CallerInfo {
  role: Role;
  name: string;
  accessControl: boolean;
}
