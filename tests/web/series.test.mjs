// The dashboard's DOM-free curve code (web/series.js): `node --test tests/web/`.
import { test } from "node:test";
import assert from "node:assert/strict";
import { align, pan, rollingMean, spans, ticks, xRange } from "../../web/series.js";

test("series with their own x values share one x axis, with gaps where a series has no point", () => {
  const data = align([
    { points: [[0, 5], [20000, 3], [40000, 2]] },
    { points: [[0, 6], [10000, 4], [40000, NaN]] },
  ]);
  assert.deepEqual(data, [
    [0, 10000, 20000, 40000],
    [5, null, 3, 2],
    [6, 4, null, null],
  ]);
  assert.deepEqual(align([]), [[]]);
  assert.deepEqual(align([{ points: [] }]), [[], []]);
});

test("the rolling mean is over the last k values, fewer at the start", () => {
  const points = [[1, -1], [2, 0], [3, -0.5], [4, -0.5]];
  assert.deepEqual(rollingMean(points, 2), [[1, -1], [2, -0.5], [3, -0.25], [4, -0.5]]);
  assert.deepEqual(rollingMean([], 20), []);
});

test("one evaluation point gets an x range around it, not 0–1", () => {
  assert.deepEqual(xRange(0, 200000), [0, 200000]);
  assert.deepEqual(xRange(0, 0), [0, 1]);
  assert.deepEqual(xRange(-5, -5), [-6, -4]);
  assert.deepEqual(xRange(20000, 20000), [18000, 22000]);
  assert.deepEqual(xRange(null, null), [0, 1]);
});

test("stages span from each start to the next, the last to the end", () => {
  assert.deepEqual(spans([300, 100, 200], 500), [[100, 200], [200, 300], [300, 500]]);
  assert.deepEqual(spans([], 10), []);
  assert.deepEqual(spans([50], 10), [[50, 50]]);
});

test("panning keeps the window's width and stays within the data", () => {
  assert.deepEqual(pan([10, 20], 5, [0, 100]), [15, 25]);
  assert.deepEqual(pan([10, 20], -50, [0, 100]), [0, 10]);
  assert.deepEqual(pan([10, 20], 500, [0, 100]), [90, 100]);
});

test("ticks are round numbers across the range", () => {
  assert.deepEqual(ticks(0, 150, 5), [0, 50, 100, 150]);
  assert.deepEqual(ticks(-150, 150, 6), [-150, -100, -50, 0, 50, 100, 150]);
  assert.deepEqual(ticks(-2.1, 2.1, 5), [-2, -1, 0, 1, 2]);
  assert.deepEqual(ticks(-2.1, 2.1, 4), [-2, 0, 2]);
  assert.deepEqual(ticks(0, 1, 5), [0, 0.2, 0.4, 0.6, 0.8, 1]);
  assert.deepEqual(ticks(3, 3), [3]);
});
