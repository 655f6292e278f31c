// tandem-web in a real browser: Debian's headless Chromium driven by playwright-core, under node's test runner.
//
// It starts the real tandem-server (a temporary database), imports mosaic-4, starts tandem-web and the
// simulated robot alone (tandem-cell --robot-only --real-time), and checks, in order:
//   1. a person completes mosaic-4 on the worker screen while the simulated robot does its part: the console
//      then shows every slot filled and the execution SUCCEEDED; one of the person's blue tasks is done with
//      the other blue cube than the one offered ("I took another cube"), first refused by the server (the
//      report's cube rewritten in flight to one of another colour: the message is shown, the task stays
//      open) and then taken, and the console shows that cube in that slot;
//   2. the pages survive a server restart (same port, same database): the console is connected again and
//      shows the scene;
//   3. with a tokens file, a viewer's token cannot press Start (the button is disabled, the console says
//      "viewer: read only") and a StartExecution posted with it anyway gets 403;
//   4. neither page logs a console error, but for calls that failed while the server was stopped on purpose;
//   5. screenshots of both pages (the worker's at 768x1024 and 1920x1080) are saved and not empty;
//   6. the targets, measured: a scene change shown <= 200 ms after the write (another caller's SetHumanState
//      and UpdateObject over gRPC, timed in the page from just before the call to the frame after the DOM
//      changed), the page loaded <= 1 s.
// The last line of its output is a JSON summary of the measured targets.
//
// Environment: TANDEM_SERVER_BIN, TANDEM_WEB_BIN, TANDEM_CELL_BIN, TANDEM_CLI_BIN (built binaries),
// TANDEM_WEB_ASSETS (the built page), TANDEM_DATA (the repository's data/), TANDEM_ARTIFACTS (where the
// screenshots go, under build/). The browser is /usr/bin/chromium (apt package chromium): never downloaded.

import { test } from "node:test";
import assert from "node:assert/strict";
import { spawn, execFile } from "node:child_process";
import { createHash, randomBytes } from "node:crypto";
import { copyFileSync, mkdtempSync, mkdirSync, readFileSync, rmSync, statSync, writeFileSync, existsSync, openSync, closeSync } from "node:fs";
import { createServer } from "node:net";
import { tmpdir } from "node:os";
import { join } from "node:path";
import { setTimeout as sleep } from "node:timers/promises";
import { fileURLToPath } from "node:url";
import grpc from "@grpc/grpc-js";
import protoLoader from "@grpc/proto-loader";
import { chromium } from "playwright-core";

// Debian's chromium; TANDEM_CHROMIUM may name another system build (never one downloaded by playwright).
const CHROMIUM = process.env.TANDEM_CHROMIUM || "/usr/bin/chromium";
const CHROMIUM_ARGS = [
  "--headless",
  "--no-sandbox",
  "--disable-gpu",
  "--disable-quic",
  "--no-first-run",
  "--disable-background-networking",
  "--disable-component-update",
  "--disable-sync",
];
const TARGET_SCENE_CHANGE_MS = 200;
const TARGET_PAGE_LOAD_MS = 1000;

function required(name) {
  const value = process.env[name];
  if (!value) throw new Error(`${name} is not set (see the header of tests/web/browser.test.mjs)`);
  return value;
}

const env = {
  server: required("TANDEM_SERVER_BIN"),
  web: required("TANDEM_WEB_BIN"),
  cell: required("TANDEM_CELL_BIN"),
  cli: required("TANDEM_CLI_BIN"),
  assets: required("TANDEM_WEB_ASSETS"),
  data: required("TANDEM_DATA"),
  artifacts: required("TANDEM_ARTIFACTS"),
};
for (const [key, path] of Object.entries(env)) {
  if (key !== "artifacts" && !existsSync(path)) throw new Error(`${path} (${key}) does not exist`);
}
if (!existsSync(CHROMIUM)) throw new Error(`${CHROMIUM} is missing: apt-get install -y chromium`);

const work = mkdtempSync(join(tmpdir(), "tandem-web-test-"));
mkdirSync(env.artifacts, { recursive: true });

// ---------------------------------------------------------------------------------------------------------
// Processes

/** A child process with its output in a log file; stop() ends it and waits. */
class Child {
  constructor(name, command, args) {
    this.name = name;
    this.log = join(work, `${name}.log`);
    const fd = openSync(this.log, "a");
    this.process = spawn(command, args, { stdio: ["ignore", "pipe", fd] });
    closeSync(fd);
    this.stdout = "";
    this.process.stdout.setEncoding("utf8");
    this.process.stdout.on("data", (chunk) => {
      this.stdout += chunk;
      try {
        writeFileSync(this.log, chunk, { flag: "a" });
      } catch {
        // the log is for reading after a failure only
      }
    });
    this.exit = new Promise((resolve) =>
      this.process.on("exit", (code, signal) => {
        try {
          writeFileSync(this.log, `\n[${name} exited: code ${code}, signal ${signal}]\n`, { flag: "a" });
        } catch {
          // as above
        }
        resolve({ code, signal });
      }),
    );
    this.process.on("error", (error) => {
      // Not started (e.g. the binary is being rebuilt): an exit all the same, with the reason in the log.
      writeFileSync(this.log, `\n[${name} could not run: ${error.message}]\n`, { flag: "a" });
      this.process.emit("exit", null, null);
    });
    this.exited = false;
    this.exit.then(() => {
      this.exited = true;
    });
  }

  /** SIGTERM, then SIGKILL after `graceMs`; the exit. */
  async stop(graceMs = 8000) {
    if (this.exited) return this.exit;
    this.process.kill("SIGTERM");
    const ended = await Promise.race([this.exit, sleep(graceMs).then(() => null)]);
    if (ended) return ended;
    this.process.kill("SIGKILL");
    return this.exit;
  }

  tail(lines = 40) {
    try {
      return readFileSync(this.log, "utf8").split("\n").slice(-lines).join("\n");
    } catch {
      return "";
    }
  }
}

