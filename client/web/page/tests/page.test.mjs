// The page's logic without a browser: node 18+ has fetch's Response and ReadableStream.
import { test } from "node:test";
import assert from "node:assert/strict";
import { ApiError, LiveStream, openStream, parseFrame } from "../src/api.ts";
import { num, relativeSeconds, slotOfTask, windowText, eventWords } from "../src/format.ts";
import { SceneModel } from "../src/scene_live.ts";

// A fake fetch: each call takes the next scripted answer, a function (request) -> Response.
function scriptFetch(answers) {
  const calls = [];
  globalThis.fetch = async (url, init) => {
    calls.push({ url: String(url), init });
    const answer = answers.shift();
    if (!answer) throw new TypeError("no more scripted answers");
    return answer({ url, init });
  };
  return calls;
}

// A text/event-stream body written in timed pieces: [[delayMs, text], ...], then closed (or left open).
function sse(pieces, { close = true } = {}) {
  const encoder = new TextEncoder();
  return ({ init }) => {
    let aborted = false;
    const body = new ReadableStream({
      async start(controller) {
        // As fetch does: aborting the request errors its body.
        init.signal?.addEventListener("abort", () => {
          aborted = true;
          controller.error(new DOMException("The operation was aborted.", "AbortError"));
        });
        for (const [delay, text] of pieces) {
          await new Promise((resolve) => setTimeout(resolve, delay));
          if (aborted) return;
          controller.enqueue(encoder.encode(text));
        }
        if (close && !aborted) controller.close();
      },
    });
    return new Response(body, { status: 200, headers: { "Content-Type": "text/event-stream" } });
  };
}

test("parseFrame reads data, named events and multi-line data, and skips comments", () => {
  assert.deepEqual(parseFrame('data: {"a":1}'), { event: "message", data: '{"a":1}' });
  assert.deepEqual(parseFrame('event: end\ndata: {"code":0}'), { event: "end", data: '{"code":0}' });
  assert.deepEqual(parseFrame("data: one\ndata: two"), { event: "message", data: "one\ntwo" });
  assert.deepEqual(parseFrame("data:x\r"), { event: "message", data: "x" });
  assert.equal(parseFrame(": keep-alive"), null);
});

test("openStream hands on messages split across chunks, after onOpen, and returns the end status", async () => {
  const order = [];
  scriptFetch([
    sse([
      [0, 'data: {"n":1}\n\n: keep-alive\n\nda'],
      [5, 'ta: {"n":2}\n'],
      [5, '\nevent: end\ndata: {"code":0,"codeName":"OK","message":""}\n\n'],
    ]),
  ]);
  const status = await openStream(
    "/api/stream/x/Y",
    {},
    { onOpen: () => order.push("open"), onMessage: (m) => order.push(m.n) },
    new AbortController().signal,
  );
  assert.deepEqual(order, ["open", 1, 2]);
  assert.deepEqual(status, { code: 0, codeName: "OK", message: "" });
});

test("openStream does not open a stream that ends at once (the server is away): no state is read", async () => {
  let opened = false;
  scriptFetch([sse([[5, 'event: end\ndata: {"code":14,"codeName":"UNAVAILABLE","message":"connection refused"}\n\n']])]);
  const status = await openStream("/s", {}, { onOpen: () => (opened = true), onMessage: () => undefined }, new AbortController().signal);
  assert.equal(opened, false);
  assert.equal(status.code, 14);
});

test("openStream opens a silent stream once it settled, and reports a body that closed without its end", async () => {
  let opened = false;
  scriptFetch([sse([[300, ": keep-alive\n\n"]])]);
  const status = await openStream("/s", {}, { onOpen: () => (opened = true), onMessage: () => undefined }, new AbortController().signal);
  assert.equal(opened, true);
  assert.equal(status.codeName, "UNAVAILABLE");
});

test("openStream passes the worker's session event and throws an ApiError for an HTTP error", async () => {
  let session = "";
  scriptFetch([
    sse([[0, 'event: session\ndata: {"session":"abc"}\n\nevent: end\ndata: {"code":9,"codeName":"FAILED_PRECONDITION","message":"not running"}\n\n']]),
    () => new Response(JSON.stringify({ code: 8, codeName: "RESOURCE_EXHAUSTED", message: "all 64 streams are open" }), { status: 503 }),
  ]);
  const status = await openStream("/api/worker/connect", {}, { onSession: (s) => (session = s), onMessage: () => undefined }, new AbortController().signal);
  assert.equal(session, "abc");
  assert.equal(status.code, 9);
  await assert.rejects(
    openStream("/s", {}, { onMessage: () => undefined }, new AbortController().signal),
    (error) => error instanceof ApiError && error.status === 503 && /cannot be reached \(RESOURCE_EXHAUSTED\): all 64 streams/.test(error.message),
  );
});

