// The page's side of tandem-web's HTTP contract (notes/web_contract.md): unary calls as POST /api/<service>/<Method>
// with protobuf-JSON bodies, server streams as server-sent events read with fetch() (EventSource can neither
// POST nor send a header), the caller's token from localStorage, and HTTP errors as readable messages.

import type { CallerInfo, Execution, ExecutionResponse, Role, WatchExecutionResponse } from "./types";

export const TOKEN_KEY = "tandem.token";

// ---------------------------------------------------------------------------------------------------------
// Token

type TokenListener = () => void;
const tokenListeners = new Set<TokenListener>();
let authListener: ((error: ApiError) => void) | null = null;

export function getToken(): string | null {
  try {
    const token = localStorage.getItem(TOKEN_KEY);
    return token && token.length > 0 ? token : null;
  } catch {
    return null;
  }
}

/** Stores (or, with null, forgets) the caller's token; streams waiting for one go on. */
export function setToken(token: string | null): void {
  try {
    if (token) localStorage.setItem(TOKEN_KEY, token);
    else localStorage.removeItem(TOKEN_KEY);
  } catch {
    // Storage refused (private mode): the token lives as long as the page does.
    memoryToken = token;
  }
  for (const listener of [...tokenListeners]) listener();
}
let memoryToken: string | null = null;

function currentToken(): string | null {
  return getToken() ?? memoryToken;
}

/** Resolves on the next setToken(), or when `signal` aborts. */
export function tokenChanged(signal?: AbortSignal): Promise<void> {
  return new Promise((resolve) => {
    const done = (): void => {
      tokenListeners.delete(done);
      signal?.removeEventListener("abort", done);
      resolve();
    };
    tokenListeners.add(done);
    signal?.addEventListener("abort", done, { once: true });
  });
}

/** Called with every 401 an /api call gets: the page asks for a token. */
export function onUnauthenticated(listener: (error: ApiError) => void): void {
  authListener = listener;
}

function requestHeaders(json: boolean): Headers {
  const headers = new Headers();
  if (json) headers.set("Content-Type", "application/json");
  headers.set("Accept", json ? "application/json, text/event-stream" : "application/json");
  const token = currentToken();
  if (token) headers.set("Authorization", `Bearer ${token}`);
  return headers;
}

// ---------------------------------------------------------------------------------------------------------
// Errors

const STATUS_WORDS: Record<number, string> = {
  0: "tandem-web cannot be reached",
  400: "the request was refused",
  401: "an access token is needed",
  403: "not allowed for this caller",
  404: "not found",
  409: "not possible now",
  429: "the server is busy",
  500: "the server failed",
  501: "not available on this server",
  502: "tandem-web got no answer from the server",
  503: "the server cannot be reached",
  504: "the call timed out",
};

/** An /api call that failed: its HTTP status, the gRPC code name and message the bridge gave. */
export class ApiError extends Error {
  constructor(
    readonly status: number,
    readonly codeName: string,
    readonly grpcCode: number,
    readonly detail: string,
    readonly method: string,
  ) {
    const words = STATUS_WORDS[status] ?? `HTTP ${status}`;
    const code = codeName ? ` (${codeName})` : "";
    super(detail ? `${words}${code}: ${detail}` : `${words}${code}`);
    this.name = "ApiError";
  }
}

export function isAbort(error: unknown): boolean {
  return error instanceof DOMException && error.name === "AbortError";
}

/** A readable sentence for any failure. */
export function describe(error: unknown): string {
  if (error instanceof ApiError) return error.message;
  if (error instanceof Error) return error.message;
  return String(error);
}

async function errorOf(response: Response, method: string): Promise<ApiError> {
  let codeName = "";
  let code = -1;
  let message = "";
  try {
    const text = await response.text();
    try {
      const body = JSON.parse(text) as { code?: number; codeName?: string; message?: string };
      codeName = body.codeName ?? "";
      code = typeof body.code === "number" ? body.code : -1;
      message = body.message ?? "";
    } catch {
      message = text.trim().slice(0, 300);
    }
  } catch {
    // The body could not be read: the status says enough.
  }
  const error = new ApiError(response.status, codeName, code, message || response.statusText, method);
  if (response.status === 401) authListener?.(error);
  return error;
}

function unreachable(method: string, error: unknown): ApiError {
  return new ApiError(0, "UNAVAILABLE", 14, error instanceof Error ? error.message : String(error), method);
}

// ---------------------------------------------------------------------------------------------------------
// Unary calls