function freePort() {
  return new Promise((resolve, reject) => {
    const server = createServer();
    server.unref();
    server.on("error", reject);
    server.listen(0, "127.0.0.1", () => {
      const { port } = server.address();
      server.close(() => resolve(port));
    });
  });
}

async function until(what, predicate, timeoutMs, intervalMs = 50) {
  const deadline = Date.now() + timeoutMs;
  for (;;) {
    const value = await predicate();
    if (value) return value;
    if (Date.now() > deadline) throw new Error(`timed out after ${timeoutMs} ms waiting for ${what}`);
    await sleep(intervalMs);
  }
}

const database = join(work, "tandem.db");
let serverPort = 0;

/** tandem-server on 127.0.0.1:serverPort with `database`; resolves once it serves (its port file). */
async function startServer(extra = []) {
  if (!serverPort) serverPort = await freePort();
  const portFile = join(work, `server-${Date.now()}.port`);
  const child = new Child("tandem-server", env.server, [
    "--listen", `127.0.0.1:${serverPort}`,
    "--db", database,
    "--port-file", portFile,
    "--log-level", "info",
    ...extra,
  ]);
  await until("tandem-server's port file", () => {
    if (child.exited) throw new Error(`tandem-server exited at start:\n${child.tail()}`);
    return existsSync(portFile) && readFileSync(portFile, "utf8").trim() !== "";
  }, 30000);
  return child;
}

function serverAddress() {
  return `127.0.0.1:${serverPort}`;
}

/** The tandem CLI against the server; resolves with stdout, rejects with its stderr. */
function cli(args, token) {
  const fullArgs = ["--server", serverAddress(), ...(token ? ["--token", token] : []), ...args];
  return new Promise((resolve, reject) => {
    execFile(env.cli, fullArgs, { timeout: 120000 }, (error, stdout, stderr) => {
      if (error) reject(new Error(`tandem ${args.join(" ")} failed: ${stderr || error.message}`));
      else resolve(stdout);
    });
  });
}

// Another caller of the API, as a robot driver or an MES would be: SceneService over gRPC.
const repository = fileURLToPath(new URL("../../", import.meta.url));
let sceneStub = null;

function sceneService() {
  if (sceneStub) return sceneStub;
  const definition = protoLoader.loadSync(join(repository, "proto/tandem/v1/scene.proto"), {
    includeDirs: [join(repository, "proto"), "/usr/include"],
    longs: String,
    enums: String,
    defaults: true,
    oneofs: true,
  });
  const v1 = grpc.loadPackageDefinition(definition).tandem.v1;
  sceneStub = new v1.SceneService(serverAddress(), grpc.credentials.createInsecure());
  return sceneStub;
}

function grpcCall(method, request) {
  return new Promise((resolve, reject) => {
    sceneService()[method](request, { deadline: Date.now() + 10000 }, (error, response) => (error ? reject(error) : resolve(response)));
  });
}

function summary(values) {
  const sorted = [...values].sort((a, b) => a - b);
  const median = sorted.length % 2 ? sorted[(sorted.length - 1) / 2] : (sorted[sorted.length / 2 - 1] + sorted[sorted.length / 2]) / 2;
  return { n: sorted.length, medianMs: Math.round(median * 10) / 10, maxMs: Math.round(sorted[sorted.length - 1] * 10) / 10 };
}

/**
 * Milliseconds from just before `write()` to the first frame after the console's DOM satisfies `changed`:
 * both ends on the page's clock (the start is read from the page, so it comes before the write by a round
 * trip: the figure is an upper bound).
 */
async function timeSceneChange(page, write, changed, argument) {
  await page.evaluate(
    ({ changed, argument }) => {
      const w = window;
      const test = new Function("argument", `return (${changed})(argument)`);
      w.__change = { at: null, frame: null };
      const check = () => {
        if (w.__change.at !== null || !test(argument)) return;
        w.__change.at = performance.now();
        requestAnimationFrame(() => (w.__change.frame = performance.now()));
        w.__observer.disconnect();
      };
      w.__observer?.disconnect();
      w.__observer = new MutationObserver(check);
      w.__observer.observe(document.body, { subtree: true, childList: true, attributes: true });
    },
    { changed: changed.toString(), argument },
  );
  const start = await page.evaluate(() => performance.now());
  await write();
  const frame = await until("the console to show the change", () => page.evaluate(() => window.__change.frame), 5000, 5);
  return frame - start;
}

async function startWeb() {
  const child = new Child("tandem-web", env.web, ["--server", serverAddress(), "--listen", "127.0.0.1:0", "--assets", env.assets]);
  const url = await until("tandem-web's address on its stdout", () => {
    if (child.exited) throw new Error(`tandem-web exited at start:\n${child.tail()}`);
    const match = /serving (http:\/\/[0-9.]+:\d+)\//.exec(child.stdout);
    return match ? match[1] : null;
  }, 20000);
  return { child, url };
}

// ---------------------------------------------------------------------------------------------------------
// The browser

const consoleErrors = [];
// The test stops the server on purpose three times. A call in flight as it goes down fails (the bridge
// answers CANCELLED 499 or UNAVAILABLE 503), and Chromium logs any such response as a console error: only
// those, inside those windows, are expected. Any other console error, or one of them at another time, fails.
const serverAway = [];
const EXPECTED_WHILE_AWAY = /^Failed to load resource: the server responded with a status of (499|502|503|504) /;

/** Marks the server as going away from now until the returned window's end() (the pages are back). */
function serverGoesAway() {
  const span = { from: Date.now(), until: Infinity, end: () => (span.until = Date.now()) };
  serverAway.push(span);
  return span;
}

function expectedWhileAway(error) {
  return EXPECTED_WHILE_AWAY.test(error.text) && serverAway.some((w) => error.at >= w.from && error.at <= w.until);
}

let browserContext = null;
let profile = "";

