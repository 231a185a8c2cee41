// The goal-space canvas's geometry (web/plane.js): `node --test tests/web/`.
import { test } from "node:test";
import assert from "node:assert/strict";
import { MARGIN, canvasSize, competenceColour, fmtTick, frame } from "../../web/plane.js";

const arm = [[0, 150], [-150, 150]];

test("the arm's space is drawn at equal scales, inside the margins, y upwards, and a pixel maps back to its point", () => {
  const [w, h] = [400, 700];
  const f = frame(arm, [0, 1], w, h);
  assert.equal(f.sx, f.sy);
  assert.ok(f.px(0) >= MARGIN.left - 1e-9 && f.px(150) <= w - MARGIN.right + 1e-9);
  assert.ok(f.py(150) >= MARGIN.top - 1e-9 && f.py(-150) <= h - MARGIN.bottom + 1e-9);
  assert.ok(f.py(100) < f.py(0), "larger y is higher on the canvas");
  for (const [x, y] of [[0, 0], [50, -20], [150, 150]]) {
    assert.ok(Math.abs(f.gx(f.px(x)) - x) < 1e-9 && Math.abs(f.gy(f.py(y)) - y) < 1e-9);
  }
});

test("a projection of more dimensions fills the canvas on each axis", () => {
  const quadruped = [[-7, 7], [-8, 8], [-3.2, 3.2]];
  const f = frame(quadruped, [0, 2], 500, 500);
  assert.notEqual(f.sx, f.sy);
  assert.ok(Math.abs(f.px(-7) - MARGIN.left) < 1e-9 && Math.abs(f.px(7) - (500 - MARGIN.right)) < 1e-9);
  const [w, h] = canvasSize(quadruped, [0, 1], 500, 1000);
  assert.equal(w, 500);
  assert.equal(w - MARGIN.left - MARGIN.right, h - MARGIN.top - MARGIN.bottom, "the space's area is a square");
});

test("the canvas takes the 2-D space's shape, within the panel's width and 80 % of the window", () => {
  const [w, h] = canvasSize(arm, [0, 1], 600, 1000);
  assert.ok(h <= 800 && w <= 600);
  const inner = [(w - MARGIN.left - MARGIN.right), (h - MARGIN.top - MARGIN.bottom)];
  assert.ok(Math.abs(inner[1] / inner[0] - 2) < 0.02, `${inner}: the arm's space is twice as tall as wide`);
  const [wide] = canvasSize(arm, [0, 1], 600, 3000);
  assert.equal(wide, 600, "a tall window lets the width bind");
});

test("competence runs from red at the floor to green at 0, and tick labels read well", () => {
  assert.equal(competenceColour(0, -0.5), "hsla(120, 75%, 40%, 1)");
  assert.equal(competenceColour(-0.5, -0.5), "hsla(0, 75%, 40%, 1)");
  assert.equal(competenceColour(-2, -0.5), "hsla(0, 75%, 40%, 1)", "below the floor stays red");
  assert.equal(competenceColour(-0.25, -0.5, 0.8), "hsla(60, 75%, 40%, 0.8)");
  assert.equal(fmtTick(-20), "−20");
  assert.equal(fmtTick(0.25), "0.25");
  assert.equal(fmtTick(2.5), "2.5");
});
