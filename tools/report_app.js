// The viewer of an isodex report (isodex.report/1): embedded in the HTML
// file by tools/report_html.cc after three.js and OrbitControls. Reads the
// JSON in #isodex-data; draws each part's tessellated faces coloured by
// patch, the symmetry elements (mirror planes as translucent quads, axes as
// lines labelled with their order, translations as arrows) and fills the
// side tables; clicking a row highlights that symmetry, group or match.
// URL hash options: #render (the 3-D view alone, full window), &legend
// (an overlay listing the symmetries), &select=N (symmetry N highlighted).
(function () {
  'use strict';
  const data = JSON.parse(document.getElementById('isodex-data').textContent);
  const options = new URLSearchParams(location.hash.replace(/^#/, ''));
  const renderMode = options.has('render');
  if (renderMode) document.body.classList.add('render');
  if (options.has('legend')) document.body.classList.add('legend');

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

  // --- three.js scene ---
  const canvas = document.getElementById('canvas');
  const view = document.getElementById('view');
  const renderer = new THREE.WebGLRenderer({ canvas: canvas, antialias: true,
                                             preserveDrawingBuffer: true });
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0xffffff);
  const camera = new THREE.PerspectiveCamera(30, 1, 1, 1000);
  camera.up.set(0, 0, 1);
  scene.add(new THREE.AmbientLight(0xffffff, 0.45));
  const light = new THREE.DirectionalLight(0xffffff, 0.55);
  scene.add(light);
  scene.add(light.target);

  // Parts side by side along x (one part unless --similar).
  let largest = 0;
  data.parts.forEach(function (p) { largest = Math.max(largest, p.model.diagonal); });
  const gap = 0.25 * largest;
  let cursor = 0;
  const parts = data.parts.map(function (p, index) {
    const min = vec(p.model.bbox[0]), max = vec(p.model.bbox[1]);
    const width = max.x - min.x;
    const mid = min.clone().add(max).multiplyScalar(0.5);
    // One part stays where it is; several are centred on y = z = 0 and
    // placed left to right.
    const shift = data.parts.length === 1 ? new THREE.Vector3()
        : new THREE.Vector3(cursor - min.x, -mid.y, -mid.z);
    cursor += width + gap;
    const root = new THREE.Group();
    root.position.copy(shift);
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
    return { data: p, geometry: geometry, colors: colors, elements: elements,
             center: min.clone().add(max).multiplyScalar(0.5).add(shift),
             radius: 0.5 * p.model.diagonal };
  });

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

  function textSprite(text, color, size) {
    const c = document.createElement('canvas');
    const ctx = c.getContext('2d');
    const px = 48;
    ctx.font = 'bold ' + px + 'px sans-serif';
    const w = Math.ceil(ctx.measureText(text).width) + 16;
    c.width = w;
    c.height = px + 16;
    ctx.font = 'bold ' + px + 'px sans-serif';
    ctx.fillStyle = 'rgba(255,255,255,0.85)';
    ctx.fillRect(0, 0, c.width, c.height);
    ctx.fillStyle = color;
    ctx.textBaseline = 'middle';
    ctx.fillText(text, 8, c.height / 2);
    const texture = new THREE.CanvasTexture(c);
    texture.minFilter = THREE.LinearFilter;
    const sprite = new THREE.Sprite(new THREE.SpriteMaterial({ map: texture, depthTest: false }));
    sprite.scale.set(size * c.width / c.height, size, 1);
    sprite.renderOrder = 10;
    return sprite;
  }

  function addElement(part, e, color) {
    const size = 0.05 * part.radius * 2;
    if (e.kind === 'plane') {
      const g = new THREE.BufferGeometry();
      const c = e.corners;
      g.setAttribute('position', new THREE.BufferAttribute(new Float32Array(
          [].concat(c[0], c[1], c[2], c[0], c[2], c[3])), 3));
      const quad = new THREE.Mesh(g, new THREE.MeshBasicMaterial({
        color: color, transparent: true, opacity: 0.18, side: THREE.DoubleSide,
        depthWrite: false }));
      quad.renderOrder = 1;
      part.elements.add(quad);
      const outline = new THREE.BufferGeometry().setFromPoints(c.map(vec));
      part.elements.add(new THREE.LineLoop(outline, new THREE.LineBasicMaterial({ color: color })));
    } else if (e.kind === 'axis') {
      const g = new THREE.BufferGeometry().setFromPoints([vec(e.from), vec(e.to)]);
      part.elements.add(new THREE.Line(g, new THREE.LineBasicMaterial({ color: color })));
      if (e.label) {
        const s = textSprite(e.label, color, size);
        s.position.copy(vec(e.to));
        part.elements.add(s);
      }
    } else if (e.kind === 'arrow') {
      const from = vec(e.from), to = vec(e.to);
      const d = to.clone().sub(from);
      const length = d.length();
      if (length > 1e-9) {
        part.elements.add(new THREE.ArrowHelper(d.normalize(), from, length, color,
                                                Math.min(0.25 * length, 2 * size),
                                                Math.min(0.12 * length, size)));
      }
    }
  }

  function clearElements(part) {
    while (part.elements.children.length) {
      const c = part.elements.children.pop();
      c.traverse(function (o) {
        if (o.geometry) o.geometry.dispose();
        if (o.material) {
          if (o.material.map) o.material.map.dispose();
          o.material.dispose();
        }
      });
    }
  }

  const kDim = '#e4e4e4';
  const kGroupColor = '#303030';
  const kFaceGroupColor = '#3b7dd8';

  // What each part shows: the overview, or one selection.
  function showOverview() {
    parts.forEach(function (part) {
      const s = part.data.scene;
      paintFaces(part, function (f) { return s.face_colors[f]; });
      clearElements(part);
      s.groups.forEach(function (g) {
        g.elements.forEach(function (e) { addElement(part, e, kGroupColor); });
      });
      s.overview_symmetries.forEach(function (id) {
        const v = s.symmetries[id];
        v.elements.forEach(function (e) { addElement(part, e, v.colors.a); });
      });
      addCaption(part);
    });
  }

  // Faces of the symmetries `ids` of part 0 in their pair colours, the
  // faces `groupFaces` (a continuous group's own faces) in the group colour,
  // the rest dimmed; the elements of those symmetries (and `extra` elements).
  function showSymmetries(ids, extra, groupFaces) {
    const part = parts[0];
    const s = part.data.scene;
    const color = {};
    ids.forEach(function (id) {
      const v = s.symmetries[id];
      v.faces_a.forEach(function (f) { if (!(f in color)) color[f] = v.colors.a; });
      v.faces_b.forEach(function (f) { if (!(f in color)) color[f] = v.colors.b; });
      v.faces_both.forEach(function (f) { if (!(f in color)) color[f] = v.colors.both; });
    });
    (groupFaces || []).forEach(function (f) { if (!(f in color)) color[f] = kFaceGroupColor; });
    paintFaces(part, function (f) { return f in color ? color[f] : kDim; });
    clearElements(part);
    ids.forEach(function (id) {
      const v = s.symmetries[id];
      v.elements.forEach(function (e) { addElement(part, e, v.colors.a); });
    });
    (extra || []).forEach(function (e) { addElement(part, e, kGroupColor); });
  }

  // --- camera ---
  const controls = new THREE.OrbitControls(camera, canvas);
  const center = new THREE.Vector3(), box = new THREE.Box3();
  parts.forEach(function (p) {
    box.expandByPoint(p.center.clone().addScalar(-p.radius));
    box.expandByPoint(p.center.clone().addScalar(p.radius));
  });
  box.getCenter(center);
  const radius = 0.5 * box.getSize(new THREE.Vector3()).length() / Math.sqrt(3) * 1.05 + 1e-6;
  function fitCamera() {
    const aspect = Math.max(canvas.clientWidth, 1) / Math.max(canvas.clientHeight, 1);
    camera.aspect = aspect;
    const half = THREE.MathUtils ? THREE.MathUtils.degToRad(camera.fov / 2)
                                 : THREE.Math.degToRad(camera.fov / 2);
    const fit = Math.min(Math.tan(half), Math.tan(half) * aspect);
    const distance = radius / Math.sin(Math.atan(fit)) * 0.92;
    const dir = parts.length > 1 ? new THREE.Vector3(0.2, -1, 0.5).normalize()
                                 : new THREE.Vector3(0.55, -0.75, 0.42).normalize();
    camera.position.copy(center).addScaledVector(dir, distance);
    camera.near = distance / 100;
    camera.far = distance * 10;
    camera.updateProjectionMatrix();
    controls.target.copy(center);
    controls.update();
  }

  function draw() {
    light.position.copy(camera.position);
    light.target.position.copy(controls.target);
    renderer.render(scene, camera);
  }
  function resize() {
    const w = view.clientWidth, h = view.clientHeight;
    renderer.setSize(w, h, false);
    canvas.style.width = w + 'px';
    canvas.style.height = h + 'px';
    camera.aspect = w / Math.max(h, 1);
    camera.updateProjectionMatrix();
    draw();
  }
  controls.addEventListener('change', draw);
  window.addEventListener('resize', resize);

  // --- side tables ---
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

  function fillTables() {
    const p = data.parts[0];
    const d = p.detection, s = p.scene;
    document.getElementById('model-name').textContent = p.name;
    document.getElementById('model-info').textContent =
        p.model.format + ', ' + p.model.faces + ' faces, ' + p.mesh.triangles + ' triangles, ' +
        'diagonal ' + fmt(p.model.diagonal) + ' mm, ' + d.symmetries.length + ' symmetries, ' +
        d.groups.length + ' groups';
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
      row.appendChild(el('td', { class: 'num' }, (100 * x.coverage).toFixed(1) + '%'));
      row.appendChild(el('td', { class: 'num' }, fmt(x.rms_deviation, 3)));
      row.addEventListener('click', function () {
        select(row, function () { showSymmetries([x.id]); });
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
      // Members (symmetry ids) and, for a continuous group of faces, its faces.
      const faces = g.faces || [];
      const what = [];
      if (g.members.length) what.push('#' + g.members.join(', #'));
      if (faces.length) what.push('faces ' + faces.join(', '));
      row.appendChild(el('td', { class: 'faces' }, what.join('; ')));
      let coverage = g.coverage || 0;
      g.members.forEach(function (m) { coverage = Math.max(coverage, d.symmetries[m].coverage); });
      row.appendChild(el('td', { class: 'num' }, (100 * coverage).toFixed(1) + '%'));
      row.addEventListener('click', function () {
        select(row, function () { showSymmetries(g.members, v.elements, faces); });
      });
      grp.appendChild(row);
    });
    if (data.similar) fillMatches();
  }

  // --similar: the query (part 0) and its matches; faces matched to the
  // query share its colours (set by isodex in each part's face_colors).
  function fillMatches() {
    document.getElementById('similar-section').hidden = false;
    const table = document.getElementById('matches');
    data.similar.matches.forEach(function (m, i) {
      const row = el('tr', { 'data-match': i });
      row.appendChild(el('td', null, String(i + 1)));
      row.appendChild(el('td', null, m.part_id));
      row.appendChild(el('td', { class: 'num' }, fmt(m.score, 3)));
      row.appendChild(el('td', null, m.mirrored ? 'mirror' : ''));
      row.appendChild(el('td', { class: 'faces' },
                         m.error ? m.error : String(m.matched_faces) + ' faces, ' + m['class']));
      row.addEventListener('click', function () {
        select(row, function () { showMatch(m); });
      });
      table.appendChild(row);
      if (i === 0) firstMatchRow = row;
    });
  }
  let firstMatchRow = null;

  // The query coloured by its patches matched in `m`, the match in the same
  // colours, the other parts dimmed.
  function showMatch(m) {
    parts.forEach(function (part, k) {
      const s = part.data.scene;
      if (k === 0 && m.query_face_colors) {
        paintFaces(part, function (f) { return m.query_face_colors[f]; });
      } else if (k === m.part) {
        paintFaces(part, function (f) { return s.face_colors[f]; });
      } else {
        paintFaces(part, function () { return kDim; });
      }
      clearElements(part);
      addCaption(part);
    });
  }

  function addCaption(part) {
    if (!part.data.caption) return;
    const s = textSprite(part.data.caption, '#202020', 0.09 * largest);
    s.position.set(part.center.x - part.elements.parent.position.x, part.center.y,
                   part.center.z + 1.1 * part.radius);
    part.elements.add(s);
  }

  // Legend overlay (render mode): the symmetries shown, with colours.
  function fillLegend() {
    const legend = document.getElementById('legend');
    const p = data.parts[0];
    legend.appendChild(el('div', { class: 'title' }, p.name));
    if (data.similar) {
      data.similar.matches.forEach(function (m) {
        legend.appendChild(el('div', null, '#' + m.rank + ' ' + m.part_id + '  score ' +
                              fmt(m.score, 3) + (m.mirrored ? '  (mirror image)' : '') +
                              (m.error ? '  (' + m.error + ')' : '')));
      });
      return;
    }
    const list = p.scene.overview_symmetries.slice(0, 8);
    if (!p.detection.symmetries.length) legend.appendChild(el('div', null, 'no symmetry found'));
    p.scene.groups.forEach(function (g) { legend.appendChild(el('div', null, 'group ' + g.label)); });
    list.forEach(function (id) {
      const row = el('div');
      row.appendChild(swatch(p.scene.symmetries[id].colors.a));
      row.appendChild(swatch(p.scene.symmetries[id].colors.b));
      row.appendChild(document.createTextNode(' #' + id + ' ' + p.scene.symmetries[id].label));
      legend.appendChild(row);
    });
  }

  fillTables();
  fillLegend();
  showOverview();
  if (firstMatchRow && !options.has('select')) select(firstMatchRow, function () {
    showMatch(data.similar.matches[0]);
  });
  if (options.has('select')) {
    const id = parseInt(options.get('select'), 10);
    const row = document.querySelector('tr[data-symmetry="' + id + '"]');
    if (row) select(row, function () { showSymmetries([id]); });
  }
  resize();
  fitCamera();
  draw();
  document.body.setAttribute('data-triangles', String(parts.reduce(function (n, p) {
    return n + p.data.mesh.triangles; }, 0)));
  document.body.setAttribute('data-state', 'rendered');
})();