async function launchBrowser() {
  profile = mkdtempSync(join(tmpdir(), "tandem-chromium-"));
  browserContext = await chromium.launchPersistentContext(profile, {
    executablePath: CHROMIUM,
    headless: true,
    args: CHROMIUM_ARGS,
    viewport: { width: 1600, height: 1000 },
  });
  return browserContext;
}

/** A new page whose console errors and uncaught exceptions are collected. */
async function openPage(name, url, viewport) {
  const page = await browserContext.newPage();
  if (viewport) await page.setViewportSize(viewport);
  page.on("console", (message) => {
    if (message.type() === "error") {
      consoleErrors.push({ page: name, at: Date.now(), text: message.text(), url: message.location()?.url ?? "" });
    }
  });
  page.on("pageerror", (error) => consoleErrors.push({ page: name, at: Date.now(), text: `uncaught: ${error.message}`, url: "" }));
  await page.goto(url, { waitUntil: "load" });
  return page;
}

async function screenshot(page, file) {
  const path = join(env.artifacts, file);
  await page.screenshot({ path, fullPage: true });
  const size = statSync(path).size;
  const head = readFileSync(path).subarray(0, 8);
  assert.ok(size > 5000, `${file}: ${size} bytes is too small to be a screenshot`);
  assert.deepEqual([...head], [0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a], `${file} is not a PNG`);
  return { file: path, bytes: size };
}

async function text(page, selector) {
  return (await page.locator(selector).first().textContent())?.trim() ?? "";
}

/** Epoch milliseconds, in the page's clock (the same machine clock as this process's). */
const PAGE_NOW = "performance.timeOrigin + performance.now()";

// ---------------------------------------------------------------------------------------------------------

const measured = {};
const processes = {};
let consolePage = null;
let workerPage = null;
let webUrl = "";
const screenshots = [];
let firstExecution = "";

