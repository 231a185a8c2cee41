// The dashboard in real headless Chromium: start `babble serve` on a free
// loopback port, open the page, and check what a person would: the goal space
// fills in, the p1 slider retunes the server, a click in the goal space gives
// the learner a goal that shows in the event log. Saves a screenshot.
//
//   BABBLE_BIN=target/release/babble node tests/browser/dashboard.test.mjs
//
// Needs Debian's chromium (/usr/bin/chromium, or $CHROMIUM) and playwright-core.

import { execFileSync, spawn } from "node:child_process";
import { mkdtempSync, mkdirSync, readFileSync, rmSync } from "node:fs";
import { tmpdir } from "node:os";
import { dirname, join, resolve } from "node:path";
import { fileURLToPath, pathToFileURL } from "node:url";
import assert from "node:assert/strict";
import { chromium } from "playwright-core";

const here = dirname(fileURLToPath(import.meta.url));
const root = resolve(here, "../..");
const bin = resolve(root, process.env.BABBLE_BIN || "target/release/babble");
const artifacts = resolve(root, process.env.ARTIFACTS || "target/artifacts");
mkdirSync(artifacts, { recursive: true });

const work = mkdtempSync(join(tmpdir(), "babble-browser-"));
const server = spawn(bin, ["serve", "--port", "0", "--runs", join(work, "runs"), "--speed", "4000", "--assets", join(root, "assets")], {
  stdio: ["ignore", "pipe", "inherit"],
});
const url = await new Promise((ok, fail) => {
  let out = "";
  const timer = setTimeout(() => fail(new Error(`no URL from babble serve; it said: ${out}`)), 30000);
  server.stdout.on("data", (d) => {
    out += d;
    const m = out.match(/dashboard at (http:\/\/\S+)/);
    if (m) { clearTimeout(timer); ok(m[1]); }
  });
  server.on("exit", (code) => fail(new Error(`babble serve exited with ${code}: ${out}`)));
});
console.log(`server at ${url}`);

const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM || "/usr/bin/chromium",
  args: ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
    "--disable-component-update", "--disable-sync", "--host-resolver-rules=MAP * ~NOTFOUND , EXCLUDE 127.0.0.1"],
});

let failed = false;
const checks = [];
async function check(name, body) {
  const t0 = Date.now();
  try {
    await body();
    checks.push(`ok   ${name} (${Date.now() - t0} ms)`);
  } catch (e) {
    failed = true;
    checks.push(`FAIL ${name}: ${e.message}`);
  }
}

async function until(what, probe, ms = 20000) {
  const t0 = Date.now();
  for (;;) {
    const v = await probe();
    if (v) return v;
    if (Date.now() - t0 > ms) throw new Error(`timed out waiting for ${what}`);
    await new Promise((r) => setTimeout(r, 100));
  }
}

const getJson = async (path) => (await fetch(new URL(path, url))).json();
// Where the page draws the point (x, y) of the space shown, in the canvas's CSS pixels.
let at;