/** The POST of `body` as JSON to `path`, with the caller's token: every call and stream the page makes. */
function postRequest(path: string, body: unknown, signal?: AbortSignal): Promise<Response> {
  return fetch(path, { method: "POST", headers: requestHeaders(true), body: JSON.stringify(body), cache: "no-store", signal });
}

/** POSTs `body` as JSON to `path`; the response when it is 2xx, ApiError otherwise. */
async function postJson(path: string, body: unknown, signal?: AbortSignal): Promise<Response> {
  let response: Response;
  try {
    response = await postRequest(path, body, signal);
  } catch (error) {
    if (isAbort(error)) throw error;
    throw unreachable(path, error);
  }
  if (!response.ok) throw await errorOf(response, path);
  return response;
}

/** POST /api/<method> with `body`; the response message. `method` is "tandem.v1.SceneService/GetScene". */
export async function call<T>(method: string, body: unknown = {}, signal?: AbortSignal): Promise<T> {
  const response = await postJson(`/api/${method}`, body, signal);
  if (response.status === 204) return {} as T;
  const text = await response.text();
  return (text ? JSON.parse(text) : {}) as T;
}

/** POST to a path outside /api/<method> (the worker's send): resolves on 2xx, throws ApiError otherwise. */
export async function post(path: string, body: unknown, signal?: AbortSignal): Promise<void> {
  await (await postJson(path, body, signal)).arrayBuffer();
}

function normaliseRole(role: unknown): Role {
  const text = String(role ?? "none").toLowerCase().replace(/^caller_role_/, "");
  return text === "viewer" || text === "operator" || text === "admin" ? text : "none";
}

/** GET /api/caller: who the server takes this page for. */
export async function getCaller(signal?: AbortSignal): Promise<CallerInfo> {
  let response: Response;
  try {
    response = await fetch("/api/caller", { headers: requestHeaders(false), cache: "no-store", signal });
  } catch (error) {
    if (isAbort(error)) throw error;
    throw unreachable("caller", error);
  }
  if (!response.ok) throw await errorOf(response, "caller");
  const body = (await response.json()) as { role?: string; name?: string; accessControl?: boolean };
  return { role: normaliseRole(body.role), name: body.name ?? "", accessControl: body.accessControl === true };
}

export function canOperate(role: Role): boolean {
  return role === "operator" || role === "admin";
}

// ---------------------------------------------------------------------------------------------------------
// Server-sent events over fetch

/** The status a stream ended with: the bridge's `event: end`, or one the page made up for a broken stream. */
export interface EndStatus {
  code: number;
  codeName: string;
  message: string;
}

export interface StreamCallbacks<T> {
  /** The stream is open (see openStream); messages wait until this resolves. */
  onOpen?: () => Promise<void> | void;
  /** The worker stream's `event: session`. */
  onSession?: (session: string) => void;
  onMessage: (message: T) => void;
}

interface Frame {
  event: string;
  data: string;
}

/** One SSE frame's fields; null for a frame of comments only (keep-alives). */
export function parseFrame(frame: string): Frame | null {
  let event = "message";
  const data: string[] = [];
  let any = false;
  for (const raw of frame.split("\n")) {
    const line = raw.endsWith("\r") ? raw.slice(0, -1) : raw;
    if (line === "" || line.startsWith(":")) continue;
    const colon = line.indexOf(":");
    const field = colon < 0 ? line : line.slice(0, colon);
    let value = colon < 0 ? "" : line.slice(colon + 1);
    if (value.startsWith(" ")) value = value.slice(1);
    if (field === "event") {
      event = value;
      any = true;
    } else if (field === "data") {
      data.push(value);
      any = true;
    }
  }
  return any ? { event, data: data.join("\n") } : null;
}

/** No byte (message or keep-alive, every 5 s) for this long: the stream is taken for dead. */
const IDLE_TIMEOUT_MS = 16000;

/**
 * How long a stream that sent nothing yet may still end at once: the bridge answers 200 before the gRPC call
 * has reached the server, and a server that is away ends it with UNAVAILABLE within milliseconds. Only
 * after this (or the first message) is the stream taken as open, so that a page does not read state (and
 * get a 503, which the browser reports on its console) from a server that is not there.
 */
const SETTLE_MS = 120;

/**
 * Opens one stream and reads it to its end. Resolves with the end status (the bridge's, or UNAVAILABLE when
 * the connection broke or went silent); throws ApiError when it could not be opened, AbortError on `signal`.
 * `onOpen` runs once the stream has settled (see SETTLE_MS) or its first message came, before any message
 * is handed on.
 */