test("tandem-web in headless Chromium", { timeout: 900000 }, async (t) => {
  t.after(async () => {
    sceneStub?.close();
    await browserContext?.close().catch(() => undefined);
    if (profile) rmSync(profile, { recursive: true, force: true });
    for (const child of Object.values(processes)) await child?.stop(3000).catch(() => undefined);
    // The processes' logs stay beside the screenshots, for reading after a failure.
    const logs = join(env.artifacts, "logs");
    mkdirSync(logs, { recursive: true });
    for (const name of ["tandem-server", "tandem-web", "tandem-cell"]) {
      const log = join(work, `${name}.log`);
      if (existsSync(log)) copyFileSync(log, join(logs, `${name}.log`));
    }
    rmSync(work, { recursive: true, force: true });
  });

  processes.server = await startServer();
  const web = await startWeb();
  processes.web = web.child;
  webUrl = web.url;
  await launchBrowser();

  await t.test("the console draws a scene as it is written (tandem scene import)", async () => {
    consolePage = await openPage("console", `${webUrl}/`);
    await consolePage.waitForSelector('#connection[data-state="connected"]', { timeout: 20000 });
    // A whole new scene (an import: the console reloads it), timed from just before the CLI starts.
    const importMs = await timeSceneChange(
      consolePage,
      () => cli(["scene", "import", join(env.data, "scenes", "mosaic-4.json")]),
      () => document.querySelectorAll(".scene-mosaic g.slot[data-slot]").length === 4,
    );
    measured.sceneImportShownMs = Math.round(importMs);
    assert.equal(await consolePage.locator(".scene-mosaic g.slot[data-slot]").count(), 4);
    for (const label of ["A1", "A2", "B1", "B2"]) {
      const slot = consolePage.locator(`.scene-mosaic g.slot[data-slot="${label}"]`);
      assert.equal(await slot.getAttribute("data-filled"), "false", `${label} starts empty`);
    }
    // Every colour is also named in text: each slot's colour word next to its label.
    const words = await consolePage.locator(".scene-mosaic .slot-colour").allTextContents();
    assert.deepEqual([...words].sort(), ["blue", "blue", "orange", "white"]);
    // The robot is drawn from ComputeFk's link origins, the human as a circle.
    await consolePage.waitForSelector('.scene-cell .layer-robot[data-links]:not([data-links="0"])', { timeout: 10000 });
    assert.equal(await consolePage.locator(".scene-cell g.human").count(), 1);
  });

  await t.test("another caller's scene writes show in the console (SetHumanState, UpdateObject over gRPC)", async () => {
    const stored = (await grpcCall("GetScene", {})).scene;
    const human = stored.human;
    const humanTimes = [];
    for (let i = 0; i < 10; ++i) {
      const x = Math.round((0.02 + 0.03 * (i % 5)) * 1000) / 1000 * (i % 2 ? 1 : -1);
      const pose = { position: { x, y: human.pose.position.y, z: human.pose.position.z }, orientation: human.pose.orientation };
      humanTimes.push(
        await timeSceneChange(
          consolePage,
          () => grpcCall("SetHumanState", { human: { pose } }),
          (want) => document.querySelector(".scene-cell g.human")?.getAttribute("data-human-x") === want,
          x.toFixed(3),
        ),
      );
    }
    await grpcCall("SetHumanState", { human });
    await consolePage.waitForFunction((want) => document.querySelector(".scene-cell g.human")?.getAttribute("data-human-x") === want, human.pose.position.x.toFixed(3), { timeout: 5000 });

    const cube = stored.objects.find((o) => o.id === "cube-white-01");
    const cubeTimes = [];
    for (let i = 0; i < 5; ++i) {
      const x = Math.round((0.01 + 0.01 * i) * 1000) / 1000 * (i % 2 ? 1 : -1);
      const pose = { position: { ...cube.pose.position, x: cube.pose.position.x + x }, orientation: cube.pose.orientation };
      cubeTimes.push(
        await timeSceneChange(
          consolePage,
          () => grpcCall("UpdateObject", { object: { id: cube.id, pose }, updateMask: { paths: ["pose"] } }),
          (want) => document.querySelector('.scene-mosaic g.cube[data-object="cube-white-01"]')?.getAttribute("data-x") === want,
          (cube.pose.position.x + x).toFixed(3),
        ),
      );
    }
    await grpcCall("UpdateObject", { object: { id: cube.id, pose: cube.pose }, updateMask: { paths: ["pose"] } });
    await consolePage.waitForFunction(
      (want) => document.querySelector('.scene-mosaic g.cube[data-object="cube-white-01"]')?.getAttribute("data-x") === want,
      cube.pose.position.x.toFixed(3),
      { timeout: 5000 },
    );
    measured.setHumanStateShown = summary(humanTimes);
    measured.updateObjectShown = summary(cubeTimes);
  });

  await t.test("the console loads within the target on loopback", async () => {
    await consolePage.reload({ waitUntil: "load" });
    await consolePage.waitForFunction(() => performance.getEntriesByName("tandem-scene-drawn").length > 0, null, { timeout: 10000 });
    const timing = await consolePage.evaluate(() => {
      const navigation = performance.getEntriesByType("navigation")[0];
      return { load: navigation.loadEventEnd, drawn: performance.getEntriesByName("tandem-scene-drawn")[0].startTime };
    });
    measured.consoleLoadEventMs = Math.round(timing.load);
    measured.consoleFirstSceneMs = Math.round(timing.drawn);
    assert.ok(timing.load <= TARGET_PAGE_LOAD_MS, `load event at ${timing.load} ms`);
    assert.ok(timing.drawn <= TARGET_PAGE_LOAD_MS, `first scene drawn at ${timing.drawn} ms`);
  });

  await t.test("a person completes mosaic-4 on the worker screen beside the simulated robot", { timeout: 600000 }, async () => {
    processes.cell = new Child("tandem-cell", env.cell, ["--server", serverAddress(), "--robot-only", "--real-time"]);
    workerPage = await openPage("worker", `${webUrl}/worker/human`, { width: 768, height: 1024 });
    const workerTiming = await workerPage.evaluate(() => performance.getEntriesByType("navigation")[0].loadEventEnd);
    measured.workerLoadEventMs = Math.round(workerTiming);
    assert.ok(workerTiming <= TARGET_PAGE_LOAD_MS, `worker screen's load event at ${workerTiming} ms`);
    await workerPage.waitForSelector('#connection[data-state="searching"]', { timeout: 20000 });

    // The console records when each slot first shows filled.
    await consolePage.evaluate(() => {
      const w = window;
      w.__filledAt = {};
      const check = () => {
        for (const slot of document.querySelectorAll('.scene-mosaic g.slot[data-filled="true"]')) {
          const label = slot.getAttribute("data-slot");
          if (w.__filledAt[label]) continue;
          const at = { dom: performance.timeOrigin + performance.now(), frame: null };
          w.__filledAt[label] = at;
          requestAnimationFrame(() => (at.frame = performance.timeOrigin + performance.now()));
        }
      };
      new MutationObserver(check).observe(document.body, { subtree: true, childList: true, attributes: true });
      // The robot's running task, as an arrow from the cube it picks to its slot.
      w.__arrows = [];
      new MutationObserver(() => {
        const arrow = document.querySelector(".scene-cell .task-arrow");
        const key = arrow && `${arrow.getAttribute("data-arrow-object")}>${arrow.getAttribute("data-arrow-slot")}`;
        if (key && !w.__arrows.includes(key)) w.__arrows.push(key);
        // And the path of its tool, drawn from the execution's tool_path (the most points seen).
        const path = document.querySelector(".scene-cell .tool-path");
        w.__toolPathPoints = Math.max(w.__toolPathPoints ?? 0, Number(path?.getAttribute("data-points") ?? 0));
      }).observe(document.body, { subtree: true, childList: true, attributes: true });
    });

    // An operator (no tokens file: everyone is admin) starts it from the console, on the real clock. With
    // the FEASIBLE strategy the robot's only task is the orange one (A2) and the person has both blue slots:
    // while the first of them runs, the other blue cube is free and no robot action holds it, so the person
    // can take it instead of the one offered. (With OPTIMIZED the robot fills the other blue slot at the
    // same time, and no blue cube is ever left to choose.) The loop below does that on whichever human task
    // lists another cube, and fails afterwards if none did.
    await consolePage.locator("#strategy").selectOption("PROCESS_STRATEGY_FEASIBLE");
    assert.equal(await consolePage.locator("#clock").inputValue(), "CLOCK_MODE_REAL");
    assert.equal(await consolePage.locator("#read-only-note").isVisible(), false);
    const start = consolePage.locator("#start-execution");
    assert.equal(await start.isEnabled(), true, "Start execution is enabled for an admin");
    await start.click();
    await consolePage.waitForSelector('#execution-state[data-state="EXECUTION_STATE_RUNNING"], #execution-state[data-state="EXECUTION_STATE_SUCCEEDED"]', { timeout: 240000 });
    const executionId = await consolePage.locator("#execution-summary").getAttribute("data-execution-id");
    assert.ok(executionId, "the console shows the started execution");
    firstExecution = executionId;

    const done = [];
    const reportedAt = {};
    // The task done with another cube than the one offered: { slot, offered, taken, rejection }.
    let tookOther = null;
    const stored = (await grpcCall("GetScene", {})).scene;
    let shotSmall = false;
    let shotLarge = false;
    /**
     * The started task of `slot`: "I took another cube", a listed cube chosen; Done refused once (the
     * report's cube rewritten in flight to one the slot does not accept, as a stale choice would be), the
     * server's message shown and the task kept open; Done again, with a new sequence, taken.
     */
    async function takeAnotherCube(slot, colour) {
      const taskId = await workerPage.locator("#current").getAttribute("data-task-id");
      const offeredButtons = workerPage.locator('#cube-choices button[data-offered="true"]');
      assert.ok((await offeredButtons.count()) >= 1, `the offered cube is shown for ${slot}`);
      const offered = await offeredButtons.first().getAttribute("data-object");
      assert.equal(await offeredButtons.first().getAttribute("aria-pressed"), "true", "the offered cube is chosen by default");
      const toggle = workerPage.locator("#other-cubes-toggle");
      assert.equal(await toggle.textContent(), "I took another cube");
      assert.equal(await toggle.getAttribute("aria-expanded"), "false");
      await toggle.click();
      const others = workerPage.locator('#other-cubes button[data-object][data-offered="false"]');
      await others.first().waitFor({ timeout: 5000 });
      const listed = await others.evaluateAll((buttons) => buttons.map((b) => ({ id: b.getAttribute("data-object"), label: b.textContent.trim() })));
      // Only free cubes of the slot's colour, each labelled with its id and colour word.
      const expected = stored.objects
        .filter((o) => o.tags?.color === colour && o.id !== offered)
        .map((o) => o.id);
      for (const item of listed) {
        assert.ok(expected.includes(item.id), `${item.id} listed for ${slot} is a ${colour} cube other than ${offered}: ${JSON.stringify(listed)}`);
        assert.equal(item.label, `${item.id} (${colour})`);
      }
      const taken = listed[0].id;
      for (const viewport of [{ width: 768, height: 1024 }, { width: 1920, height: 1080 }]) {
        await workerPage.setViewportSize(viewport);
        for (const button of [toggle, others.first(), offeredButtons.first(), workerPage.locator("#done")]) {
          await button.scrollIntoViewIfNeeded();
          const box = await button.boundingBox();
          assert.ok(box && box.height >= 48 && box.width >= 48, `a touch target at ${viewport.width}x${viewport.height}: ${JSON.stringify(box)}`);
        }
      }
      await workerPage.locator(`#other-cubes button[data-object="${taken}"]`).click();
      await workerPage.waitForSelector(`#other-cubes button[data-object="${taken}"][aria-pressed="true"]`, { timeout: 5000 });
      assert.equal(await offeredButtons.first().getAttribute("aria-pressed"), "false", "the offered cube is no longer chosen");
      assert.equal(await text(workerPage, "#cube-hint"), `You took ${taken}: Done reports it.`);
      screenshots.push(await screenshot(workerPage, "worker-other-cube.png"));

      // The reports Done sends, as the server gets them.
      const finished = [];
      const wrong = stored.objects.find((o) => o.tags?.color && o.tags.color !== colour).id;
      let rewrite = true;
      const rewriteOnce = async (route) => {
        const body = JSON.parse(route.request().postData() ?? "{}");
        if (body.event !== "TASK_EVENT_KIND_FINISHED") return route.continue();
        finished.push({ sequence: BigInt(body.sequence), chosen: body.objectId });
        if (!rewrite) return route.continue();
        rewrite = false;
        return route.continue({ postData: JSON.stringify({ ...body, objectId: wrong }) });
      };
      await workerPage.route("**/api/worker/send/**", rewriteOnce);
      try {
        await workerPage.waitForFunction(() => Number(document.querySelector("#current")?.dataset.finishIn) <= 0, null, { timeout: 60000 });
        await workerPage.locator("#done").click();
        await workerPage.waitForSelector("#report-status.error", { timeout: 15000 });
        const message = await text(workerPage, "#report-status");
        assert.match(message, new RegExp(`^Done was not taken: .*${wrong}.*\\. Choose the cube you took and press Done again\\.$`));
        assert.equal(finished.length, 1);
        assert.equal(finished[0].chosen, taken, "Done reported the chosen cube");
        // The task stays open, the choice kept: Done again.
        assert.equal(await workerPage.locator("#current").getAttribute("data-task-id"), taskId);
        assert.equal(await workerPage.locator("#current").getAttribute("data-started"), "true");
        await workerPage.waitForFunction(() => !document.querySelector("#done")?.disabled, null, { timeout: 5000 });
        assert.equal(await workerPage.locator(`#other-cubes button[data-object="${taken}"]`).getAttribute("aria-pressed"), "true");
        reportedAt[slot] = await workerPage.evaluate(PAGE_NOW);
        await workerPage.locator("#done").click();
        await workerPage.waitForFunction((task) => document.querySelector("#current")?.getAttribute("data-task-id") !== task || document.querySelector("#current")?.hidden, taskId, { timeout: 15000 });
      } finally {
        await workerPage.unroute("**/api/worker/send/**", rewriteOnce);
      }
      assert.equal(finished.length, 2);
      assert.equal(finished[1].chosen, taken);
      assert.ok(finished[1].sequence > finished[0].sequence, `a new sequence: ${finished.map((f) => f.sequence)}`);
      return { slot, offered, taken, rejection: wrong };
    }

    const deadline = Date.now() + 420000;
    for (;;) {
      const state = await consolePage.locator("#execution-state").getAttribute("data-state");
      if (state === "EXECUTION_STATE_SUCCEEDED") break;
      assert.ok(
        state === "EXECUTION_STATE_RUNNING" || state === "EXECUTION_STATE_REPLANNING",
        `the execution ended ${state}: ${await text(consolePage, "#execution-summary")}\ncell:\n${processes.cell.tail()}`,
      );
      assert.ok(Date.now() < deadline, `mosaic-4 not done in time; done so far: ${done.join(", ")}`);
      const current = workerPage.locator("#current");
      const visible = await current.isVisible();
      if (!visible) {
        await sleep(100);
        continue;
      }
      const taskId = await current.getAttribute("data-task-id");
      const started = (await current.getAttribute("data-started")) === "true";
      if (!started && (await workerPage.locator("#start").isEnabled())) {
        // The dispatched task in big type: slot, colour as a word, the window; buttons with their labels.
        const slot = await text(workerPage, "#task-slot");
        assert.equal(`PickPlace_${slot}`, taskId);
        assert.match(await text(workerPage, "#task-colour"), /^(blue|orange|white)$/);
        assert.match(await text(workerPage, "#task-window"), /^Start (now|in)/);
        assert.match(await text(workerPage, "#task-end-window"), /^Finish /);
        assert.equal(await workerPage.locator(`.scene-table g.slot.highlight[data-slot="${slot}"]`).count(), 1, "the slot is marked on the picture");
        for (const id of ["#start", "#refuse"]) {
          const box = await workerPage.locator(id).boundingBox();
          assert.ok(box && box.height >= 48 && box.width >= 48, `${id} is a touch target (${JSON.stringify(box)})`);
        }
        if (!shotSmall) {
          screenshots.push(await screenshot(workerPage, "worker-768x1024.png"));
          shotSmall = true;
        } else if (!shotLarge) {
          await workerPage.setViewportSize({ width: 1920, height: 1080 });
          await sleep(100);
          screenshots.push(await screenshot(workerPage, "worker-1920x1080.png"));
          const box = await workerPage.locator("#start").boundingBox();
          assert.ok(box && box.height >= 48, "Start stays a touch target at 1920x1080");
          shotLarge = true;
        }
        // As a person would: not before the start window opens.
        await workerPage.waitForFunction(() => Number(document.querySelector("#current")?.dataset.startIn) <= 0.05, null, { timeout: 60000 });
        await workerPage.locator("#start").click();
        await workerPage.waitForFunction(() => document.querySelector("#current")?.getAttribute("data-started") === "true" || document.querySelector("#current")?.hidden, null, { timeout: 15000 });
        continue;
      }
      if (started && (await workerPage.locator("#done").isEnabled())) {
        const slot = await text(workerPage, "#task-slot");
        const colour = await text(workerPage, "#task-colour");
        const choices = await workerPage.locator("#cube-choices button[data-object]").count();
        if (choices > 1) {
          assert.equal(await workerPage.locator('#cube-choices button[aria-pressed="true"]').count(), 1, "one cube is chosen by default");
        }
        const otherToggle = workerPage.locator("#other-cubes-toggle");
        if (colour !== "blue") {
          // mosaic-4 has one cube of each other colour: nothing else to take.
          assert.equal(await otherToggle.count(), 0, `no other cube is offered for ${slot} (${colour})`);
        }
        if (!tookOther && (await otherToggle.count()) > 0) {
          tookOther = await takeAnotherCube(slot, colour);
          done.push(slot);
          continue;
        }
        // Not faster than the task's shortest duration: the end window's lower bound.
        await workerPage.waitForFunction(() => Number(document.querySelector("#current")?.dataset.finishIn) <= 0, null, { timeout: 60000 });
        reportedAt[slot] = await workerPage.evaluate(PAGE_NOW);
        await workerPage.locator("#done").click();
        done.push(slot);
        await workerPage.waitForFunction((task) => document.querySelector("#current")?.getAttribute("data-task-id") !== task || document.querySelector("#current")?.hidden, taskId, { timeout: 15000 });
        continue;
      }
      await sleep(100);
    }
    assert.ok(done.length >= 1, "the person did at least one task on the worker screen");
    measured.humanTasksOnWorkerScreen = done.length;
    assert.ok(tookOther, `one of the person's tasks listed another free cube that fits (done: ${done.join(", ")})`);
    measured.tookAnotherCube = tookOther;

    // Every slot filled, the execution SUCCEEDED, in the console's text and DOM.
    await consolePage.waitForFunction(() => document.querySelectorAll('.scene-mosaic g.slot[data-filled="true"]').length === 4, null, { timeout: 10000 });
    assert.equal(await text(consolePage, "#execution-state"), "SUCCEEDED");
    assert.equal(await text(consolePage, "#scene-summary").then((s) => s.startsWith("4 of 4 slots filled")), true);
    for (const label of ["A1", "A2", "B1", "B2"]) {
      const filledBy = await consolePage.locator(`.scene-mosaic g.slot[data-slot="${label}"]`).getAttribute("data-filled-by");
      assert.ok(filledBy, `${label} is filled`);
      assert.equal(await consolePage.locator(`.scene-mosaic g.cube[data-object="${filledBy}"]`).getAttribute("data-state"), "placed");
    }
    // The cube the person took instead of the offered one is the one in that slot.
    assert.equal(
      await consolePage.locator(`.scene-mosaic g.slot[data-slot="${tookOther.slot}"]`).getAttribute("data-filled-by"),
      tookOther.taken,
      `slot ${tookOther.slot} holds the cube the person chose, ${tookOther.taken} (offered: ${tookOther.offered})`,
    );
    // The Gantt chart has both workers, what happened drawn over the plan; the log says it succeeded.
    assert.ok((await consolePage.locator(".gantt .gantt-row[data-worker]").count()) >= 2);
    assert.ok((await consolePage.locator(".gantt .gantt-actual").count()) >= 4, "every task's actual span is drawn");
    assert.ok((await consolePage.locator('#event-log li[data-kind="EXECUTION_EVENT_KIND_SUCCEEDED"]').count()) === 1);
    assert.match(await text(consolePage, '#event-log li[data-kind="EXECUTION_EVENT_KIND_SUCCEEDED"] .log-kind'), /succeeded/);
    assert.notEqual(await text(consolePage, '[data-metric="processTimeS"]'), "");

    // The worker's report to the console's filled slot: the report, the executive's scene write, WatchScene.
    // Each filled slot's frame comes an animation frame after its DOM change.
    const filledAt = await until(
      "the frames after the slots were filled",
      async () => {
        const seen = await consolePage.evaluate(() => window.__filledAt);
        return done.every((slot) => seen[slot]?.frame) ? seen : null;
      },
      5000,
    ).catch(async () => consolePage.evaluate(() => window.__filledAt));
    const latencies = done.filter((slot) => filledAt[slot]?.frame).map((slot) => filledAt[slot].frame - reportedAt[slot]);
    assert.equal(latencies.length, done.length, `each slot the person filled was seen filled: done ${JSON.stringify(done)}, seen ${JSON.stringify(filledAt)}`);
    measured.reportToSlotShownMs = Math.round(Math.max(...latencies));
    measured.reportToSlotShownMsBySlot = Object.fromEntries(done.map((slot, i) => [slot, Math.round(latencies[i])]));
    measured.robotTasks = 4 - done.length;
    const arrows = await consolePage.evaluate(() => window.__arrows);
    const robotSlots = ["A1", "A2", "B1", "B2"].filter((slot) => !done.includes(slot));
    assert.ok(
      arrows.some((key) => robotSlots.includes(key.split(">")[1]) && key.split(">")[0].startsWith("cube-")),
      `the robot's running task was drawn as an arrow to one of its slots ${robotSlots}: ${JSON.stringify(arrows)}`,
    );
    const toolPathPoints = await consolePage.evaluate(() => window.__toolPathPoints ?? 0);
    assert.ok(toolPathPoints >= 2, `the robot's running task's tool path was drawn (${toolPathPoints} points)`);
    measured.toolPathPoints = toolPathPoints;

    await workerPage.waitForSelector('#connection[data-state="searching"], #connection[data-state="ended"]', { timeout: 20000 });
    screenshots.push(await screenshot(consolePage, "console-succeeded.png"));
    if (!shotSmall || !shotLarge) {
      // Fewer than two human dispatches: the idle worker screen at the sizes not yet taken.
      if (!shotSmall) {
        await workerPage.setViewportSize({ width: 768, height: 1024 });
        screenshots.push(await screenshot(workerPage, "worker-768x1024.png"));
      }
      await workerPage.setViewportSize({ width: 1920, height: 1080 });
      screenshots.push(await screenshot(workerPage, "worker-1920x1080.png"));
    }
    await processes.cell.stop();
  });

  await t.test("the pages survive a server restart", async () => {
    const away = serverGoesAway();
    const wentDown = Date.now();
    await processes.server.stop();
    await consolePage.waitForSelector('#connection:not([data-state="connected"])', { timeout: 30000 });
    const stopped = Date.now();
    processes.server = await startServer();
    const serving = Date.now();
    await consolePage.waitForSelector('#connection[data-state="connected"]', { timeout: 30000 });
    away.end();
    measured.restart = { serverStopMs: stopped - wentDown, serverStartMs: serving - stopped, consoleConnectedAfterServingMs: Date.now() - serving };
    // The scene again, as stored: four slots, all filled.
    await consolePage.waitForFunction(() => document.querySelectorAll('.scene-mosaic g.slot[data-filled="true"]').length === 4, null, { timeout: 10000 });
    // And it is live again: a new import shows (all slots empty again).
    await cli(["scene", "import", join(env.data, "scenes", "mosaic-4.json")]);
    await consolePage.waitForFunction(() => document.querySelectorAll('.scene-mosaic g.slot[data-filled="false"]').length === 4, null, { timeout: 10000 });
    await workerPage.waitForSelector('#connection[data-state="searching"]', { timeout: 30000 });
  });

  await t.test("an operator plans the mosaic, starts with a chosen strategy, the person refuses, the operator cancels", async () => {
    // Plan mosaic: the result with makespan, lower bound, gap and allocation.
    await consolePage.locator("#strategy").selectOption("PROCESS_STRATEGY_HR_BALANCING");
    await consolePage.locator("#plan-mosaic").click();
    await consolePage.waitForSelector('#plan-result[data-planned="true"]', { timeout: 180000 });
    assert.match(await text(consolePage, '[data-plan="makespan"]'), /^\d+\.\d s$/);
    assert.match(await text(consolePage, '[data-plan="lower-bound"]'), /^\d+\.\d s$/);
    assert.match(await text(consolePage, '[data-plan="gap"]'), /^(\d+\.\d %|–)$/);
    const allocated = await consolePage.locator("#plan-result .allocation li[data-worker]").evaluateAll((items) =>
      items.map((li) => Number(li.getAttribute("data-tasks"))),
    );
    assert.equal(allocated.reduce((a, b) => a + b, 0), 4, `the four tasks are allocated: ${allocated}`);

    // Start with that strategy (no robot this time), the person refuses the first task offered.
    await consolePage.locator("#start-execution").click();
    await consolePage.waitForFunction(
      (before) => {
        const state = document.querySelector("#execution-state")?.getAttribute("data-state");
        const id = document.querySelector("#execution-summary")?.getAttribute("data-execution-id");
        return id && id !== before && state === "EXECUTION_STATE_RUNNING";
      },
      firstExecution,
      { timeout: 180000 },
    );
    await workerPage.waitForSelector("#current:not([hidden])", { timeout: 60000 });
    await workerPage.waitForFunction(() => !document.querySelector("#refuse")?.disabled, null, { timeout: 15000 });
    const refused = await workerPage.locator("#current").getAttribute("data-task-id");
    await workerPage.locator("#refuse").click();
    await consolePage.waitForSelector(`#event-log li[data-kind="EXECUTION_EVENT_KIND_REFUSED"]`, { timeout: 15000 });
    assert.match(await text(consolePage, '#event-log li[data-kind="EXECUTION_EVENT_KIND_REFUSED"]'), new RegExp(`refused.*${refused.replace("PickPlace_", "")}`));

    // The server stops mid-run: the console shows the execution INTERRUPTED and offers Resume; resumed, it
    // runs again under its id and the worker screen joins it.
    const running = await consolePage.locator("#execution-summary").getAttribute("data-execution-id");
    assert.equal(await consolePage.locator("#resume-execution").isVisible(), false, "Resume only for an interrupted execution");
    const away = serverGoesAway();
    await processes.server.stop();
    processes.server = await startServer();
    await consolePage.waitForSelector('#execution-state[data-state="EXECUTION_STATE_INTERRUPTED"]', { timeout: 60000 });
    away.end();
    await consolePage.waitForFunction(() => !document.querySelector("#resume-execution")?.disabled, null, { timeout: 15000 });
    await consolePage.locator("#resume-execution").click();
    await consolePage.waitForSelector('#execution-state[data-state="EXECUTION_STATE_RUNNING"]', { timeout: 60000 });
    assert.equal(await consolePage.locator("#execution-summary").getAttribute("data-execution-id"), running);
    await consolePage.waitForSelector('#event-log li[data-kind="EXECUTION_EVENT_KIND_RESUMED"]', { timeout: 15000 });
    // Joined: its stream connected again. The task shown before the server went away stays on the screen
    // while the stream reconnects, so a task in view does not show the join; cancelled before it, the
    // screen would never be sent the stop below, and would look for the next execution without "ended".
    await workerPage.waitForSelector('#connection[data-state="connected"]', { timeout: 60000 });
    await workerPage.waitForSelector("#current:not([hidden])", { timeout: 60000 });

    // Cancel: the console shows it cancelled, the worker screen is told to stop and waits for the next.
    assert.equal(await consolePage.locator("#cancel-execution").isEnabled(), true);
    await consolePage.locator("#cancel-execution").click();
    await consolePage.waitForSelector('#execution-state[data-state="EXECUTION_STATE_CANCELLED"]', { timeout: 15000 });
    assert.equal(await text(consolePage, "#execution-state"), "CANCELLED");
    await workerPage.waitForFunction(() => /ended/.test(document.querySelector("#report-status")?.textContent ?? ""), null, { timeout: 15000 });
    await workerPage.waitForSelector('#connection[data-state="searching"]', { timeout: 15000 });
    // The watch stream can show CANCELLED before CancelExecution's own answer is back (a slow server, as
    // under ASan): the console stays busy until that answer, which must be the cancellation, and then
    // offers Start again.
    await consolePage.waitForFunction(() => document.querySelector("#control-status")?.dataset.busy === "false", null, { timeout: 15000 });
    assert.equal(await text(consolePage, "#control-status"), `cancelled ${running}`);
    assert.equal(await consolePage.locator("#start-execution").isEnabled(), true, "Start is enabled again");
  });

  await t.test("a viewer's token cannot press Start", async () => {
    const viewerToken = randomBytes(16).toString("hex");
    const operatorToken = randomBytes(16).toString("hex");
    const sha = (token) => createHash("sha256").update(token).digest("hex");
    const tokens = join(work, "tokens.txt");
    writeFileSync(tokens, `# test tokens\nsha256:${sha(viewerToken)} viewer test-viewer\nsha256:${sha(operatorToken)} operator test-operator\n`);
    const away = serverGoesAway();
    await processes.server.stop();
    processes.server = await startServer(["--tokens", tokens]);
    // The open console finds out that the server now wants a token, and asks for one.
    await consolePage.waitForSelector("#token-dialog[open]", { timeout: 30000 });
    await consolePage.getByLabel("Access token", { exact: true }).fill(viewerToken);
    await consolePage.getByRole("button", { name: "Use token" }).click();
    await consolePage.waitForSelector('#caller[data-role="viewer"]', { timeout: 15000 });
    await consolePage.waitForSelector('#connection[data-state="connected"]', { timeout: 30000 });
    away.end();
    assert.equal(await consolePage.locator("#read-only-note").isVisible(), true);
    assert.equal(await text(consolePage, "#read-only-note"), "viewer: read only");
    for (const id of ["#start-execution", "#plan-mosaic", "#cancel-execution"]) {
      assert.equal(await consolePage.locator(id).isDisabled(), true, `${id} is disabled for a viewer`);
    }
    // A viewer still sees the scene.
    await consolePage.waitForFunction(() => document.querySelectorAll(".scene-mosaic g.slot[data-slot]").length === 4, null, { timeout: 10000 });
    // Forced anyway, StartExecution with the viewer's token is refused: 403 PERMISSION_DENIED.
    const forced = await fetch(`${webUrl}/api/tandem.v1.ExecutionService/StartExecution`, {
      method: "POST",
      headers: { "Content-Type": "application/json", Authorization: `Bearer ${viewerToken}` },
      body: JSON.stringify({ mosaic: {}, clock: "CLOCK_MODE_REAL" }),
    });
    assert.equal(forced.status, 403);
    const body = await forced.json();
    assert.equal(body.codeName, "PERMISSION_DENIED");
    // And the operator's token would be let in (the viewer is refused for its role, not for a broken call).
    const caller = await fetch(`${webUrl}/api/caller`, { headers: { Authorization: `Bearer ${operatorToken}` } });
    assert.equal((await caller.json()).role, "operator");
    screenshots.push(await screenshot(consolePage, "console-viewer.png"));
  });

  await t.test("no console errors on either page (but failed calls while the server was stopped on purpose)", () => {
    const unexpected = consoleErrors.filter((e) => !expectedWhileAway(e));
    measured.failedCallsWhileServerAway = consoleErrors.length - unexpected.length;
    assert.deepEqual(unexpected, [], `console errors:\n${unexpected.map((e) => `${e.page}: ${e.text} ${e.url}`).join("\n")}`);
  });

  await t.test("screenshots of both pages are saved and not empty", () => {
    const names = screenshots.map((s) => s.file.split("/").pop());
    for (const name of ["console-succeeded.png", "console-viewer.png", "worker-768x1024.png", "worker-1920x1080.png"]) {
      assert.ok(names.includes(name), `${name} was taken`);
    }
    for (const shot of screenshots) assert.ok(statSync(shot.file).size > 5000, `${shot.file} is not empty`);
  });

  await t.test("targets: a scene change shown within 200 ms of its write, pages loaded within 1 s", () => {
    assert.ok(measured.setHumanStateShown.maxMs <= TARGET_SCENE_CHANGE_MS, `SetHumanState shown: ${JSON.stringify(measured.setHumanStateShown)}`);
    assert.ok(measured.updateObjectShown.maxMs <= TARGET_SCENE_CHANGE_MS, `UpdateObject shown: ${JSON.stringify(measured.updateObjectShown)}`);
    assert.ok(measured.consoleLoadEventMs <= TARGET_PAGE_LOAD_MS);
    assert.ok(measured.consoleFirstSceneMs <= TARGET_PAGE_LOAD_MS);
  });

  console.log(JSON.stringify({ tandemWebTargets: measured, targets: { sceneChangeMs: TARGET_SCENE_CHANGE_MS, pageLoadMs: TARGET_PAGE_LOAD_MS }, screenshots: screenshots.map((s) => s.file) }));
});