try {
  const page = await browser.newPage({ viewport: { width: 1600, height: 1000 } });
  const errors = [];
  page.on("pageerror", (e) => errors.push(e.message));
  await page.goto(url);
  at = async (x, y) => { const [px, py] = await page.evaluate(([x, y]) => window.babbleSpacePixel(x, y), [x, y]); return { x: px, y: py }; };
  const [exp] = await getJson("/api/experiments");
  assert.ok(exp, "the default experiment is listed");

  await check("the goal-space canvas changes as goals arrive", async () => {
    const canvas = page.locator("#goal-space");
    await until("goals drawn", async () => Number(await canvas.getAttribute("data-goals")) > 0);
    const a = await canvas.evaluate((c) => c.toDataURL());
    const n = Number(await canvas.getAttribute("data-goals"));
    await until("more goals", async () => Number(await canvas.getAttribute("data-goals")) > n);
    await until("the picture to change", async () => (await canvas.evaluate((c) => c.toDataURL())) !== a);
  });

  await check("the curves have titled axes with ticks, a readout under the cursor, drag to zoom, Shift-drag to pan, a double-click to reset", async () => {
    const id = "competence-curve";
    await until("competence points", async () => Number(await page.locator(`#${id}`).getAttribute("data-points")) > 30);
    const axes = await page.evaluate((id) => window.babbleCharts[id].plot.axes.map((a) => ({ label: a.label, ticks: (a._values || []).filter((v) => v != null && v !== "").length })), id);
    assert.equal(axes[0].label, "step");
    assert.equal(axes[1].label, "competence γ");
    assert.ok(axes.every((a) => a.ticks >= 2), JSON.stringify(axes));
    const range = () => page.evaluate((id) => { const u = window.babbleCharts[id].plot; return [u.scales.x.min, u.scales.x.max]; }, id);
    const over = page.locator(`#${id} .u-over`);
    const box = await over.boundingBox();
    const y = box.y + box.height / 2;
    await page.mouse.move(box.x + box.width / 2, y);
    const readout = page.locator(`#${id} .u-legend .u-series`).nth(1).locator(".u-value");
    await until("a value under the cursor", async () => /^-?\d/.test(await readout.textContent()));
    const whole = await range();
    await page.mouse.move(box.x + box.width * 0.2, y);
    await page.mouse.down();
    await page.mouse.move(box.x + box.width * 0.5, y, { steps: 5 });
    await page.mouse.up();
    const zoomed = await range();
    assert.ok(zoomed[1] - zoomed[0] < 0.5 * (whole[1] - whole[0]), `zoomed ${zoomed} within ${whole}`);
    // New points arrive; the window stays where it was put.
    const n = Number(await page.locator(`#${id}`).getAttribute("data-points"));
    await until("more points", async () => Number(await page.locator(`#${id}`).getAttribute("data-points")) > n);
    assert.deepEqual(await range(), zoomed);
    await page.keyboard.down("Shift");
    await page.mouse.move(box.x + box.width * 0.6, y);
    await page.mouse.down();
    await page.mouse.move(box.x + box.width * 0.4, y, { steps: 5 });
    await page.mouse.up();
    await page.keyboard.up("Shift");
    const panned = await range();
    assert.ok(panned[0] > zoomed[0] && Math.abs((panned[1] - panned[0]) - (zoomed[1] - zoomed[0])) < 1e-6 * zoomed[1], `panned ${panned} from ${zoomed}`);
    await over.dblclick();
    const reset = await range();
    assert.ok(reset[1] - reset[0] > whole[1] - whole[0] - 1, `reset ${reset}, whole ${whole}`);
    await page.mouse.move(0, 0);
  });

  await check("moving the p1 slider changes the server's p1/p2/p3", async () => {
    await page.locator("#p1").fill("0.4");
    const e = await until("p1 = 0.4 on the server", async () => {
      const x = await getJson(`/api/experiments/${exp.id}`);
      return Math.abs(x.modes.p1 - 0.4) < 1e-9 ? x : null;
    });
    assert.ok(Math.abs(e.modes.p1 + e.modes.p2 + e.modes.p3 - 1) < 1e-6, `sum is 1: ${JSON.stringify(e.modes)}`);
    await until("the page to say so", async () => (await page.locator("#message").textContent()).includes("p1/p2/p3 = 0.40"));
  });

  await check("the split weight box retunes the server's region tree", async () => {
    await page.locator("#mean_weight").fill("1.5");
    await page.locator("#mean_weight").press("Enter");
    await until("mean_weight = 1.5 on the server", async () => (await getJson(`/api/experiments/${exp.id}`)).regions.mean_weight === 1.5);
    await until("the page to say so", async () => (await page.locator("#message").textContent()).includes("split weight 1.5"));
    await until("the page's log to show it", async () => (await page.locator("#log").textContent()).includes("split weight 1.5"));
  });

  await check("a click in the goal space gives a goal that shows in the event log", async () => {
    const canvas = page.locator("#goal-space");
    // Aim at the goal (25, 0), inside the reachable half disc, where the page draws it.
    await canvas.click({ position: await at(25, 0) });
    const log = await until("a goals entry in the server's log", async () => {
      const l = await getJson(`/api/experiments/${exp.id}/events`);
      return l.find((x) => x.action === "goals") ? l : null;
    });
    const given = log.find((x) => x.action === "goals").goals[0];
    assert.ok(given[0] > 0 && given[0] < 50 && Math.abs(given[1]) < 20, `goal where clicked: ${given}`);
    await until("the page's log to show it", async () => (await page.locator("#log").textContent()).includes("goals"));
    await until("the learner's attempt at it to be drawn", async () => page.evaluate(() => window.babble.social.some((s) => s.reached)));
  });

  await check("demonstrate mode: a click gives the teacher's posture as a demonstration, drawn beside the arm", async () => {
    const canvas = page.locator("#goal-space");
    assert.ok(await page.locator("#demonstrate-label").isVisible(), "the arm can be taught");
    await page.locator("#demonstrate").check();
    await canvas.click({ position: await at(30, 10) });
    const log = await until("a demonstrations entry in the server's log", async () => {
      const l = await getJson(`/api/experiments/${exp.id}/events`);
      return l.find((x) => x.action === "demonstrations") ? l : null;
    });
    assert.equal(log.find((x) => x.action === "demonstrations").commands[0].length, 15, "a posture of the 15 joints");
    await until("the page's log to show it", async () => (await page.locator("#log").textContent()).includes("a posture of 15 joints"));
    await until("the demonstration's marker", async () => Number(await canvas.getAttribute("data-demos")) > 0);
    const reached = await page.evaluate(() => window.babble.demos[0].reached);
    assert.ok(Math.hypot(reached[0] - 30, reached[1] - 10) < 2, `the hand where clicked: ${reached}`);
    await until("the posture ghosted beside the arm", async () => (await page.locator("#pose").getAttribute("data-ghost")) === "1");
    await page.locator("#demonstrate").uncheck();
  });

  await check("island mode: a click opens an island, drawn and listed, and its remove button closes it", async () => {
    const canvas = page.locator("#goal-space");
    assert.ok(await page.locator("#island-label").isVisible(), "SAGG-RIAC opens islands");
    await page.locator("#island").check();
    await canvas.click({ position: await at(40, -30) });
    await until("a goals entry opening an island in the server's log", async () => {
      const l = await getJson(`/api/experiments/${exp.id}/events`);
      return l.some((x) => x.action === "goals" && x.island);
    });
    await until("the page's log to show it", async () => (await page.locator("#log").textContent()).includes("opening an island"));
    await until("the island drawn", async () => Number(await canvas.getAttribute("data-islands")) === 1);
    const item = page.locator("#islands li[data-island]");
    await until("the island listed", async () => (await item.count()) === 1);
    assert.match(await item.textContent(), /island 0 at \((39|40)\.\d, -(29|30)\.\d\)/);
    await item.locator("button").click();
    await until("remove-island in the server's log", async () => (await getJson(`/api/experiments/${exp.id}/events`)).some((x) => x.action === "remove-island" && x.island === 0));
    await until("the island gone from the page", async () => Number(await canvas.getAttribute("data-islands")) === 0 && (await item.count()) === 0);
    await page.locator("#island").uncheck();
  });

  await check("the newcomer's path: pause, then download the run folder as one zip", async () => {
    await page.locator("#pause").click();
    await until("the server to say paused", async () => (await getJson(`/api/experiments/${exp.id}`)).status === "paused");
    const link = page.locator("#archive");
    await until("the archive link", async () => (await link.count()) > 0);
    const [download] = await Promise.all([page.waitForEvent("download"), link.click()]);
    assert.equal(download.suggestedFilename(), `${exp.id}.zip`);
    const bytes = readFileSync(await download.path());
    assert.equal(bytes.subarray(0, 2).toString(), "PK", "a zip archive");
    for (const f of ["config.toml", "goals.csv", "interventions.jsonl"]) {
      assert.ok(bytes.includes(Buffer.from(`${exp.id}/${f}`)), `${f} in the archive`);
    }
    await page.locator("#resume").click();
    await until("running again", async () => (await getJson(`/api/experiments/${exp.id}`)).status === "running");
  });

  await check("a McSAGG-RIAC experiment shows its clock ψ(t)", async () => {
    const res = await fetch(new URL("/api/experiments", url), {
      method: "POST",
      headers: { "content-type": "application/json" },
      body: JSON.stringify({ preset: "arm3-mcsagg", seed: 1 }),
    });
    assert.equal(res.status, 201);
    const { id } = await res.json();
    await until("the new experiment in the list", async () => (await page.locator(`#experiment option[value="${id}"]`).count()) > 0);
    await page.locator("#experiment").selectOption(id);
    await until("the ψ panel", async () => page.locator("#psi-panel").isVisible());
    // Another arm run can be overlaid on its error curve (the quadruped's, below, cannot).
    await until("the first arm run among the overlays", async () => (await page.locator("#overlay").textContent()).includes(exp.id));
    await until("ψ to move", async () => page.evaluate(() => window.babble.psi.some(([, psi]) => psi > 0)));
    const psiMax = await page.evaluate(() => window.babbleCharts["psi-curve"].lines);
    assert.deepEqual(psiMax.map((l) => [l.label, l.y]), [["ψ_max", (await getJson(`/api/experiments/${id}`)).config.maturation.clock.psi_max]]);
    await page.screenshot({ path: join(artifacts, "dashboard-mcsagg.png"), fullPage: true });
  });

  await check("a quadruped experiment shows its (u, v, θ) projections, its body and its gait", async () => {
    const res = await fetch(new URL("/api/experiments", url), {
      method: "POST",
      headers: { "content-type": "application/json" },
      body: JSON.stringify({ preset: "quadruped-sagg-riac", seed: 1, overrides: { "evaluation.every": 0 } }),
    });
    assert.equal(res.status, 201);
    const { id } = await res.json();
    await until("the new experiment in the list", async () => (await page.locator(`#experiment option[value="${id}"]`).count()) > 0);
    await page.locator("#experiment").selectOption(id);
    await until("the projection choice", async () => page.locator("#projection").isVisible());
    // The arm runs are not offered as overlays of a quadruped's error (other units).
    await until("no arm run among the overlays", async () => !(await page.locator("#overlay").textContent()).includes("arm"));
    const options = await page.locator("#projection option").allTextContents();
    assert.deepEqual(options, ["u × v", "u × θ", "v × θ"]);
    await until("goals drawn", async () => Number(await page.locator("#goal-space").getAttribute("data-goals")) > 0);
    const before = await page.locator("#goal-space").evaluate((c) => c.toDataURL());
    await page.locator("#projection").selectOption("0,2");
    await until("the u × θ picture", async () => (await page.locator("#goal-space").evaluate((c) => c.toDataURL())) !== before);
    await until("the gait view", async () => page.locator("#gait").isVisible());
    const blank = await page.evaluate(() => { const c = document.createElement("canvas"); c.width = 10; c.height = 10; return c.toDataURL(); });
    await until("a gait fetched", async () => page.evaluate(() => document.querySelector("#gait").dataset.frames > 0), 30000);
    const g = await page.locator("#gait").evaluate((c) => c.toDataURL());
    assert.notEqual(g, blank);
    // Its teacher: a click in demonstrate mode gives the library's synergy for that point.
    await page.locator("#projection").selectOption("0,1");
    assert.ok(await page.locator("#demonstrate-label").isVisible(), "the quadruped can be taught");
    await page.locator("#demonstrate").check();
    const canvas = page.locator("#goal-space");
    const box = await canvas.boundingBox();
    await canvas.click({ position: { x: box.width / 2 + 8, y: box.height / 2 - 8 } });
    await until("a demonstrations entry of a synergy in the server's log", async () =>
      (await getJson(`/api/experiments/${id}/events`)).some((x) => x.action === "demonstrations" && x.commands[0].length === 24));
    await until("the demonstration's marker", async () => Number(await canvas.getAttribute("data-demos")) > 0);
    await page.locator("#demonstrate").uncheck();
    await page.screenshot({ path: join(artifacts, "dashboard-quadruped.png"), fullPage: true });
  });

  await check("a playground experiment shows its mat, its behaviour curves growing and its stages", async () => {
    const res = await fetch(new URL("/api/experiments", url), {
      method: "POST",
      headers: { "content-type": "application/json" },
      body: JSON.stringify({ preset: "playground-iac", seed: 4, speed: 3000 }),
    });
    assert.equal(res.status, 201);
    const { id } = await res.json();
    await until("the new experiment in the list", async () => (await page.locator(`#experiment option[value="${id}"]`).count()) > 0);
    await page.locator("#experiment").selectOption(id);
    await until("the behaviour panel", async () => page.locator("#behaviour-panel").isVisible());
    assert.equal(await page.locator("#psi-panel").isVisible(), false);
    await until("the mat drawn after an action", async () => Number(await page.locator("#pose").getAttribute("data-action")) > 0);
    const points = async () => Number(await page.locator("#primitives-curve").getAttribute("data-points"));
    await until("behaviour points", async () => (await points()) > 2);
    const before = await points();
    await until("the curves to grow", async () => (await points()) > before);
    const legend = await page.locator("#looking-curve .u-legend").textContent();
    for (const name of ["nothing", "ear", "toy", "adult"]) assert.ok(legend.includes(name), legend);
    await until("stage 1, shaded", async () => (await page.locator("#stages-text").textContent()).includes("1 (individuation)"), 30000);
    // IAC's ε from the page reaches the server and the log.
    await until("IAC's controls", async () => page.locator("#iac-params").isVisible());
    assert.equal(await page.locator("#modes").isVisible(), false, "IAC has no p1/p2/p3");
    await page.locator("#epsilon").fill("0.2");
    await page.locator("#epsilon").dispatchEvent("change");
    await until("ε = 0.2 on the server", async () => (await getJson(`/api/experiments/${id}`)).iac.epsilon === 0.2);
    await until("the change in the log", async () => (await page.locator("#log").textContent()).includes("iac ε 0.2, C1 250, τ 15"));
    // The split switch is a check box: off reaches the server as false.
    await page.locator("#split").uncheck();
    await until("split off on the server", async () => (await getJson(`/api/experiments/${id}`)).iac.split === false);
    await until("no split in the log", async () => (await page.locator("#log").textContent()).includes("no split"));
    // The big canvas is SM(t): its regions (split before the switch went off) and the actions drawn.
    assert.equal(await page.locator("#space-title").textContent(), "Sensorimotor space SM(t)");
    assert.ok(await page.locator("#space-hint-actions").isVisible());
    assert.equal(await page.locator("#projection").inputValue(), "3,4", "head pan × head tilt first");
    await until("SM(t)'s leaves drawn", async () => Number(await page.locator("#goal-space").getAttribute("data-leaves")) > 1);
    assert.ok(Number(await page.locator("#goal-space").getAttribute("data-goals")) > 0, "the actions drawn");
    const mat = await page.locator("#pose").evaluate((c) => c.toDataURL());
    const blank = await page.evaluate(() => { const c = document.createElement("canvas"); c.width = 10; c.height = 10; return c.toDataURL(); });
    assert.notEqual(mat, blank);
    await page.screenshot({ path: join(artifacts, "dashboard-playground.png"), fullPage: true });
  });

  await check("the create form's seed, steps, speed and start paused reach the server", async () => {
    await page.locator("#preset").selectOption("arm7-sagg-riac");
    await page.locator("#seed").fill("7");
    await page.locator("#new-steps").fill("30000");
    await page.locator("#new-speed").fill("500");
    await page.locator("#new-paused").check();
    await page.locator("#create button[type=submit]").click();
    const made = await until("the experiment made by the form", async () =>
      (await getJson("/api/experiments")).find((x) => x.id.startsWith("arm7-sagg-riac-s7"))).catch(async (e) => {
      throw new Error(`${e.message}; the page says: ${await page.locator("#message").textContent()}`);
    });
    const e = await getJson(`/api/experiments/${made.id}`);
    assert.equal(e.status, "paused");
    assert.equal(e.speed, 500);
    assert.equal(e.budget, 30000);
    await page.locator("#new-speed").fill("-3");
    await page.locator("#create button[type=submit]").click();
    await until("a word about the speed", async () => (await page.locator("#message").textContent()).includes("speed must be a number ≥ 0"));
  });

  await check("a finished run is continued with more steps, and a reload keeps its whole history", async () => {
    await page.locator("#preset").selectOption("arm7-sagg-riac");
    await page.locator("#seed").fill("12");
    await page.locator("#new-steps").fill("15000");
    await page.locator("#new-speed").fill("0");
    await page.locator("#new-paused").uncheck();
    await page.locator("#create button[type=submit]").click();
    const id = await until("the new experiment selected", async () => { const v = await page.locator("#experiment").inputValue(); return v.startsWith("arm7-sagg-riac-s12") && v; });
    await until("the run to finish", async () => (await page.locator("#status").textContent()) === "finished", 60000);
    assert.equal(await page.locator("#continue").textContent(), "Continue");
    await page.locator("#more-steps").fill("10000");
    await page.locator("#continue").click();
    await until("the continued run to finish at 25,000 steps", async () =>
      (await page.locator("#status").textContent()) === "finished" && (await page.locator("#progress").textContent()).startsWith("step 25,000 / 25,000"), 60000);
    await until("the extension in the log", async () => (await page.locator("#log").textContent()).includes("extend +10,000 steps"));
    const file = async (name) => (await (await fetch(new URL(`/api/experiments/${id}/files/${name}`, url))).text()).trim().split("\n").slice(1);
    const evaluated = (await file("evaluation.csv")).map((r) => Number(r.split(",")[0]));
    assert.equal(evaluated.at(-1), 25000);
    // A chart is made when first drawn: none yet (just after a reload) is null, not an error.
    const drawn = (chart) => page.evaluate((chart) => { const c = window.babbleCharts[chart]; return c?.plot ? Array.from(c.plot.data[0]) : null; }, chart);
    await until("the error curve through the new end", async () => JSON.stringify(await drawn("error-curve")) === JSON.stringify(evaluated));
    const competence = await drawn("competence-curve");
    assert.ok(competence?.length > 20, `${competence?.length} competence points`);
    // The interest panel draws the current top leaves, a point for each goal
    // (not sub-goal) filed there: the same steps as the run's goals.csv.
    const interest = await drawn("interest-curve");
    const regions = await page.evaluate(() => window.babbleCharts["interest-curve"].plot.series.slice(1).map((s) => Number(s.label.replace("region ", ""))));
    const goalSteps = (await file("goals.csv")).map((r) => r.split(",")).filter((c) => c[1] === "" && c.at(-1) !== "" && regions.includes(Number(c[3]))).map((c) => Number(c[0]));
    assert.ok(interest?.length > 0, "no interest points");
    assert.deepEqual(interest, [...new Set(goalSteps)].sort((a, b) => a - b), `regions ${regions}`);
    await page.reload();
    assert.equal(await until("the same experiment after the reload", async () => (await page.locator("#experiment").inputValue()) || null), id);
    await until("the whole error curve, from the run's files", async () => JSON.stringify(await drawn("error-curve")) === JSON.stringify(evaluated));
    await until("the competence curve it had, from the run's files", async () => JSON.stringify(await drawn("competence-curve")) === JSON.stringify(competence));
    await until("the interest curves it had", async () => JSON.stringify(await drawn("interest-curve")) === JSON.stringify(interest));
    await page.screenshot({ path: join(artifacts, "dashboard-continued.png"), fullPage: true });
  });

  await check("switching experiments keeps the intervention log at the server's count", async () => {
    await page.locator("#experiment").selectOption(exp.id);
    const server = await getJson(`/api/experiments/${exp.id}/events`);
    assert.ok(server.length >= 4, `${server.length} interventions`);
    await until("the page's log at the server's count", async () => (await page.locator("#log li").count()) === server.length);
    // The stream drops and comes back (the page reconnects after a second):
    // its snapshot brings every intervention again, to be merged, not added.
    await page.evaluate(() => window.babbleDropStream());
    await new Promise((r) => setTimeout(r, 2500));
    assert.equal(await page.locator("#log li").count(), (await getJson(`/api/experiments/${exp.id}/events`)).length);
  });

  await check("no script errors", async () => assert.deepEqual(errors, []));

  await check("a reproduction's report.html opens offline, every claim with a verdict and the figures inlined", async () => {
    const out = join(work, "reproduction");
    execFileSync(bin, ["reproduce", "--scale", "smoke", "--only", "playground,arm-7dof", "--out", out, "--assets", join(root, "assets")], { stdio: "ignore" });
    const report = await browser.newPage({ viewport: { width: 1600, height: 1000 } });
    // Offline: nothing but the file itself may load.
    await report.route("**/*", (r) => (r.request().url().startsWith("file:") || r.request().url().startsWith("data:") ? r.continue() : r.abort()));
    await report.goto(pathToFileURL(join(out, "report.html")).href);
    const rows = await report.locator("table tr").count();
    const claims = readFileSync(join(root, "assets/reproduce/claims.toml"), "utf8").split("[[claim]]").slice(1).filter((c) => /comparison = "(playground|arm-7dof)"/.test(c)).length;
    assert.equal(rows - 1, claims, "a row per claim of the comparisons run");
    const verdicts = await report.locator("table tr td:last-child").allTextContents();
    assert.ok(verdicts.every((v) => /^(reproduced|not reproduced|inconclusive) \(smoke\)$/.test(v)), verdicts.join(", "));
    const images = await report.locator("img").evaluateAll((imgs) => imgs.map((i) => i.complete && i.naturalWidth > 0));
    assert.ok(images.length >= 1 && images.every(Boolean), `figures drawn: ${images}`);
    await report.screenshot({ path: join(artifacts, "report.png"), fullPage: true });
    await report.close();
  });
  // Each panel of the arm's page, at 1600 × 1000, for whoever reads the artifacts.
  await page.locator("#experiment").selectOption(exp.id);
  await new Promise((r) => setTimeout(r, 1000));
  mkdirSync(join(artifacts, "panels"), { recursive: true });
  const panels = page.locator(".space, .panel:visible");
  for (let i = 0; i < (await panels.count()); i++) {
    const p = panels.nth(i);
    const title = ((await p.locator("h2").first().textContent().catch(() => "")) || `panel ${i}`).split("(")[0].trim().toLowerCase().replace(/[^a-z0-9ψ]+/g, "-");
    await p.screenshot({ path: join(artifacts, "panels", `${String(i).padStart(2, "0")}-${title || "goal-space"}.png`) });
  }
  await page.screenshot({ path: join(artifacts, "dashboard.png"), fullPage: true });
  console.log(`screenshot: ${join(artifacts, "dashboard.png")}`);
  await check("the chapter's reproduction checked into docs/ (quick scale) opens offline, every claim with a verdict", async () => {
    const dir = join(root, "docs/results/reproduction/quick");
    const report = await browser.newPage({ viewport: { width: 1600, height: 1000 } });
    await report.route("**/*", (r) => (r.request().url().startsWith("file:") || r.request().url().startsWith("data:") ? r.continue() : r.abort()));
    await report.goto(pathToFileURL(join(dir, "report.html")).href);
    const claims = readFileSync(join(root, "assets/reproduce/claims.toml"), "utf8").split("[[claim]]").length - 1;
    const verdicts = await report.locator("table tr td:last-child").allTextContents();
    assert.equal(verdicts.length, claims, "a row per claim of assets/reproduce/claims.toml: run the quick reproduction again after adding one");
    assert.ok(verdicts.every((v) => /^(reproduced|not reproduced|inconclusive)$/.test(v)), verdicts.join(", "));
    const images = await report.locator("img").evaluateAll((imgs) => imgs.map((i) => i.complete && i.naturalWidth > 0));
    assert.ok(images.length >= 7 && images.every(Boolean), `figures drawn: ${images}`);
    await report.screenshot({ path: join(artifacts, "report-quick.png"), fullPage: true });
    await report.close();
  });

  await check("Rerun's web viewer opens an experiment's recording in babble's layout", async () => {
    // A server of its own, with Rerun's gRPC proxy and web viewer on free ports.
    const base = 20000 + Math.floor(Math.random() * 20000);
    const rr = spawn(bin, ["serve", "--port", "0", "--no-default", "--runs", join(work, "rerun-runs"), "--assets", join(root, "assets"),
      "--rerun-web", "--rerun-port", String(base), "--rerun-web-port", String(base + 1)], { stdio: ["ignore", "pipe", "pipe"] });
    try {
      const [dashboard, viewer] = await new Promise((ok, fail) => {
        let out = "";
        const timer = setTimeout(() => fail(new Error(`babble serve --rerun-web said: ${out}`)), 30000);
        // The dashboard's address is on standard output, the viewer's on standard error.
        const read = (d) => {
          out += d;
          const a = out.match(/dashboard at (http:\/\/\S+)/), b = out.match(/Rerun web viewer at (http:\/\/\S+)/);
          if (a && b) { clearTimeout(timer); ok([a[1], b[1]]); }
        };
        rr.stdout.on("data", read);
        rr.stderr.on("data", read);
      });
      const made = await (await fetch(new URL("/api/experiments", dashboard), { method: "POST", headers: { "content-type": "application/json" },
        body: JSON.stringify({ preset: "arm7-sagg-riac", seed: 3, overrides: { steps: 20000, "evaluation.every": 2000 } }) })).json();
      await until("the run to finish", async () => (await (await fetch(new URL(`/api/experiments/${made.id}`, dashboard))).json()).status === "finished", 60000);
      // The viewer draws with WebGL: Chromium's software rasteriser, not --disable-gpu.
      const gl = await chromium.launch({ executablePath: process.env.CHROMIUM || "/usr/bin/chromium",
        args: ["--headless", "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--ignore-gpu-blocklist", "--no-first-run",
          "--host-resolver-rules=MAP * ~NOTFOUND , EXCLUDE 127.0.0.1"] });
      try {
        const page = await gl.newPage({ viewport: { width: 1600, height: 1000 } });
        const panics = [];
        page.on("pageerror", (e) => panics.push(e.message));
        await page.goto(viewer);
        await page.waitForSelector("canvas", { timeout: 30000 });
        // It has drawn the recording when its picture stops changing.
        let last = null, shot = null;
        await until("the viewer's picture to settle", async () => {
          await new Promise((r) => setTimeout(r, 3000));
          shot = await page.screenshot();
          const settled = last && Math.abs(shot.length - last.length) < 0.01 * shot.length;
          last = shot;
          return settled;
        }, 90000);
        await page.screenshot({ path: join(artifacts, "rerun-viewer.png") });
        assert.deepEqual(panics, []);
        // Panels with curves, regions and goals compress worse than the viewer with
        // nothing to show (measured: ~80 kB empty, ~190 kB with this run).
        assert.ok(shot.length > 130000, `the viewer's picture is ${shot.length} bytes: nothing drawn?`);
      } finally {
        await gl.close();
      }
    } finally {
      rr.kill("SIGTERM");
      await new Promise((r) => rr.on("exit", r));
    }
  });

} finally {
  await browser.close();
  server.kill("SIGTERM");
  await new Promise((r) => server.on("exit", r));
  rmSync(work, { recursive: true, force: true });
}

console.log(checks.join("\n"));
process.exit(failed ? 1 : 0);
