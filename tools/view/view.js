// The replay page of `interplay view`: draws the page data (docs/view.md) as SVG. Plain script,
// no library, no network: the page works from file:// offline.
(function () {
  'use strict';

  const clock = [['start', performance.now()]];
  const D = JSON.parse(document.getElementById('view-data').textContent);
  clock.push(['parse', performance.now()]);
  if (D.format !== 'interplay-view' || D.version !== 1) throw new Error('interplay view: unknown page data ' + D.format + ' ' + D.version);

  const $ = (id) => document.getElementById(id);
  const esc = (s) => String(s).replace(/[&<>"]/g, (c) => ({ '&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;' })[c]);
  const fmt = (x, d) => (x === null || x === undefined || !isFinite(x) ? '–' : Number(x).toFixed(d));

  // ---- decoding: whole cm relative to the origin, each path as differences; drawn with y down ----
  function decodePath(a) {
    const out = new Float64Array(a.length);
    let x = 0, y = 0;
    for (let i = 0; i + 1 < a.length; i += 2) {
      x += a[i];
      y += a[i + 1];
      out[i] = x / 100;
      out[i + 1] = -y / 100;
    }
    return out;
  }
  function cumsum(a) {
    const out = new Array(a.length);
    let s = 0;
    for (let i = 0; i < a.length; ++i) out[i] = s += a[i];
    return out;
  }
  const pts = (xy, from, to) => {
    let s = '';
    for (let i = 2 * (from || 0); i < 2 * (to === undefined ? xy.length / 2 : to); i += 2) s += xy[i].toFixed(2) + ',' + xy[i + 1].toFixed(2) + ' ';
    return s;
  };

  const tracks = D.tracks.map((t) => ({ id: t.id, type: t.type, length: t.length, width: t.width, t: cumsum(t.t_ms),
                                        xy: decodePath(t.xy), psi: t.psi_mrad.map((v) => v / 1000), v: t.v_cmps.map((v) => v / 100) }));
  const trackById = new Map(tracks.map((t) => [t.id, t]));
  const routes = D.routes;  // route id -> lane ids
  const models = D.models.map((m) => {
    const beliefs = new Map();
    for (const b of m.beliefs) beliefs.set(b.id, { t: cumsum(b.t_ms), rows: b.routes });
    return { name: m.name, scene: m.scene_model, predictions: m.predictions, beliefs };
  });
  const frame = D.frame_ms, step = D.step_ms;
  clock.push(['decode', performance.now()]);
  const nFrames = Math.max(1, Math.round((D.t_last_ms - D.t_first_ms) / frame) + 1);

  // Index of the last element with key(e) <= v, or -1.
  function lastAtOrBefore(arr, v, key) {
    let lo = 0, hi = arr.length - 1, ans = -1;
    while (lo <= hi) {
      const mid = (lo + hi) >> 1;
      if (key(arr[mid]) <= v) { ans = mid; lo = mid + 1; } else hi = mid - 1;
    }
    return ans;
  }
  // A track's point index at time t (ms), exactly; -1 when it has none then.
  function pointAt(tr, t) {
    const i = lastAtOrBefore(tr.t, t, (x) => x);
    return i >= 0 && tr.t[i] === t ? i : -1;
  }

  // ---- state ----
  const state = { frame: 0, model: 0, selected: null, playing: false, speed: 1, horizon: 0, k: 1, tx: 0, ty: 0 };
  const tNow = () => D.t_first_ms + state.frame * frame;
  const hue = (id) => ((id * 137.508 + 210) % 360 + 360) % 360;  // golden-angle steps, vehicle 0 blue
  const colour = (id, l) => 'hsl(' + hue(id).toFixed(0) + ',70%,' + (l || 42) + '%)';
  const routeColours = ['#1f77b4', '#d62728', '#2ca02c', '#ff7f0e', '#9467bd', '#8c564b', '#e377c2', '#17becf', '#7f7f7f', '#bcbd22'];

  // The prediction shown at time t: the latest one made at most one prediction period before.
  function predictionAt(model, t) {
    const ps = models[model].predictions;
    const i = lastAtOrBefore(ps, t, (p) => p.t_ms);
    if (i < 0 || t - ps[i].t_ms >= D.every_ms) return null;
    return ps[i];
  }
  const agentIn = (p, id) => (p ? p.agents.find((a) => a.id === id) || null : null);

  // ---- the map, once ----
  function drawMap() {
    const m = D.map;
    let s = '';
    for (const l of m.lanes) s += '<polygon class="lane" points="' + pts(decodePath(l.outline)) + '"><title>lane ' + esc(l.id) + '</title></polygon>';
    for (const c of m.conflicts)
      for (const o of c.outlines)
        s += '<polygon class="conflict ' + esc(c.kind) + '" points="' + pts(decodePath(o)) + '"><title>' + esc(c.kind) + ' ' + esc(c.lanes.join(' / ')) + '</title></polygon>';
    for (const l of m.lanes) s += '<polyline class="centre" points="' + pts(decodePath(l.centre)) + '"></polyline>';
    for (const l of m.lines) {
      const e = decodePath(l.ends);
      s += '<line class="' + esc(l.kind) + '" x1="' + e[0] + '" y1="' + e[1] + '" x2="' + e[2] + '" y2="' + e[3] + '"><title>' + esc(l.kind) + ' line ' + esc(l.id) + ' on lane ' + esc(l.lane) + '</title></line>';
    }
    $('map').innerHTML = s;
  }

  // ---- view transform: zoom (wheel), pan (drag), fit ----
  const svg = $('scene'), world = $('world');
  function applyTransform() {
    world.setAttribute('transform', 'translate(' + state.tx + ',' + state.ty + ') scale(' + state.k + ')');
  }
  function sceneBox() {
    let x0 = Infinity, y0 = Infinity, x1 = -Infinity, y1 = -Infinity;
    const add = (xy) => { for (let i = 0; i < xy.length; i += 2) { x0 = Math.min(x0, xy[i]); x1 = Math.max(x1, xy[i]); y0 = Math.min(y0, xy[i + 1]); y1 = Math.max(y1, xy[i + 1]); } };
    // The scene is where the vehicles drive (with a margin), or the map when there are none.
    for (const t of tracks) add(t.xy);
    if (isFinite(x0)) return { x0: x0 - 10, y0: y0 - 10, x1: x1 + 10, y1: y1 + 10 };
    for (const l of D.map.lanes) add(decodePath(l.outline));
    if (!isFinite(x0)) { x0 = y0 = -10; x1 = y1 = 10; }
    return { x0, y0, x1, y1 };
  }
  function fit() {
    const b = sceneBox(), r = svg.getBoundingClientRect();
    const w = Math.max(r.width, 50), h = Math.max(r.height, 50), pad = 20;
    state.k = Math.min((w - 2 * pad) / Math.max(b.x1 - b.x0, 1), (h - 2 * pad) / Math.max(b.y1 - b.y0, 1));
    state.tx = (w - state.k * (b.x0 + b.x1)) / 2;
    state.ty = (h - state.k * (b.y0 + b.y1)) / 2;
    applyTransform();
    drawScene();
  }
  svg.addEventListener('wheel', (e) => {
    e.preventDefault();
    const r = svg.getBoundingClientRect(), mx = e.clientX - r.left, my = e.clientY - r.top;
    const f = Math.exp(-e.deltaY * 0.0015), k = Math.min(Math.max(state.k * f, 0.05), 500);
    state.tx = mx - (mx - state.tx) * (k / state.k);
    state.ty = my - (my - state.ty) * (k / state.k);
    state.k = k;
    applyTransform();
    drawScene();
  }, { passive: false });
  let drag = null;
  svg.addEventListener('pointerdown', (e) => {
    drag = { x: e.clientX, y: e.clientY, tx: state.tx, ty: state.ty, moved: false };
  });
  svg.addEventListener('pointermove', (e) => {
    if (!drag) return;
    const dx = e.clientX - drag.x, dy = e.clientY - drag.y;
    if (!drag.moved && Math.hypot(dx, dy) < 4) return;
    if (!drag.moved) { drag.moved = true; svg.setPointerCapture(e.pointerId); svg.classList.add('dragging'); }
    state.tx = drag.tx + dx;
    state.ty = drag.ty + dy;
    applyTransform();
  });
  svg.addEventListener('pointerup', (e) => {
    const d = drag;
    drag = null;
    svg.classList.remove('dragging');
    if (!d) return;
    if (d.moved) { drawScene(); return; }
    const v = e.target.closest ? e.target.closest('.vehicle') : null;
    select(v ? Number(v.getAttribute('data-id')) : null);
  });

  // ---- the scene at the current time ----
  function drawScene() {
    const t = tNow(), m = state.model, pred = predictionAt(m, t), k = state.k;
    let boxes = '', labels = '', modes = '', bands = '', truth = '';
    const present = [];
    for (const tr of tracks) {
      if (t < tr.t[0] || t > tr.t[tr.t.length - 1]) continue;
      const i = pointAt(tr, t);
      if (i >= 0) present.push([tr, i]);
    }
    for (const [tr, i] of present) {
      const x = tr.xy[2 * i], y = tr.xy[2 * i + 1], deg = (-tr.psi[i] * 180) / Math.PI, L = tr.length, W = tr.width;
      const sel = tr.id === state.selected;
      boxes += '<g class="vehicle' + (sel ? ' selected' : '') + '" data-id="' + tr.id + '" transform="translate(' + x.toFixed(2) + ',' + y.toFixed(2) + ') rotate(' + deg.toFixed(1) + ')">' +
               '<rect x="' + (-L / 2).toFixed(2) + '" y="' + (-W / 2).toFixed(2) + '" width="' + L.toFixed(2) + '" height="' + W.toFixed(2) + '" fill="' + colour(tr.id, sel ? 62 : 72) + '"></rect>' +
               '<polygon class="nose" points="' + (L / 2).toFixed(2) + ',0 ' + (L / 2 - Math.min(1, L / 3)).toFixed(2) + ',' + (-W / 3).toFixed(2) + ' ' + (L / 2 - Math.min(1, L / 3)).toFixed(2) + ',' + (W / 3).toFixed(2) + '"></polygon>' +
               '<title>vehicle ' + tr.id + ' (' + esc(tr.type) + '), ' + fmt(tr.v[i], 1) + ' m/s</title></g>';
      labels += '<text class="label" x="' + (x + 0.6 * L).toFixed(2) + '" y="' + (y - 0.6 * L).toFixed(2) + '" font-size="' + (12 / k).toFixed(3) + '" style="stroke-width:' + (3 / k).toFixed(3) + 'px">' + tr.id + '</text>';
    }
    if (pred) {
      const onScreen = new Set(present.map(([tr]) => tr.id));
      for (const a of pred.agents) {
        if (!onScreen.has(a.id)) continue;
        const tr = trackById.get(a.id);
        const i0 = tr ? pointAt(tr, pred.t_ms) : -1;
        const start = i0 >= 0 ? tr.xy[2 * i0].toFixed(2) + ',' + tr.xy[2 * i0 + 1].toFixed(2) + ' ' : '';
        const dim = state.selected !== null && state.selected !== a.id ? ' dim' : '';
        a.modes.forEach((mode, j) => {
          const xy = decodePath(mode.xy), p = mode.p / 1e4;
          if (j === 0 && mode.sigma_cm.length) bands += '<polygon class="band' + dim + '" fill="' + colour(a.id) + '" points="' + bandPoints(xy, mode.sigma_cm) + '"></polygon>';
          modes += '<polyline class="mode' + dim + '" data-agent="' + a.id + '" data-model="' + esc(models[m].name) + '" data-p="' + p.toFixed(4) + '" stroke="' + colour(a.id) +
                   '" stroke-width="' + (0.8 + 4 * p).toFixed(2) + '" stroke-opacity="' + (0.25 + 0.75 * p).toFixed(2) + '" points="' + start + pts(xy) + '"></polyline>';
        });
        if (tr && i0 >= 0) {
          const end = lastAtOrBefore(tr.t, pred.t_ms + D.horizon_s * 1000 + 1e-6, (x) => x);
          if (end > i0) truth += '<polyline class="truth' + dim + '" data-agent="' + a.id + '" points="' + pts(tr.xy, i0, end + 1) + '"></polyline>';
        }
      }
    }
    $('vehicles').innerHTML = boxes;
    $('labels').innerHTML = labels;
    $('predictions').innerHTML = modes;
    $('bands').innerHTML = bands;
    $('truth').innerHTML = truth;
    $('pred-time').textContent = pred ? models[m].name + ' prediction from ' + (pred.t_ms / 1000).toFixed(1) + ' s' : 'no prediction at this time';
  }
  // The most probable mode's +-sigma band: offsets along the normals of the polyline.
  function bandPoints(xy, sigma_cm) {
    const n = Math.min(xy.length / 2, sigma_cm.length), left = [], right = [];
    for (let i = 0; i < n; ++i) {
      const a = Math.max(i - 1, 0), b = Math.min(i + 1, n - 1);
      let dx = xy[2 * b] - xy[2 * a], dy = xy[2 * b + 1] - xy[2 * a + 1];
      const len = Math.hypot(dx, dy);
      if (len < 1e-9) { dx = 1; dy = 0; } else { dx /= len; dy /= len; }
      const s = sigma_cm[i] / 100;
      left.push((xy[2 * i] - dy * s).toFixed(2) + ',' + (xy[2 * i + 1] + dx * s).toFixed(2));
      right.push((xy[2 * i] + dy * s).toFixed(2) + ',' + (xy[2 * i + 1] - dx * s).toFixed(2));
    }
    return left.concat(right.reverse()).join(' ');
  }

  // ---- the side panel ----
  // Routes of one vehicle share the lanes behind it and part later: each is named by the first
  // lane where it leaves the others, and its last lane.
  function routeLabels(rids) {
    const lists = rids.map((r) => routes[r] || []);
    let common = 0;
    while (lists.length > 1 && lists.every((l) => l.length > common && l[common] === lists[0][common])) ++common;
    return lists.map((l) => {
      if (lists.length < 2 || common >= l.length) return l.length > 2 ? '… ' + l.slice(-2).join(' → ') : l.join(' → ');
      const rest = l.slice(common);
      return 'via ' + rest[0] + (rest.length > 1 ? ' → ' + (rest.length > 2 ? '… ' : '') + rest[rest.length - 1] : '');
    });
  }
  const ordersText = (orders) =>
    orders && orders.length ? 'passes ' + orders.map(([other, before]) => (before ? 'before ' : 'after ') + other).join(', ') : 'nothing to negotiate';

  function drawPanel() {
    const id = state.selected;
    $('panel-hint').hidden = id !== null;
    $('panel-body').hidden = id === null;
    if (id === null) return;
    const tr = trackById.get(id), t = tNow(), m = models[state.model];
    const i = tr ? pointAt(tr, t) : -1;
    $('panel-id').textContent = 'vehicle ' + id + (tr ? ' (' + tr.type + ')' : '');
    $('panel-id').setAttribute('data-id', String(id));
    $('panel-speed').textContent = i >= 0 ? 'speed ' + fmt(tr.v[i], 1) + ' m/s at ' + (t / 1000).toFixed(1) + ' s'
                                          : 'not in the scene at ' + (t / 1000).toFixed(1) + ' s';
    for (const el of document.querySelectorAll('.model-name')) el.textContent = '(' + m.name + ')';
    drawRoutes(tr, m, t);
    const pred = predictionAt(state.model, t), a = agentIn(pred, id);
    $('maneuvers').innerHTML = a && a.maneuvers && a.maneuvers.length
      ? a.maneuvers.map((mb) => '<li class="maneuver" data-p="' + (mb.p / 1e4).toFixed(4) + '"><span>' + esc(ordersText(mb.orders)) + '</span><span>' + fmt(mb.p / 1e4, 2) + '</span></li>').join('')
      : '<li class="note">' + (m.scene ? 'no maneuver at this time' : esc(m.name) + ' has no maneuvers') + '</li>';
    const modeLabels = a ? routeLabels(a.modes.filter((mo) => mo.route !== undefined).map((mo) => mo.route)) : [];
    let k = 0;
    $('modes').innerHTML = a
      ? a.modes.map((mo) => '<li class="mode-row" data-p="' + (mo.p / 1e4).toFixed(4) + '"><span>' + (mo.route !== undefined ? 'route ' + esc(modeLabels[k++]) : 'one mode') +
                             (mo.orders ? ', ' + esc(ordersText(mo.orders)) : '') + (mo.left_map ? ', leaves the map' : '') + '</span><span>' + fmt(mo.p / 1e4, 2) + '</span></li>').join('') +
        (a.hidden_p >= 50 ? '<li class="note"><span>less probable modes, not drawn</span><span>' + fmt(a.hidden_p / 1e4, 2) + '</span></li>' : '')
      : '<li class="note">no prediction at this time</li>';
    drawExplanation(a);
    drawErrors(id, t);
  }

  function drawRoutes(tr, m, t) {
    const chart = $('route-chart'), list = $('routes'), none = $('routes-none');
    const b = m.beliefs.get(state.selected);
    if (!m.scene || !b || !b.t.length) {
      chart.innerHTML = '';
      list.innerHTML = '';
      none.hidden = false;
      none.textContent = m.scene ? 'no route hypotheses (off the map)' : m.name + ' has no route hypotheses: choose a scene model (interactive, map-based)';
      return;
    }
    none.hidden = true;
    const t0 = tr ? tr.t[0] : b.t[0], t1 = Math.max(tr ? tr.t[tr.t.length - 1] : b.t[b.t.length - 1], t0 + 1);
    const X = (tt) => ((tt - t0) / (t1 - t0)) * 300, Y = (p) => 115 - p * 110;
    const lines = new Map();  // key -> list of runs of [x, y]
    b.rows.forEach((row, j) => {
      for (let c = 0; c + 2 < row.length; c += 3) {
        const key = row[c];
        if (!lines.has(key)) lines.set(key, { runs: [], lastJ: -2 });
        const L = lines.get(key);
        if (L.lastJ !== j - 1) L.runs.push([]);
        L.runs[L.runs.length - 1].push(X(b.t[j]).toFixed(1) + ',' + Y(row[c + 2] / 1e4).toFixed(1));
        L.lastJ = j;
      }
    });
    let s = '<line x1="0" x2="300" y1="' + Y(1) + '" y2="' + Y(1) + '" stroke="#ccd" stroke-dasharray="3 3"></line>' +
            '<line x1="0" x2="300" y1="' + Y(0) + '" y2="' + Y(0) + '" stroke="#ccd"></line>';
    for (const [key, L] of lines)
      for (const run of L.runs)
        s += run.length > 1 ? '<polyline fill="none" stroke-width="1.6" vector-effect="non-scaling-stroke" stroke="' + routeColours[key % routeColours.length] + '" points="' + run.join(' ') + '"></polyline>'
                            : '<circle r="1.5" fill="' + routeColours[key % routeColours.length] + '" cx="' + run[0].split(',')[0] + '" cy="' + run[0].split(',')[1] + '"></circle>';
    s += '<line class="now" x1="' + X(t).toFixed(1) + '" x2="' + X(t).toFixed(1) + '" y1="0" y2="120" stroke="#333" vector-effect="non-scaling-stroke"></line>';
    chart.innerHTML = s;
    const j = lastAtOrBefore(b.t, t, (x) => x);
    if (j < 0 || t - b.t[j] >= step) {
      list.innerHTML = '<li class="note">no route hypotheses at this time</li>';
      return;
    }
    const row = b.rows[j], rids = [];
    for (let c = 0; c + 2 < row.length; c += 3) rids.push(row[c + 1]);
    const labels = routeLabels(rids);
    let items = '';
    for (let c = 0; c + 2 < row.length; c += 3)
      items += '<li class="route-prob" data-route="' + row[c + 1] + '" data-p="' + (row[c + 2] / 1e4).toFixed(4) + '" title="lanes ' + esc((routes[row[c + 1]] || []).join(' → ')) + '"><span><span class="sw" style="background:' +
               routeColours[row[c] % routeColours.length] + '"></span>route ' + esc(labels[c / 3]) + '</span><span>' + fmt(row[c + 2] / 1e4, 3) + '</span></li>';
    list.innerHTML = items;
  }

  // Optional per-mode, per-step influences of the action model (docs/view.md): shown when the page
  // data has them.
  function drawExplanation(a) {
    const sec = $('explanation'), mode = a && a.modes.length ? a.modes[0] : null;
    if (!mode || !Array.isArray(mode.explanation) || !mode.explanation.length || !Array.isArray(D.influence_kinds)) {
      sec.hidden = true;
      return;
    }
    sec.hidden = false;
    const name = (e) => D.influence_kinds[e[0]] || '?';
    const who = (e) => (e[1] === null || e[1] === undefined ? '' : ' (vehicle ' + e[1] + ')');
    const e0 = mode.explanation[0];
    $('explanation-now').innerHTML = '<span class="influence" data-kind="' + esc(name(e0)) + '">' + esc(name(e0)) + esc(who(e0)) + '</span>, a = ' + fmt(e0[2] / 10, 1) + ' m/s² (most probable mode, next step)';
    const n = mode.explanation.length;
    $('explanation-strip').innerHTML = mode.explanation.map((e, i) =>
      '<rect x="' + ((i * 300) / n).toFixed(1) + '" width="' + (300 / n + 0.5).toFixed(1) + '" y="0" height="18" fill="' + routeColours[e[0] % routeColours.length] + '"><title>+' +
      (((i + 1) * step) / 1000).toFixed(1) + ' s: ' + esc(name(e)) + esc(who(e)) + ', ' + fmt(e[2] / 10, 1) + ' m/s²</title></rect>').join('');
  }

  function drawErrors(id, t) {
    const h = state.horizon;
    let rows = '';
    models.forEach((m, mi) => {
      const a = agentIn(predictionAt(mi, t), id);
      let sum1 = 0, n1 = 0, sum6 = 0, n6 = 0;
      for (const p of m.predictions) {
        const x = agentIn(p, id);
        if (!x || !x.ml_fde_cm) continue;
        if (x.ml_fde_cm[h] !== null) { sum1 += x.ml_fde_cm[h]; ++n1; }
        if (x.min_fde6_cm[h] !== null) { sum6 += x.min_fde6_cm[h]; ++n6; }
      }
      const now = (arr) => (a && a[arr] && a[arr][h] !== null ? a[arr][h] / 100 : null);
      rows += '<tr class="' + (mi === state.model ? 'current' : '') + '" data-model="' + esc(m.name) + '"><td>' + esc(m.name) + '</td><td class="ml-fde">' + fmt(now('ml_fde_cm'), 2) + '</td><td class="min-fde">' +
              fmt(now('min_fde6_cm'), 2) + '</td><td>' + fmt(n1 ? sum1 / n1 / 100 : null, 2) + '</td><td>' + fmt(n6 ? sum6 / n6 / 100 : null, 2) + '</td></tr>';
    });
    $('errors').tBodies[0].innerHTML = rows;
  }

  function select(id) {
    state.selected = id === null || !trackById.has(id) ? null : id;
    drawScene();
    drawPanel();
  }

  // ---- time and playback ----
  const slider = $('slider');
  function setFrame(f) {
    state.frame = Math.min(Math.max(Math.round(f), 0), nFrames - 1);
    slider.value = String(state.frame);
    const t = tNow();
    $('time').textContent = (t / 1000).toFixed(1) + ' s';
    $('time').setAttribute('data-t-ms', String(t));
    drawScene();
    drawPanel();
  }
  let last = 0, acc = 0;
  function tick(now) {
    if (!state.playing) return;
    acc += (now - last) * state.speed;
    last = now;
    const frames = Math.floor(acc / frame);
    if (frames > 0) {
      acc -= frames * frame;
      setFrame(state.frame + frames);
      if (state.frame >= nFrames - 1) { setPlaying(false); return; }
    }
    requestAnimationFrame(tick);
  }
  function setPlaying(on) {
    state.playing = on && state.frame < nFrames - 1;
    $('play').innerHTML = state.playing ? '&#10074;&#10074;' : '&#9654;';
    $('play').classList.toggle('on', state.playing);
    if (state.playing) { last = performance.now(); acc = 0; requestAnimationFrame(tick); }
  }
  function setSpeed(s) {
    state.speed = s;
    for (const b of document.querySelectorAll('#speeds button')) b.classList.toggle('on', Number(b.getAttribute('data-speed')) === s);
  }
  slider.addEventListener('input', () => setFrame(Number(slider.value)));
  $('play').addEventListener('click', () => setPlaying(!state.playing));
  for (const b of document.querySelectorAll('#speeds button')) b.addEventListener('click', () => setSpeed(Number(b.getAttribute('data-speed'))));
  $('fit').addEventListener('click', fit);
  window.addEventListener('keydown', (e) => {
    if (e.target && e.target.tagName === 'SELECT') return;
    const stepFrames = Math.max(1, Math.round(step / frame));
    if (e.key === ' ' || e.code === 'Space') { e.preventDefault(); setPlaying(!state.playing); }
    else if (e.key === 'ArrowRight') { e.preventDefault(); setFrame(state.frame + stepFrames); }
    else if (e.key === 'ArrowLeft') { e.preventDefault(); setFrame(state.frame - stepFrames); }
  });

  // ---- controls, legend, start ----
  $('title').textContent = D.title + ' · ' + (D.map.name || 'no map');
  $('model').innerHTML = models.map((m, i) => '<option value="' + i + '">' + esc(m.name) + '</option>').join('');
  $('model').addEventListener('change', () => { state.model = Number($('model').value); drawScene(); drawPanel(); });
  const hs = D.error_horizons_s;
  state.horizon = Math.max(0, hs.indexOf(D.horizon_s) >= 0 ? hs.indexOf(D.horizon_s) : hs.length - 1);
  $('horizon').innerHTML = hs.map((h, i) => '<option value="' + i + '"' + (i === state.horizon ? ' selected' : '') + '>' + h + ' s</option>').join('');
  $('horizon').addEventListener('change', () => { state.horizon = Number($('horizon').value); drawPanel(); });
  const sw = (inner) => '<svg width="26" height="12" viewBox="0 0 26 12">' + inner + '</svg>';
  $('legend').innerHTML = [
    sw('<rect x="1" y="2" width="24" height="8" fill="#e4e4e4" stroke="#9a9a9a"></rect>') + 'lane',
    sw('<line x1="1" y1="6" x2="22" y2="6" stroke="#7d9bd1" stroke-width="1.5"></line><path d="M20,3 L25,6 L20,9 z" fill="#7d9bd1"></path>') + 'centreline, direction',
    sw('<rect x="1" y="2" width="24" height="8" fill="#dd2222" fill-opacity="0.25"></rect>') + 'crossing conflict',
    sw('<rect x="1" y="2" width="24" height="8" fill="#2255dd" fill-opacity="0.25"></rect>') + 'merging conflict',
    sw('<line x1="1" y1="6" x2="25" y2="6" stroke="#cc0000" stroke-width="3"></line>') + 'stop line',
    sw('<line x1="1" y1="6" x2="25" y2="6" stroke="#ee8800" stroke-width="3" stroke-dasharray="4 3"></line>') + 'yield line',
    sw('<line x1="1" y1="9" x2="25" y2="9" stroke="#555" stroke-width="1" stroke-opacity="0.4"></line><line x1="1" y1="3" x2="25" y2="3" stroke="#555" stroke-width="4"></line>') + 'predicted modes: width and opacity by probability',
    sw('<rect x="1" y="2" width="24" height="8" fill="#555" fill-opacity="0.2"></rect>') + '±σ of the most probable mode',
    sw('<line x1="1" y1="6" x2="25" y2="6" stroke="#111" stroke-width="1.5" stroke-dasharray="5 4"></line>') + 'true future',
    '<span class="note">wheel: zoom · drag: pan · click: a vehicle · space: play · ←/→: one step (' + (step / 1000).toFixed(1) + ' s)</span>',
  ].map((x) => '<span>' + x + '</span>').join('');
  slider.max = String(nFrames - 1);
  setSpeed(1);
  drawMap();
  clock.push(['map', performance.now()]);
  fit();
  setFrame(0);
  clock.push(['draw', performance.now()]);
  document.body.setAttribute('data-ready', '1');
  // For measurements (tools/view_load_time.py): ms since the navigation, and per phase.
  window.interplayViewReadyMs = performance.now();
  window.interplayViewPhasesMs = Object.fromEntries(clock.slice(1).map(([k, t], i) => [k, t - clock[i][1]]));
  window.interplayViewPhasesMs.before_script = clock[0][1];
})();
