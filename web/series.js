// The curves' data, without the DOM: what the charts draw is computed here
// from the engine's events, so that it can be tested with `node --test`
// (tests/web/). Every function is pure.

// Series of [x, y] points, each with its own x values, as the columns a
// chart of one x axis takes: the sorted union of every series' x, then one
// column per series with null where that series has no point (drawn as a
// gap bridged by the line).
export function align(series) {
  const xs = [...new Set(series.flatMap((s) => s.points.map((p) => p[0])))].sort((a, b) => a - b);
  const at = new Map(xs.map((x, i) => [x, i]));
  const columns = series.map((s) => {
    const col = new Array(xs.length).fill(null);
    for (const [x, y] of s.points) col[at.get(x)] = Number.isFinite(y) ? y : null;
    return col;
  });
  return [xs, ...columns];
}

// The mean of the last `k` values at each point (fewer at the start).
export function rollingMean(points, k) {
  const out = [];
  let sum = 0;
  points.forEach(([x, y], i) => {
    sum += y;
    if (i >= k) sum -= points[i - k][1];
    out.push([x, sum / Math.min(i + 1, k)]);
  });
  return out;
}

// The x range a chart shows for data from `min` to `max`: the data's own,
// and, for a single x (one evaluation so far), that x with room on either
// side (none below 0 for data that has none) instead of an empty 0–1 axis.
export function xRange(min, max) {
  if (min == null || max == null) return [0, 1];
  if (max > min) return [min, max];
  const pad = Math.max(1, Math.abs(min) * 0.1);
  return [min >= 0 ? Math.max(0, min - pad) : min - pad, max + pad];
}

// The stretches between successive starts, the last one open until `end`:
// [[from, to]] for shading stages on a curve.
export function spans(starts, end) {
  const sorted = [...starts].sort((a, b) => a - b);
  return sorted.map((from, i) => [from, i + 1 < sorted.length ? sorted[i + 1] : Math.max(end, from)]);
}

// The x window after panning [min, max] by `dx`, kept within [lo, hi]
// (the data's extent) without changing its width.
export function pan([min, max], dx, [lo, hi]) {
  const width = max - min;
  let a = min + dx;
  a = Math.max(lo, Math.min(a, hi - width));
  return [a, a + width];
}

// About `count` round tick values (1, 2 or 5 times a power of ten apart)
// from `lo` to `hi`, both included where they fall on the step.
export function ticks(lo, hi, count = 5) {
  if (!(hi > lo) || !(count >= 1)) return [lo];
  const raw = (hi - lo) / count;
  const power = 10 ** Math.floor(Math.log10(raw));
  const step = [1, 2, 5, 10].map((m) => m * power).find((s) => s >= raw);
  const out = [];
  for (let v = Math.ceil(lo / step - 1e-9) * step; v <= hi + step * 1e-9; v += step) out.push(Math.abs(v) < step * 1e-9 ? 0 : Number(v.toPrecision(12)));
  return out;
}