export async function openStream<T>(
  path: string,
  body: unknown,
  callbacks: StreamCallbacks<T>,
  signal: AbortSignal,
): Promise<EndStatus> {
  const local = new AbortController();
  const abortLocal = (): void => local.abort();
  signal.addEventListener("abort", abortLocal, { once: true });
  let idle = false;
  let timer: ReturnType<typeof setTimeout> | undefined;
  const watch = (): void => {
    if (timer !== undefined) clearTimeout(timer);
    timer = setTimeout(() => {
      idle = true;
      local.abort();
    }, IDLE_TIMEOUT_MS);
  };
  try {
    let response: Response;
    watch();
    try {
      response = await postRequest(path, body, local.signal);
    } catch (error) {
      if (signal.aborted) throw error;
      if (idle) return { code: 4, codeName: "DEADLINE_EXCEEDED", message: "the stream did not open in time" };
      throw unreachable(path, error);
    }
    if (!response.ok) throw await errorOf(response, path);
    if (!response.body) throw new ApiError(response.status, "INTERNAL", 13, "the stream has no body", path);
    const reader = response.body.getReader();
    const decoder = new TextDecoder();
    let buffer = "";
    let opened = false;
    const held: T[] = [];
    const open = async (): Promise<void> => {
      if (opened) return;
      opened = true;
      await callbacks.onOpen?.();
      for (const message of held.splice(0)) callbacks.onMessage(message);
    };
    let settled: Promise<"settled"> | null = new Promise((resolve) => setTimeout(() => resolve("settled"), SETTLE_MS));
    try {
      // A read runs ahead while a frame's callbacks are awaited; if the stream is aborted then, its
      // rejection must not be reported as unhandled before the loop comes back to await it.
      const readAhead = (): Promise<ReadableStreamReadResult<Uint8Array>> => {
        const next = reader.read();
        next.catch(() => undefined);
        return next;
      };
      let read = readAhead();
      for (;;) {
        watch();
        const next = settled ? await Promise.race([read, settled]) : await read;
        if (next === "settled") {
          settled = null;
          await open();
          continue;
        }
        const { value, done } = next;
        if (done) break;
        read = readAhead();
        buffer += decoder.decode(value, { stream: true });
        let end: number;
        while ((end = buffer.indexOf("\n\n")) >= 0) {
          const frame = parseFrame(buffer.slice(0, end));
          buffer = buffer.slice(end + 2);
          if (!frame) continue;
          if (frame.event === "end") {
            void reader.cancel().catch(() => undefined);
            try {
              const status = JSON.parse(frame.data) as Partial<EndStatus>;
              return { code: status.code ?? 0, codeName: status.codeName ?? "OK", message: status.message ?? "" };
            } catch {
              return { code: 13, codeName: "INTERNAL", message: `unreadable end of stream: ${frame.data}` };
            }
          }
          if (frame.event === "session") {
            const session = (JSON.parse(frame.data) as { session?: string }).session ?? "";
            callbacks.onSession?.(session);
            continue;
          }
          if (frame.event !== "message" || frame.data === "") continue;
          const message = JSON.parse(frame.data) as T;
          if (opened) {
            callbacks.onMessage(message);
          } else {
            // A message proves the stream reached the server: open now, this message after the state.
            held.push(message);
            settled = null;
            await open();
          }
        }
      }
    } catch (error) {
      if (signal.aborted) throw error;
      if (idle) return { code: 14, codeName: "UNAVAILABLE", message: "the stream went silent (no keep-alive)" };
      if (isAbort(error) || error instanceof TypeError) {
        return { code: 14, codeName: "UNAVAILABLE", message: "the connection to tandem-web broke" };
      }
      throw error;
    }
    return { code: 14, codeName: "UNAVAILABLE", message: "the stream closed without its end" };
  } finally {
    if (timer !== undefined) clearTimeout(timer);
    signal.removeEventListener("abort", abortLocal);
  }
}

// ---------------------------------------------------------------------------------------------------------
// A stream that reconnects by itself

export type LinkState = "connecting" | "connected" | "disconnected";

export interface LiveStreamOptions<T> {
  path: string;
  /** The request, asked for at every (re)connect. */
  body: () => unknown;
  /** After the headers, before any message: e.g. read the state the stream's changes apply to. */
  onOpen?: () => Promise<void> | void;
  onSession?: (session: string) => void;
  onMessage: (message: T) => void;
  /** The stream ended with `status`: "retry" (the default) reconnects after a back-off, "stop" ends. */
  onEnd?: (status: EndStatus) => "retry" | "stop";
  onState?: (state: LinkState, detail: string) => void;
  baseDelayMs?: number;
  maxDelayMs?: number;
}