test("LiveStream reconnects after an end and an HTTP error, reading state at every open", async () => {
  const calls = scriptFetch([
    sse([[0, 'data: {"n":1}\n\nevent: end\ndata: {"code":14,"codeName":"UNAVAILABLE","message":"restart"}\n\n']]),
    () => new Response("{}", { status: 503 }),
    sse([[0, 'data: {"n":2}\n\n']], { close: false }),
  ]);
  const seen = [];
  const states = [];
  let opens = 0;
  let stream;
  await new Promise((resolve) => {
    stream = new LiveStream({
      path: "/api/stream/tandem.v1.SceneService/WatchScene",
      body: () => ({}),
      onOpen: () => {
        opens += 1;
      },
      onMessage: (m) => {
        seen.push(m.n);
        if (m.n === 2) resolve();
      },
      onState: (state) => states.push(state),
      baseDelayMs: 5,
      maxDelayMs: 20,
    }).start();
  });
  stream.stop();
  assert.deepEqual(seen, [1, 2]);
  assert.equal(opens, 2);
  assert.equal(calls.length, 3);
  assert.deepEqual(states, ["connecting", "connected", "disconnected", "connecting", "disconnected", "connecting", "connected"]);
  assert.equal(calls[0].init.headers.get("Content-Type"), "application/json");
});

test("SceneModel applies changes after its version, derives filled slots from placed objects, reloads on import", () => {
  const model = new SceneModel();
  model.load({
    version: "7",
    objects: [{ id: "c1", state: "OBJECT_STATE_FREE", tags: { color: "blue" } }],
    slots: [{ label: "A1", requiredTags: { color: "blue" } }, { label: "A2" }],
  });
  assert.equal(model.apply({ version: "7", kind: "SCENE_CHANGE_KIND_HUMAN_MOVED", human: {} }), "stale");
  assert.equal(model.apply({ version: "8", kind: "SCENE_CHANGE_KIND_OBJECT_UPDATED", subject: "c1", object: { id: "c1", state: "OBJECT_STATE_PLACED", slotLabel: "A1" } }), "applied");
  assert.equal(model.slots.get("A1").filledBy, "c1");
  assert.deepEqual(model.touchedSlots, ["A1"]);
  // Taken out of A1 and put in A2.
  model.apply({ version: "9", kind: "SCENE_CHANGE_KIND_OBJECT_UPDATED", subject: "c1", object: { id: "c1", state: "OBJECT_STATE_PLACED", slotLabel: "A2" } });
  assert.equal(model.slots.get("A1").filledBy, "");
  assert.equal(model.slots.get("A2").filledBy, "c1");
  model.apply({ version: "10", kind: "SCENE_CHANGE_KIND_OBJECT_DELETED", subject: "c1" });
  assert.equal(model.slots.get("A2").filledBy, "");
  assert.equal(model.objects.size, 0);
  assert.equal(model.apply({ version: "11", kind: "SCENE_CHANGE_KIND_IMPORTED" }), "reload");
  assert.deepEqual(model.sortedSlots().map((s) => s.label), ["A1", "A2"]);
});

test("numbers and words: JSON doubles, task slots, relative times, windows, events", () => {
  assert.equal(num("Infinity"), Infinity);
  assert.equal(num(undefined, 3), 3);
  assert.equal(num("12"), 12);
  assert.equal(slotOfTask("PickPlace_B3"), "B3");
  assert.equal(slotOfTask("Inspect"), undefined);
  assert.equal(relativeSeconds(13, 10), "in 3.0 s");
  assert.equal(relativeSeconds(10.2, 10), "now");
  assert.equal(relativeSeconds(-5, 10), "15 s ago");
  assert.equal(windowText({ lowerS: 0, upperS: "Infinity" }, 4), "now or later (no deadline)");
  assert.equal(windowText({ lowerS: 7, upperS: "Infinity" }, 4), "in 3.0 s or later (no deadline)");
  assert.equal(windowText({ lowerS: 2, upperS: 16 }, 4), "now, within 12 s");
  assert.equal(windowText({ lowerS: 7.5, upperS: 10.2 }, 4), "in 3.5 s to 6.2 s");
  assert.equal(windowText({ lowerS: 0, upperS: 2 }, 4), "now: the window closed 2.0 s ago");
  assert.equal(eventWords("EXECUTION_EVENT_KIND_OVERRUN"), "overrun");
  assert.equal(eventWords("EXECUTION_EVENT_KIND_SOMETHING_NEW"), "something new");
});
