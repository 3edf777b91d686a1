// Label placement for the isodex report's 3-D view (embedded before
// tools/report_app.js). Pure geometry over screen rectangles, in CSS pixels
// of the view: each label goes next to one of its anchors (the projected
// ends of its element), at the first position, nearest first, that stays
// inside its cell and overlaps no label already placed and no obstacle
// (the legend, the captions). A first pass also keeps labels off the
// drawn part (`covered` tells how much of a box the part covers), a second
// accepts any free place; a label placed away from its anchor gets a
// leader line; a label with no free position is dropped. Labels are placed
// in the order given (the whole part's first, then by rank), so the
// important ones get the best places.
(function () {
  'use strict';
  const kPad = 3;  // free pixels kept around every placed box
  // Distances from the anchor tried in turn; 0 puts the box beside it.
  const kDistances = [0, 16, 34, 58, 90, 130, 180, 240];
  // The first pass accepts a box when the part covers at most this of it.
  const kOffPart = 0.08;
  // Directions tried at each distance: right, up-right, up, up-left, left,
  // down-left, down, down-right.
  const kDirections = [[1, 0], [1, -1], [0, -1], [-1, -1], [-1, 0], [-1, 1], [0, 1], [1, 1]];

  function overlaps(a, b) {
    return a.x < b.x + b.w + kPad && b.x < a.x + a.w + kPad &&
           a.y < b.y + b.h + kPad && b.y < a.y + a.h + kPad;
  }
  function inside(r, bounds) {
    return r.x >= bounds.x && r.y >= bounds.y && r.x + r.w <= bounds.x + bounds.w &&
           r.y + r.h <= bounds.y + bounds.h;
  }
  function inBounds(p, bounds) {
    return p.x >= bounds.x && p.y >= bounds.y && p.x <= bounds.x + bounds.w &&
           p.y <= bounds.y + bounds.h;
  }
  // The box of size w x h at distance d from anchor a in direction dir.
  function boxAt(a, dir, d, w, h) {
    const gap = 4 + d;
    const x = dir[0] > 0 ? a.x + gap : dir[0] < 0 ? a.x - gap - w : a.x - w / 2;
    const y = dir[1] > 0 ? a.y + gap : dir[1] < 0 ? a.y - gap - h : a.y - h / 2;
    return { x: x, y: y, w: w, h: h };
  }
  // The point of rectangle r nearest to p.
  function nearestPoint(r, p) {
    return { x: Math.min(Math.max(p.x, r.x), r.x + r.w), y: Math.min(Math.max(p.y, r.y), r.y + r.h) };
  }

  // The first free box for `label` (see place), or null.
  function firstFree(label, taken, accept) {
    for (let di = 0; di < kDistances.length; ++di) {
      for (let ai = 0; ai < label.anchors.length; ++ai) {
        const a = label.anchors[ai];
        if (!inBounds(a, label.bounds)) continue;
        for (let k = 0; k < kDirections.length; ++k) {
          const r = boxAt(a, kDirections[k], kDistances[di], label.w, label.h);
          if (!inside(r, label.bounds) || !accept(r)) continue;
          if (taken.some(function (t) { return overlaps(r, t); })) continue;
          return { r: r, a: a };
        }
      }
    }
    return null;
  }

  // labels: [{w, h, anchors: [{x, y}], bounds: {x, y, w, h}}], in order of
  // importance; obstacles: [{x, y, w, h}]; covered(box): the fraction of
  // the box the part covers (0 when not given). Returns, per label, null
  // (dropped) or {x, y, w, h, anchor, leader: {x1, y1, x2, y2} | null}.
  function place(labels, obstacles, covered) {
    const taken = obstacles.slice();
    const offPart = covered ? function (r) { return covered(r) <= kOffPart; } : null;
    const any = function () { return true; };
    return labels.map(function (label) {
      const found = (offPart && firstFree(label, taken, offPart)) || firstFree(label, taken, any);
      if (!found) return null;
      const r = found.r, a = found.a;
      taken.push(r);
      const q = nearestPoint(r, a);
      const far = Math.hypot(q.x - a.x, q.y - a.y) > 6;
      return { x: r.x, y: r.y, w: r.w, h: r.h, anchor: a,
               leader: far ? { x1: a.x, y1: a.y, x2: q.x, y2: q.y } : null };
    });
  }

  window.IsodexLabels = { place: place, overlaps: overlaps };
})();