function sleep(ms: number, signal: AbortSignal): Promise<void> {
  return new Promise((resolve) => {
    const timer = setTimeout(done, ms);
    function done(): void {
      clearTimeout(timer);
      signal.removeEventListener("abort", done);
      resolve();
    }
    signal.addEventListener("abort", done, { once: true });
  });
}

/**
 * Keeps a server stream open: on its end or an error it backs off (exponentially, with jitter, reset by
 * every successful open) and reconnects; on 401/403 it waits for a new token first.
 */
export class LiveStream<T> {
  private readonly stopper = new AbortController();
  private current: AbortController | null = null;
  private running = false;
  private immediate = false;
  private wake: AbortController = new AbortController();

  constructor(private readonly options: LiveStreamOptions<T>) {}

  start(): this {
    if (!this.running) {
      this.running = true;
      void this.run();
    }
    return this;
  }

  /** Ends the stream for good. */
  stop(): void {
    this.stopper.abort();
    this.current?.abort();
    this.wake.abort();
  }

  /** Drops the current stream and opens a new one at once (e.g. with another request). */
  reconnect(): void {
    this.immediate = true;
    this.current?.abort();
    this.wake.abort();
  }

  get stopped(): boolean {
    return this.stopper.signal.aborted;
  }

  private state(state: LinkState, detail: string): void {
    if (!this.stopped) this.options.onState?.(state, detail);
  }

  private async run(): Promise<void> {
    const base = this.options.baseDelayMs ?? 250;
    const max = this.options.maxDelayMs ?? 4000;
    let attempt = 0;
    while (!this.stopped) {
      this.immediate = false;
      const controller = new AbortController();
      this.current = controller;
      this.state("connecting", "");
      let detail = "";
      let waitForToken = false;
      try {
        const status = await openStream<T>(
          this.options.path,
          this.options.body(),
          {
            onOpen: async () => {
              await this.options.onOpen?.();
              attempt = 0;
              this.state("connected", "");
            },
            onSession: this.options.onSession,
            onMessage: this.options.onMessage,
          },
          controller.signal,
        );
        if (this.stopped) return;
        if ((this.options.onEnd?.(status) ?? "retry") === "stop") {
          this.running = false;
          return;
        }
        detail = status.code === 0 ? "the stream ended" : `${status.codeName}: ${status.message}`;
        // The server wants a token (16 UNAUTHENTICATED) or another one (7 PERMISSION_DENIED): ask, then retry.
        if (status.code === 16 || status.code === 7) {
          waitForToken = true;
          if (status.code === 16) authListener?.(new ApiError(401, status.codeName, status.code, status.message, this.options.path));
        }
      } catch (error) {
        if (this.stopped) return;
        if (!(this.immediate && isAbort(error))) {
          detail = describe(error);
          waitForToken = error instanceof ApiError && (error.status === 401 || error.status === 403);
        }
      } finally {
        controller.abort();
      }
      if (this.immediate) continue;
      this.state("disconnected", detail);
      this.wake = new AbortController();
      const stopOrWake = anySignal([this.stopper.signal, this.wake.signal]);
      if (waitForToken) {
        await tokenChanged(stopOrWake);
        attempt = 0;
        continue;
      }
      const delay = Math.min(max, base * 2 ** attempt) * (0.75 + Math.random() * 0.5);
      attempt = Math.min(attempt + 1, 16);
      await sleep(delay, stopOrWake);
    }
  }
}

function anySignal(signals: AbortSignal[]): AbortSignal {
  const controller = new AbortController();
  for (const signal of signals) {
    if (signal.aborted) {
      controller.abort();
      break;
    }
    signal.addEventListener("abort", () => controller.abort(), { once: true });
  }
  return controller.signal;
}

/** A live view of execution `id`: read afresh (GetExecution) whenever its WatchExecution stream (re)opens, then
 * each update; `take` gets every state. The caller starts it. */
export function liveExecution(
  id: string,
  take: (execution: Execution) => void,
  options: Pick<LiveStreamOptions<WatchExecutionResponse>, "onEnd" | "onState">,
): LiveStream<WatchExecutionResponse> {
  return new LiveStream<WatchExecutionResponse>({
    path: "/api/stream/tandem.v1.ExecutionService/WatchExecution",
    body: () => ({ executionId: id }),
    onOpen: async () => {
      const got = await call<ExecutionResponse>("tandem.v1.ExecutionService/GetExecution", { executionId: id });
      if (got.execution) take(got.execution);
    },
    onMessage: (message) => {
      if (message.execution) take(message.execution);
    },
    baseDelayMs: 300,
    maxDelayMs: 3000,
    ...options,
  });
}
