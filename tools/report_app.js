// The viewer of an isodex report (isodex.report/1): embedded in the HTML
// file by tools/report_html.cc after three.js, OrbitControls and
// tools/report_labels.js. Reads the JSON in #isodex-data and draws each
// part in its own cell of the 3-D view (one camera orientation for all,
// each part framed in its cell). The overview leads with the whole part's
// point group and its generators, then the items (groups, ungrouped
// symmetries) isodex ranked as shown; the other items are listed collapsed
// by type in the side table and drawn on demand. Labels are HTML boxes
// placed apart (leader lines, or dropped when there is no room).
// URL hash options: #render (the 3-D view alone, full window), &legend
// (an overlay naming the part, its point group and what is drawn),
// &select=N (symmetry N highlighted), &show=all (every item drawn).
//
// What the browser test reads, once drawn: <body data-state="rendered"
// data-drawn="keys of the items drawn" data-planes="plane polygons drawn"
// data-cells="x y w h;..." (each part's frame in the view, CSS px)
// data-view="width height">,
// each visible .label with data-rect="x y w h" (its screen rectangle) and
// each dropped one with data-dropped, and #legend's data-rect.
(function () {
  'use strict';
  const data = JSON.parse(document.getElementById('isodex-data').textContent);
  const options = new URLSearchParams(location.hash.replace(/^#/, ''));
  const renderMode = options.has('render');
  if (renderMode) document.body.classList.add('render');
  if (options.has('legend')) document.body.classList.add('legend');
  const similar = !!data.similar;

  function decode(b64) {
    const bin = atob(b64);
    const out = new Uint8Array(bin.length);
    for (let i = 0; i < bin.length; ++i) out[i] = bin.charCodeAt(i);
    return out.buffer;
  }
  function vec(a) { return new THREE.Vector3(a[0], a[1], a[2]); }
  function fmt(x, digits) {
    if (Math.abs(x) < 1e-9) return '0';
    return Number(x).toPrecision(digits || 4).replace(/\.?0+(e|$)/, '$1');
  }
  function pct(x) { return (100 * x).toFixed(1) + '%'; }
  function fmtVec(a) { return '(' + a.map(function (x) { return fmt(x); }).join(', ') + ')'; }
  function el(tag, attrs, text) {
    const e = document.createElement(tag);
    if (attrs) for (const k in attrs) e.setAttribute(k, attrs[k]);
    if (text !== undefined) e.textContent = text;
    return e;
  }
  function swatch(color) {
    const s = el('span', { class: 'swatch' });
    s.style.background = color;
    return s;
  }

  // --- three.js: one scene, one part per cell ---
  const canvas = document.getElementById('canvas');
  const view = document.getElementById('view');
  const labelLayer = document.getElementById('labels');
  const leaderLayer = document.getElementById('leaders');
  const legend = document.getElementById('legend');
  const renderer = new THREE.WebGLRenderer({ canvas: canvas, antialias: true,
                                             preserveDrawingBuffer: true });
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  renderer.setClearColor(0xffffff, 1);
  renderer.autoClear = false;
  const scene = new THREE.Scene();
  const camera = new THREE.PerspectiveCamera(30, 1, 1, 1000);  // the controls' camera
  camera.up.set(0, 0, 1);
  const cellCamera = new THREE.PerspectiveCamera(30, 1, 1, 1000);
  cellCamera.up.set(0, 0, 1);
  scene.add(new THREE.AmbientLight(0xffffff, 0.45));
  const light = new THREE.DirectionalLight(0xffffff, 0.55);
  scene.add(light);
  scene.add(light.target);

  const parts = data.parts.map(function (p) {
    const root = new THREE.Group();
    if (p.pose) {
      root.matrixAutoUpdate = false;
      root.matrix.fromArray(p.pose);
    }
    scene.add(root);
    const m = p.mesh;
    const positions = new Float32Array(decode(m.positions));
    const normalsI8 = new Int8Array(decode(m.normals));
    const normals = new Float32Array(normalsI8.length);
    for (let i = 0; i < normalsI8.length; ++i) normals[i] = normalsI8[i] / 127;
    const indices = new Uint32Array(decode(m.indices));
    const colors = new Float32Array(positions.length);
    const geometry = new THREE.BufferGeometry();
    geometry.setAttribute('position', new THREE.BufferAttribute(positions, 3));
    geometry.setAttribute('normal', new THREE.BufferAttribute(normals, 3));
    geometry.setAttribute('color', new THREE.BufferAttribute(colors, 3));
    geometry.setIndex(new THREE.BufferAttribute(indices, 1));
    const material = new THREE.MeshLambertMaterial({ vertexColors: THREE.VertexColors,
                                                      side: THREE.DoubleSide });
    root.add(new THREE.Mesh(geometry, material));
    const elements = new THREE.Group();
    root.add(elements);
    return { data: p, root: root, geometry: geometry, colors: colors, elements: elements,
             center: vec(p.view.center), radius: Math.max(p.view.radius, 1e-6),
             labels: [], cell: null, caption: null };
  });
  scene.updateMatrixWorld(true);

  function paintFaces(part, colorOfFace) {
    const faces = part.data.mesh.faces;
    const c = new THREE.Color();
    for (let f = 0; f < faces.length; ++f) {
      c.set(colorOfFace(f));
      const first = faces[f][0], count = faces[f][1];
      for (let v = first; v < first + count; ++v) {
        part.colors[3 * v] = c.r;
        part.colors[3 * v + 1] = c.g;
        part.colors[3 * v + 2] = c.b;
      }
    }
    part.geometry.attributes.color.needsUpdate = true;
  }

  // --- symmetry elements ---
  let planesDrawn = 0;
  // Draws element `e` of `part` in `color`; returns the points a label of
  // it may sit beside (model frame), best first.
  function addElement(part, e, color) {
    const size = 0.1 * part.radius;
    if (e.kind === 'plane') {
      const c = e.corners;
      if (c.length < 3) return [];
      const tri = [];
      for (let i = 1; i + 1 < c.length; ++i) tri.push.apply(tri, [].concat(c[0], c[i], c[i + 1]));
      const g = new THREE.BufferGeometry();
      g.setAttribute('position', new THREE.BufferAttribute(new Float32Array(tri), 3));
      const polygon = new THREE.Mesh(g, new THREE.MeshBasicMaterial({
        color: color, transparent: true, opacity: 0.16, side: THREE.DoubleSide,
        depthWrite: false }));
      polygon.renderOrder = 1;
      part.elements.add(polygon);
      const outline = new THREE.BufferGeometry().setFromPoints(c.map(vec));
      part.elements.add(new THREE.LineLoop(outline, new THREE.LineBasicMaterial({ color: color })));
      ++planesDrawn;
      return c.map(vec);
    }
    const from = vec(e.from), to = vec(e.to);
    const mid = from.clone().add(to).multiplyScalar(0.5);
    if (e.kind === 'axis') {
      const g = new THREE.BufferGeometry().setFromPoints([from, to]);
      part.elements.add(new THREE.Line(g, new THREE.LineBasicMaterial({ color: color })));
      if (from.distanceTo(to) < 1e-9) {  // a point (centre of inversion)
        const dot = new THREE.Mesh(new THREE.SphereBufferGeometry(0.3 * size, 12, 8),
                                   new THREE.MeshBasicMaterial({ color: color }));
        dot.position.copy(from);
        part.elements.add(dot);
      }
      return [to, from, mid];
    }
    const d = to.clone().sub(from);
    const length = d.length();
    if (length > 1e-9) {
      part.elements.add(new THREE.ArrowHelper(d.normalize(), from, length, color,
                                              Math.min(0.25 * length, 2 * size),
                                              Math.min(0.12 * length, size)));
    }
    return [to, mid, from];
  }

  function clearElements(part) {
    while (part.elements.children.length) {
      const c = part.elements.children.pop();
      c.traverse(function (o) {
        if (o.geometry) o.geometry.dispose();
        if (o.material) o.material.dispose();
      });
    }
    part.labels = [];
  }
  function clearAll() {
    parts.forEach(clearElements);
    planesDrawn = 0;
  }

  // A label of `part`: `text` in `color` beside one of `anchors`.
  function addLabel(part, text, color, anchors, strong) {
    part.labels.push({ text: text, color: color, anchors: anchors, strong: !!strong });
  }

  const kDim = '#e4e4e4';

  // --- what is drawn ---
  const drawn = [];  // keys of the items drawn
  function overviewOf(part) { return part.data.scene.overview; }

  function drawLead(part) {
    const lead = overviewOf(part).lead;
    lead.elements.forEach(function (e) {
      const anchors = addElement(part, e, lead.colors.a);
      if (e.label) addLabel(part, e.label, lead.colors.a, anchors, true);
    });
  }
  function drawItem(part, item) {
    let anchors = [];
    item.elements.forEach(function (e) {
      anchors = anchors.concat(addElement(part, e, item.colors.a));
    });
    if (anchors.length) {
      addLabel(part, (item.rank ? item.rank + ' ' : '') + item.label, item.colors.a, anchors);
    }
    drawn.push(item.key);
  }

  // The faces an item colours, as {face: colour}: a symmetry's two sides,
  // a group's faces in its colour.
  function itemFaceColors(part, item, out) {
    const s = part.data.scene;
    function put(f, c) { if (!(f in out)) out[f] = c; }
    if (item.kind === 'symmetry') {
      const v = s.symmetries[item.index];
      v.faces_a.forEach(function (f) { put(f, v.colors.a); });
      v.faces_b.forEach(function (f) { put(f, v.colors.b); });
      v.faces_both.forEach(function (f) { put(f, v.colors.both); });
    } else {
      item.faces.forEach(function (f) { put(f, item.colors.a); });
    }
    return out;
  }
  function leadFaceColors(part, out) {
    const s = part.data.scene;
    const g = overviewOf(part).lead.generators;
    if (g.length) itemFaceColors(part, { kind: 'symmetry', index: g[0] }, out);
    return out;
  }

  // Item types drawn on demand (the side table's check boxes), or all.
  const extraTypes = {};
  let showAll = options.get('show') === 'all';
  function extraItems(part) {
    return overviewOf(part).items.filter(function (it) {
      return it.state !== 'shown' && it.state !== 'in_lead' && (showAll || extraTypes[it.type]);
    });
  }

  function showOverview() {
    clearAll();
    drawn.length = 0;
    parts.forEach(function (part) {
      const s = part.data.scene;
      const extra = similar ? [] : extraItems(part);
      const faceColor = {};
      extra.forEach(function (it) { itemFaceColors(part, it, faceColor); });
      paintFaces(part, function (f) {
        return s.face_colors[f] !== s.neutral_color || !(f in faceColor) ? s.face_colors[f]
                                                                         : faceColor[f];
      });
      if (similar) return;  // matched faces only: no elements
      drawLead(part);
      overviewOf(part).shown.forEach(function (k) { drawItem(part, overviewOf(part).items[k]); });
      extra.forEach(function (it) { drawItem(part, it); });
    });
  }

  // Part 0 with `items` (and the lead when `lead`) highlighted: their faces
  // in their colours, every other face pale, only their elements drawn.
  function showItems(items, lead) {
    clearAll();
    drawn.length = 0;
    const part = parts[0];
    const color = {};
    if (lead) leadFaceColors(part, color);
    items.forEach(function (it) { itemFaceColors(part, it, color); });
    paintFaces(part, function (f) { return f in color ? color[f] : kDim; });
    if (lead) drawLead(part);
    items.forEach(function (it) { drawItem(part, it); });
  }
  // Symmetry `id` alone (the full table's rows, #select=N).
  function symmetryItem(part, id) {
    const v = part.data.scene.symmetries[id];
    const x = part.data.detection.symmetries[id];
    return { key: 's' + id, kind: 'symmetry', index: id, rank: 0, label: '#' + id,
             colors: v.colors, elements: v.elements, title: v.label, coverage: x.coverage };
  }
  function groupItem(part, index) {
    const found = overviewOf(part).items.filter(function (it) {
      return it.kind === 'group' && it.index === index;
    });
    return found[0];
  }

  // --similar: the query coloured by match `m`, the match in the same
  // colours, the other matches pale.
  function showMatch(m) {
    clearAll();
    drawn.length = 0;
    parts.forEach(function (part, k) {
      const s = part.data.scene;
      if (k === 0 && m.query_face_colors) {
        paintFaces(part, function (f) { return m.query_face_colors[f]; });
      } else if (k === m.part) {
        paintFaces(part, function (f) { return s.face_colors[f]; });
      } else {
        paintFaces(part, function () { return kDim; });
      }
    });
  }

  // --- cells and camera ---
  const controls = new THREE.OrbitControls(camera, canvas);
  let largest = 0;
  parts.forEach(function (p) { largest = Math.max(largest, p.radius); });
  const kCaption = similar ? 24 : 0;  // caption strip at the top of each cell, px

  function viewRect(node) {
    const v = view.getBoundingClientRect(), r = node.getBoundingClientRect();
    return { x: r.left - v.left, y: r.top - v.top, w: r.width, h: r.height };
  }
  function legendVisible() { return getComputedStyle(legend).display !== 'none'; }

  // The cells: the view less the legend's column or band (whichever
  // leaves the larger cells), split into the grid that keeps the cells
  // as large as possible.
  function gridIn(area) {
    const n = parts.length;
    let best = null;
    for (let cols = 1; cols <= n; ++cols) {
      const rows = Math.ceil(n / cols);
      const w = area.w / cols, h = area.h / rows - kCaption;
      const score = Math.min(w, h);
      if (!best || score > best.score) best = { cols: cols, w: w, h: h + kCaption, score: score };
    }
    best.area = area;
    return best;
  }
  function layoutCells() {
    const W = view.clientWidth, H = view.clientHeight;
    let grid = gridIn({ x: 0, y: 0, w: W, h: H });
    if (legendVisible()) {
      const r = viewRect(legend);
      const column = gridIn({ x: r.x + r.w + 8, y: 0, w: Math.max(W - r.x - r.w - 8, 1), h: H });
      const band = gridIn({ x: 0, y: r.y + r.h + 8, w: W, h: Math.max(H - r.y - r.h - 8, 1) });
      grid = column.score >= band.score ? column : band;
    }
    parts.forEach(function (part, i) {
      const c = i % grid.cols, r = Math.floor(i / grid.cols);
      part.cell = { x: grid.area.x + c * grid.w, y: grid.area.y + r * grid.h, w: grid.w, h: grid.h };
      part.frame = { x: part.cell.x, y: part.cell.y + kCaption, w: part.cell.w,
                     h: Math.max(part.cell.h - kCaption, 1) };
    });
  }

  // The corners of each part's box as shown (view.box, in the frame the
  // part is drawn in), relative to its centre.
  function boxCorners(part) {
    const b = part.data.view.box, out = [];
    for (let i = 0; i < 8; ++i) {
      const p = new THREE.Vector3(i & 1 ? b[1][0] : b[0][0], i & 2 ? b[1][1] : b[0][1],
                                  i & 4 ? b[1][2] : b[0][2]);
      out.push(p.sub(part.center));
    }
    return out;
  }

  // The distance along `dir` at which every part's box fits its cell with
  // a margin for the axes drawn beyond it.
  function fitDistance(dir, aspect) {
    const half = THREE.MathUtils ? THREE.MathUtils.degToRad(camera.fov / 2)
                                 : THREE.Math.degToRad(camera.fov / 2);
    const tanV = Math.tan(half), tanH = tanV * aspect;
    const back = dir.clone().normalize();
    const right = new THREE.Vector3().crossVectors(camera.up, back).normalize();
    const up = new THREE.Vector3().crossVectors(back, right);
    let distance = 0;
    parts.forEach(function (part) {
      boxCorners(part).forEach(function (p) {
        const depth = p.dot(back);  // towards the camera
        distance = Math.max(distance, depth + Math.abs(p.dot(right)) / tanH,
                            depth + Math.abs(p.dot(up)) / tanV);
      });
    });
    return 1.18 * Math.max(distance, largest);
  }

  function fitCamera() {
    layoutCells();
    const f = parts[0].frame;
    const aspect = Math.max(f.w, 1) / Math.max(f.h, 1);
    const dir = new THREE.Vector3(0.55, -0.75, 0.42).normalize();
    const distance = fitDistance(dir, aspect);
    controls.target.set(0, 0, 0);
    camera.position.copy(dir).multiplyScalar(distance);
    camera.near = distance / 100;
    camera.far = distance * 10;
    camera.updateProjectionMatrix();
    controls.update();
  }

  // The camera of `part`'s cell: the controls' camera moved to the part.
  function placeCellCamera(part) {
    const target = part.center.clone().add(controls.target);
    cellCamera.fov = camera.fov;
    cellCamera.aspect = part.frame.w / part.frame.h;
    cellCamera.near = camera.near;
    cellCamera.far = camera.far;
    cellCamera.position.copy(target).add(camera.position.clone().sub(controls.target));
    cellCamera.lookAt(target);
    cellCamera.updateProjectionMatrix();
    cellCamera.updateMatrixWorld();
    light.position.copy(cellCamera.position);
    light.target.position.copy(target);
    light.target.updateMatrixWorld();
  }

  function draw() {
    const H = view.clientHeight;
    renderer.setScissorTest(false);
    renderer.clear();
    renderer.setScissorTest(true);
    parts.forEach(function (part) {
      const f = part.frame;
      parts.forEach(function (q) { q.root.visible = q === part; });
      placeCellCamera(part);
      renderer.setViewport(f.x, H - f.y - f.h, f.w, f.h);
      renderer.setScissor(f.x, H - f.y - f.h, f.w, f.h);
      renderer.render(scene, cellCamera);
      part.projection = cellCamera.projectionMatrix.clone().multiply(cellCamera.matrixWorldInverse);
    });
    parts.forEach(function (q) { q.root.visible = true; });
    layoutLabels();
  }

  // --- labels ---
  function toScreen(part, p) {
    const q = p.clone().applyMatrix4(part.root.matrixWorld).applyMatrix4(part.projection);
    if (q.z < -1 || q.z > 1) return null;  // behind the camera or past its range
    return { x: part.frame.x + (q.x + 1) / 2 * part.frame.w,
             y: part.frame.y + (1 - q.y) / 2 * part.frame.h };
  }
  function setRect(node) {
    const r = node.getBoundingClientRect();
    node.setAttribute('data-rect', [r.left, r.top, r.width, r.height].map(function (v) {
      return v.toFixed(1); }).join(' '));
  }

  function layoutCaptions() {
    const obstacles = [];
    parts.forEach(function (part) {
      if (!part.data.caption) return;
      if (!part.caption) {
        part.caption = el('div', { class: 'label caption' }, part.data.caption);
        if (part.data.mirrored) part.caption.classList.add('mirrored');
        labelLayer.appendChild(part.caption);
      }
      const c = part.caption;
      c.style.left = part.cell.x + 'px';
      c.style.top = part.cell.y + 'px';
      c.style.width = Math.max(part.cell.w - 8, 1) + 'px';
      obstacles.push(viewRect(c));
    });
    return obstacles;
  }

  // Where the part is drawn: a summed-area table of the dark pixels
  // (luminance < 200: faces and lines, not the pale planes) on a grid of
  // kGrid CSS pixels; returns covered(box), the fraction of a box on them.
  const kGrid = 4;
  function partCoverage() {
    const gl = renderer.getContext();
    const W = gl.drawingBufferWidth, H = gl.drawingBufferHeight;
    const ratio = W / Math.max(view.clientWidth, 1);
    const pixels = new Uint8Array(W * H * 4);
    gl.readPixels(0, 0, W, H, gl.RGBA, gl.UNSIGNED_BYTE, pixels);
    const gw = Math.ceil(view.clientWidth / kGrid), gh = Math.ceil(view.clientHeight / kGrid);
    const sat = new Float32Array((gw + 1) * (gh + 1));
    for (let gy = 0; gy < gh; ++gy) {
      let row = 0;
      for (let gx = 0; gx < gw; ++gx) {
        const px = Math.min(W - 1, Math.floor((gx + 0.5) * kGrid * ratio));
        const py = Math.min(H - 1, Math.floor((gy + 0.5) * kGrid * ratio));
        const i = 4 * ((H - 1 - py) * W + px);
        const lum = 0.3 * pixels[i] + 0.59 * pixels[i + 1] + 0.11 * pixels[i + 2];
        row += lum < 200 ? 1 : 0;
        sat[(gy + 1) * (gw + 1) + gx + 1] = sat[gy * (gw + 1) + gx + 1] + row;
      }
    }
    return function (r) {
      const x0 = Math.max(0, Math.floor(r.x / kGrid)), y0 = Math.max(0, Math.floor(r.y / kGrid));
      const x1 = Math.min(gw, Math.ceil((r.x + r.w) / kGrid));
      const y1 = Math.min(gh, Math.ceil((r.y + r.h) / kGrid));
      if (x1 <= x0 || y1 <= y0) return 0;
      const n = sat[y1 * (gw + 1) + x1] - sat[y0 * (gw + 1) + x1] - sat[y1 * (gw + 1) + x0] +
                sat[y0 * (gw + 1) + x0];
      return n / ((x1 - x0) * (y1 - y0));
    };
  }

  function layoutLabels() {
    Array.prototype.slice.call(labelLayer.querySelectorAll('.label:not(.caption)'))
        .forEach(function (n) { n.remove(); });
    while (leaderLayer.firstChild) leaderLayer.removeChild(leaderLayer.firstChild);
    const obstacles = layoutCaptions();
    if (legendVisible()) obstacles.push(viewRect(legend));
    const entries = [];
    parts.forEach(function (part) {
      part.labels.forEach(function (l) {
        const node = el('div', { class: 'label' + (l.strong ? ' strong' : '') }, l.text);
        node.style.color = l.color;
        node.style.borderColor = l.color;
        labelLayer.appendChild(node);
        const anchors = l.anchors.map(function (a) { return toScreen(part, a); })
                                 .filter(function (a) { return a; });
        entries.push({ node: node, color: l.color, w: node.offsetWidth, h: node.offsetHeight,
                       anchors: anchors, bounds: part.frame });
      });
    });
    const placed = IsodexLabels.place(entries, obstacles, entries.length ? partCoverage() : null);
    entries.forEach(function (entry, i) {
      const p = placed[i];
      if (!p) {
        entry.node.style.display = 'none';
        entry.node.setAttribute('data-dropped', 'true');
        return;
      }
      entry.node.style.left = p.x + 'px';
      entry.node.style.top = p.y + 'px';
      if (p.leader) {
        const line = document.createElementNS('http://www.w3.org/2000/svg', 'line');
        line.setAttribute('x1', p.leader.x1);
        line.setAttribute('y1', p.leader.y1);
        line.setAttribute('x2', p.leader.x2);
        line.setAttribute('y2', p.leader.y2);
        line.setAttribute('stroke', entry.color);
        leaderLayer.appendChild(line);
      }
    });
    labelLayer.querySelectorAll('.label').forEach(function (n) {
      if (n.style.display !== 'none') setRect(n);
    });
    if (legendVisible()) setRect(legend);
    document.body.setAttribute('data-drawn', drawn.join(' '));
    document.body.setAttribute('data-planes', String(planesDrawn));
    document.body.setAttribute('data-view', view.clientWidth + ' ' + view.clientHeight);
    document.body.setAttribute('data-cells', parts.map(function (part) {
      const f = part.frame;
      return [f.x, f.y, f.w, f.h].map(function (v) { return v.toFixed(1); }).join(' ');
    }).join(';'));
  }

  function resize() {
    const w = view.clientWidth, h = view.clientHeight;
    renderer.setSize(w, h, false);
    canvas.style.width = w + 'px';
    canvas.style.height = h + 'px';
    leaderLayer.setAttribute('width', w);
    leaderLayer.setAttribute('height', h);
    if (userMoved) layoutCells();
    else fitCamera();
    draw();
  }
  // Until the user moves the camera, a new window size frames the parts again.
  let userMoved = false;
  controls.addEventListener('start', function () { userMoved = true; });
  controls.addEventListener('change', draw);
  window.addEventListener('resize', resize);

  // --- side table ---
  let selectedRow = null;
  function select(row, action) {
    if (selectedRow) selectedRow.classList.remove('selected');
    if (selectedRow === row) {
      selectedRow = null;
      showOverview();
    } else {
      selectedRow = row;
      row.classList.add('selected');
      action();
    }
    draw();
  }

  function symmetryParams(s) {
    const out = [];
    if (s.axis) out.push('axis ' + fmtVec(s.axis.direction) + ' through ' + fmtVec(s.axis.point));
    if (s.angle_deg !== undefined) out.push(fmt(s.angle_deg) + '\u00b0');
    if (s.plane) out.push('plane normal ' + fmtVec(s.plane.normal) + ' through ' + fmtVec(s.plane.point));
    if (s.translation) out.push('by ' + fmtVec(s.translation));
    return out.join(', ');
  }

  // One row of an item (shown or collapsed): rank, colour, what, coverage.
  function itemRow(part, item) {
    const row = el('tr', { 'data-item': item.key });
    row.appendChild(el('td', null, item.rank ? String(item.rank) : ''));
    const c = el('td');
    c.appendChild(swatch(item.colors.a));
    row.appendChild(c);
    row.appendChild(el('td', null, item.title));
    row.appendChild(el('td', { class: 'num' }, pct(item.coverage)));
    row.addEventListener('click', function () {
      select(row, function () { showItems([item], false); });
    });
    return row;
  }

  function fillLead(part) {
    const o = overviewOf(part), lead = o.lead;
    const box = document.getElementById('lead');
    const title = el('div', { class: 'lead-title' });
    title.appendChild(swatch(lead.colors.a));
    title.appendChild(el('b', { class: 'schoenflies' }, lead.schoenflies));
    title.appendChild(document.createTextNode(': ' + lead.words));
    box.appendChild(title);
    const facts = [];
    if (lead.generators.length) {
      facts.push('generators ' + lead.generators.map(function (g) {
        return '#' + g + ' ' + part.data.scene.symmetries[g].label; }).join(', '));
      facts.push('coverage ' + pct(lead.coverage));
    }
    const others = lead.members.filter(function (m) { return lead.generators.indexOf(m) < 0; });
    if (others.length) facts.push('also of the whole part: #' + others.join(', #'));
    if (facts.length) box.appendChild(el('div', { class: 'hint' }, facts.join('; ')));
    if (lead.generators.length || lead.elements.length) {
      box.classList.add('clickable');
      box.addEventListener('click', function () { select(box, function () { showItems([], true); }); });
    }
    document.getElementById('shown-title').textContent =
        'Drawn: ' + o.shown.length + ' of ' + o.items.length + ' groups and symmetries' +
        (o.options.show_all ? '' : ' (by coverage, at least ' + fmt(100 * o.options.min_coverage) + '%' +
                                     ', at most ' + o.options.max_shown + ')');
    const shown = document.getElementById('shown');
    if (!o.shown.length) shown.parentNode.insertBefore(el('p', { class: 'none' }, 'Nothing else covers enough of the part.'), shown);
    o.shown.forEach(function (k) { shown.appendChild(itemRow(part, o.items[k])); });
  }

  // The collapsed items, one <details> per type, each with a "draw" box.
  function fillCollapsed(part) {
    const o = overviewOf(part);
    const box = document.getElementById('collapsed');
    if (!o.collapsed.length) { box.appendChild(el('p', { class: 'none' }, 'Nothing else.')); return; }
    const all = el('label', { class: 'draw-all' });
    const allBox = el('input', { type: 'checkbox', id: 'draw-all' });
    allBox.checked = showAll;
    all.appendChild(allBox);
    all.appendChild(document.createTextNode(' draw all of them'));
    allBox.addEventListener('change', function () {
      showAll = allBox.checked;
      if (!selectedRow) { showOverview(); draw(); }
    });
    box.appendChild(all);
    o.collapsed.forEach(function (k) {
      const details = el('details', { class: 'collapsed', 'data-type': k.type });
      const summary = el('summary');
      const draw_ = el('input', { type: 'checkbox', title: 'draw these in the overview' });
      draw_.addEventListener('click', function (e) { e.stopPropagation(); });
      draw_.addEventListener('change', function () {
        extraTypes[k.type] = draw_.checked;
        if (!selectedRow) { showOverview(); draw(); }
      });
      summary.appendChild(draw_);
      summary.appendChild(document.createTextNode(' ' + k.text + ' '));
      summary.appendChild(el('span', { class: 'hint' }, '(' + k.detail + ')'));
      details.appendChild(summary);
      const table = el('table');
      const body = el('tbody');
      k.items.forEach(function (i) { body.appendChild(itemRow(part, o.items[i])); });
      table.appendChild(body);
      details.appendChild(table);
      box.appendChild(details);
    });
  }

  function fillFullTables(part) {
    const d = part.data.detection, s = part.data.scene;
    document.getElementById('all-symmetries-title').textContent =
        'All symmetries (' + d.symmetries.length + ')';
    document.getElementById('all-groups-title').textContent = 'All groups (' + d.groups.length + ')';
    const sym = document.getElementById('symmetries');
    if (!d.symmetries.length) sym.parentNode.insertBefore(el('p', { class: 'none' }, 'No symmetry found.'), sym);
    d.symmetries.forEach(function (x) {
      const v = s.symmetries[x.id];
      const row = el('tr', { 'data-symmetry': x.id });
      const c = el('td');
      c.appendChild(swatch(v.colors.a));
      c.appendChild(swatch(v.colors.b));
      row.appendChild(el('td', null, '#' + x.id));
      row.appendChild(c);
      row.appendChild(el('td', null, v.label));
      row.appendChild(el('td', { class: 'params' }, symmetryParams(x)));
      row.appendChild(el('td', { class: 'faces' },
                         '[' + x.patch_a.faces.join(',') + '] \u2192 [' + x.patch_b.faces.join(',') + ']'));
      row.appendChild(el('td', { class: 'num' }, pct(x.coverage)));
      row.appendChild(el('td', { class: 'num' }, fmt(x.rms_deviation, 3)));
      row.addEventListener('click', function () {
        select(row, function () { showItems([symmetryItem(part, x.id)], false); });
      });
      sym.appendChild(row);
    });
    const grp = document.getElementById('groups');
    if (!d.groups.length) grp.parentNode.insertBefore(el('p', { class: 'none' }, 'No group.'), grp);
    d.groups.forEach(function (g, i) {
      const v = s.groups[i];
      const row = el('tr', { 'data-group': i });
      row.appendChild(el('td', null, 'G' + i));
      row.appendChild(el('td', null, v.label));
      let params = '';
      if (g.axis) params = 'axis ' + fmtVec(g.axis.direction) + ' through ' + fmtVec(g.axis.point);
      if (g.step) params = 'step ' + fmtVec(g.step);
      if (g.direction) params = 'direction ' + fmtVec(g.direction);
      row.appendChild(el('td', { class: 'params' }, params));
      const faces = g.faces || [];
      const what = [];
      if (g.members.length) what.push('#' + g.members.join(', #'));
      if (faces.length) what.push('faces ' + faces.join(', '));
      row.appendChild(el('td', { class: 'faces' }, what.join('; ')));
      const item = groupItem(part, i);
      row.appendChild(el('td', { class: 'num' }, item ? pct(item.coverage) : ''));
      row.addEventListener('click', function () {
        if (item) select(row, function () { showItems([item], false); });
      });
      grp.appendChild(row);
    });
  }

  function fillTables() {
    const part = parts[0], p = part.data, d = p.detection;
    document.getElementById('model-name').textContent = p.name;
    document.getElementById('model-info').textContent =
        p.model.format + ', ' + p.model.faces + ' faces, ' + p.mesh.triangles + ' triangles, ' +
        'diagonal ' + fmt(p.model.diagonal) + ' mm, ' + d.symmetries.length + ' symmetries, ' +
        d.groups.length + ' groups';
    fillLead(part);
    fillCollapsed(part);
    fillFullTables(part);
    if (similar) fillMatches();
  }

  // --similar: the query (part 0) and its matches; each matched face has
  // the colour of its face on the query (set by isodex in face_colors).
  function fillMatches() {
    document.getElementById('similar-section').hidden = false;
    const table = document.getElementById('matches');
    data.similar.matches.forEach(function (m, i) {
      const row = el('tr', { 'data-match': i });
      row.appendChild(el('td', null, String(i + 1)));
      row.appendChild(el('td', null, m.part_id));
      row.appendChild(el('td', { class: 'num' }, fmt(m.score, 3)));
      row.appendChild(el('td', null, m.mirrored ? 'mirror image' : ''));
      row.appendChild(el('td', { class: 'faces' },
                         m.error ? m.error : String(m.matched_faces) + ' faces, ' + m['class']));
      row.addEventListener('click', function () {
        select(row, function () { showMatch(m); });
      });
      table.appendChild(row);
    });
  }

  // Legend overlay: the part, its point group, what is drawn.
  function fillLegend() {
    const part = parts[0], p = part.data;
    legend.appendChild(el('div', { class: 'title' }, p.name.replace(/^.*\//, '')));
    if (similar) {
      legend.appendChild(el('div', null, 'matched faces in the colours of the query\u2019s faces'));
      legend.appendChild(el('div', null, 'matches turned to the query\u2019s pose'));
      return;
    }
    const o = overviewOf(part), lead = o.lead;
    const row = el('div', { class: 'lead' });
    row.appendChild(swatch(lead.colors.a));
    row.appendChild(el('b', null, lead.schoenflies));
    row.appendChild(document.createTextNode(': ' + lead.words));
    legend.appendChild(row);
    const list = o.shown.map(function (k) { return o.items[k]; }).concat(extraItems(part));
    list.forEach(function (it) {
      const r = el('div');
      r.appendChild(swatch(it.colors.a));
      r.appendChild(document.createTextNode((it.rank ? it.rank + ' ' : '') + it.title + '  ' +
                                            pct(it.coverage)));
      legend.appendChild(r);
    });
    const hidden = o.items.length - list.length -
        o.items.filter(function (it) { return it.state === 'in_lead'; }).length;
    if (hidden > 0) legend.appendChild(el('div', { class: 'hint' },
                                          '+ ' + hidden + ' more in the report\u2019s side table'));
  }

  fillTables();
  fillLegend();
  showOverview();
  resize();
  if (options.has('select')) {
    const id = parseInt(options.get('select'), 10);
    const row = document.querySelector('tr[data-symmetry="' + id + '"]');
    if (row) select(row, function () { showItems([symmetryItem(parts[0], id)], false); });
  }
  draw();
  document.body.setAttribute('data-triangles', String(parts.reduce(function (n, p) {
    return n + p.data.mesh.triangles; }, 0)));
  document.body.setAttribute('data-state', 'rendered');
})();
