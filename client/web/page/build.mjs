// Builds the page: type-checks the sources (tsc --noEmit, failing on any type error), bundles src/console.ts and
// src/worker.ts with esbuild into DIR/assets/, and copies the static files:
//   DIR/index.html  DIR/worker.html  DIR/assets/{console.js,worker.js,style.css}
// Usage: node build.mjs --outdir DIR [--no-typecheck]
import { spawnSync } from "node:child_process";
import { copyFileSync, mkdirSync, rmSync } from "node:fs";
import { createRequire } from "node:module";
import { dirname, join, resolve } from "node:path";
import { fileURLToPath } from "node:url";
import * as esbuild from "esbuild";

const here = dirname(fileURLToPath(import.meta.url));
const args = process.argv.slice(2);
let outdir = "";
let typecheck = true;
for (let i = 0; i < args.length; ++i) {
  if (args[i] === "--outdir" && i + 1 < args.length) outdir = args[++i];
  else if (args[i].startsWith("--outdir=")) outdir = args[i].slice("--outdir=".length);
  else if (args[i] === "--no-typecheck") typecheck = false;
  else {
    console.error(`build.mjs: unknown argument ${args[i]}\nusage: node build.mjs --outdir DIR [--no-typecheck]`);
    process.exit(2);
  }
}
if (!outdir) {
  console.error("usage: node build.mjs --outdir DIR [--no-typecheck]");
  process.exit(2);
}
outdir = resolve(outdir);

if (typecheck) {
  const tsc = createRequire(import.meta.url).resolve("typescript/bin/tsc");
  const checked = spawnSync(process.execPath, [tsc, "--noEmit", "-p", join(here, "tsconfig.json")], { stdio: "inherit" });
  if (checked.status !== 0) {
    console.error("build.mjs: type errors (tsc --noEmit): nothing built");
    process.exit(1);
  }
}

const assets = join(outdir, "assets");
rmSync(assets, { recursive: true, force: true });
mkdirSync(assets, { recursive: true });
try {
  await esbuild.build({
    entryPoints: { console: join(here, "src/console.ts"), worker: join(here, "src/worker.ts") },
    outdir: assets,
    bundle: true,
    format: "esm",
    target: ["es2020", "chrome100", "firefox100", "safari15"],
    minify: true,
    sourcemap: "linked",
    legalComments: "none",
    logLevel: "warning",
  });
} catch {
  // esbuild has printed the errors.
  process.exit(1);
}
copyFileSync(join(here, "static/index.html"), join(outdir, "index.html"));
copyFileSync(join(here, "static/worker.html"), join(outdir, "worker.html"));
copyFileSync(join(here, "static/style.css"), join(assets, "style.css"));
console.log(`build.mjs: built the page into ${outdir}`);
