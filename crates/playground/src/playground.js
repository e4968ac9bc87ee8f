// wmr playground: drives the wmr simulator compiled to WebAssembly (the module is inlined in
// this page as base64, so the page works from file:// with no network). Hand-written, no
// dependencies. The module's exports are plain extern "C" functions (crates/wasm/src/ffi.rs).
'use strict';
(function () {
  var $ = function (id) { return document.getElementById(id); };

  /** The module and its instance; a trap (a bug) discards the instance and starts a new one. */
  function Engine(module, instance) {
    this.module = module;
    this.use(instance);
  }
  Engine.prototype.use = function (instance) {
    this.x = instance.exports;
    this.rowLen = this.x.wmr_init();
  };
  Engine.prototype.put = function (text) {
    var bytes = new TextEncoder().encode(text);
    var p = this.x.wmr_input(bytes.length) >>> 0;
    new Uint8Array(this.x.memory.buffer, p, bytes.length).set(bytes);
  };
  Engine.prototype.out = function () {
    var p = this.x.wmr_output_ptr() >>> 0, n = this.x.wmr_output_len() >>> 0;
    return new TextDecoder().decode(new Uint8Array(this.x.memory.buffer, p, n));
  };
  /** Call export `name`; with `text`, write it to the input buffer first. */
  Engine.prototype.call = function (name, text) {
    var args = Array.prototype.slice.call(arguments, 2);
    if (text != null) this.put(text);
    return this.x[name].apply(null, args);
  };
  /** Call a command; throws an Error with the module's message if it refuses. */
  Engine.prototype.command = function (name, text) {
    var rc = this.call.apply(this, arguments);
    if (rc !== 0) throw new Error(this.out() || name + ' failed');
    return rc;
  };
  Engine.prototype.json = function (name) {
    var args = Array.prototype.slice.call(arguments, 1);
    if (this.x[name].apply(null, args) !== 0) throw new Error(this.out());
    return JSON.parse(this.out());
  };
  Engine.prototype.text = function (name) {
    if (this.x[name]() !== 0) throw new Error(this.out());
    return this.out();
  };
  Engine.prototype.last = function () {
    return new Float64Array(this.x.memory.buffer, this.x.wmr_last_ptr() >>> 0, this.rowLen);
  };

  function decodeBase64(b64) {
    var s = atob(b64), bytes = new Uint8Array(s.length);
    for (var i = 0; i < s.length; i++) bytes[i] = s.charCodeAt(i);
    return bytes;
  }

  function boot() {
    var bytes = decodeBase64($('wmr-wasm').textContent.replace(/\s+/g, ''));
    return WebAssembly.compile(bytes).then(function (module) {
      return WebAssembly.instantiate(module, {}).then(function (inst) { return new Engine(module, inst); });
    });
  }

  /** The number shown for a JSON number (null: not finite). */
  function num(x) { return x == null ? NaN : x; }

  // ---------------------------------------------------------------- test mode
  // #test=NAME:SECONDS simulates a shipped scenario for SECONDS (the scenario's duration is
  // set to it, as `wmr run NAME --set simulation.duration=SECONDS` would) without drawing, and
  // writes the last tick's {"t","x","y","theta"} into #wmr-test-result.
  function runTest(engine, spec) {
    var out = $('wmr-test-result');
    var m = /^([^:]+):([0-9.eE+-]+)$/.exec(spec);
    try {
      if (!m) throw new Error('expected #test=NAME:SECONDS, got #test=' + spec);
      engine.command('wmr_load_shipped', m[1]);
      engine.command('wmr_set_duration', null, Number(m[2]));
      var t0 = performance.now(), ticks = 0;
      while (engine.x.wmr_status() === 0) ticks += engine.x.wmr_step(1000000, 0x7fffffff);
      var ms = performance.now() - t0;
      var last = engine.last();
      out.textContent = JSON.stringify({ t: last[0], x: last[1], y: last[2], theta: last[3] });
      out.setAttribute('data-ticks', String(ticks));
      out.setAttribute('data-ms', ms.toFixed(3));
      out.setAttribute('data-ticks-per-second', String(Math.round(ticks / (ms / 1000))));
      out.setAttribute('data-status', engine.x.wmr_status() === 1 ? 'finished' : 'diverged');
    } catch (e) {
      out.textContent = JSON.stringify({ error: String(e.message || e) });
    }
    out.hidden = false;
    document.title = 'wmr playground: test done';
  }

  // ---------------------------------------------------------------- the playground
  var COL = {};
  var KNOBS = [
    { name: 'k1', label: 'k1', unit: '1/s', min: 0.02, max: 5, log: true },
    { name: 'k2', label: 'k2', unit: '1/s', min: 0.1, max: 20, log: true },
    { name: 'k3', label: 'k3', unit: '1/s', min: 0.2, max: 50, log: true },
    { name: 'beta01', label: '\u03b2\u2080\u2081', unit: '1/s', min: 2, max: 1000, log: true },
    { name: 'beta02', label: '\u03b2\u2080\u2082', unit: '', min: 2, max: 20000, log: true },
    { name: 'disturbance', label: 'disturbance', unit: '\u00d7', min: 0, max: 6, log: false },
    { name: 'noise', label: 'velocity noise \u03c3', unit: 'm/s, rad/s', min: 0, max: 0.05, log: false },
    { name: 'mass_ratio', label: 'mass mismatch m/m\u2080', unit: '', min: 0.5, max: 2.5, log: false },
  ];
  // what the lidar saw and the controller believes (drawn with a lidar; the browser test looks
  // for the map's and the hits' colours on the canvas)
  var PERCEPTION = { ray: 'rgba(232, 113, 10, 0.18)', hit: '#e8710a', map: '#8e24aa', plan: '#2ca02c' };
  var SPEEDS = [0.25, 0.5, 1, 2, 5, 10, 25, 100, Infinity];
  var STEP_SECONDS = 0.1;
  var FRAME_BUDGET_MS = 24;

  function Playground(engine) {
    this.e = engine;
    this.info = engine.json('wmr_info');
    this.info.columns.forEach(function (c, i) { COL[c] = i; });
    this.R = engine.rowLen;
    this.data = new Float64Array(this.R * 4096);
    this.n = 0;
    this.playing = false;
    this.speed = 1;
    this.target = 0; // ticks to catch up to after a change
    this.pending = null;
    this.dirty = true;
    this.drag = null;
    this.hover = null;
    this.lastFrame = null;
    this.acc = 0;
    this.summaryAt = 0;
    this.ui();
    this.load('paper');
    var self = this;
    requestAnimationFrame(function f(now) { self.frame(now); requestAnimationFrame(f); });
  }

  Playground.prototype.ui = function () {
    var self = this, e = this.e;
    var sel = $('scenario');
    this.info.scenarios.forEach(function (s) {
      var o = document.createElement('option');
      o.value = s.name; o.textContent = s.name; o.title = s.summary;
      sel.appendChild(o);
    });
    sel.addEventListener('change', function () { self.load(sel.value); });
    var law = $('law');
    var own = document.createElement('option');
    own.value = 'scenario'; own.textContent = "scenario's own";
    law.appendChild(own);
    this.info.laws.forEach(function (l) {
      var o = document.createElement('option');
      o.value = l.name; o.textContent = l.name; o.title = l.description;
      law.appendChild(o);
    });
    law.addEventListener('change', function () { self.change(function () { e.command('wmr_apply_law', law.value); }, true); });
    var sp = $('speed');
    SPEEDS.forEach(function (s) {
      var o = document.createElement('option');
      o.value = String(s); o.textContent = isFinite(s) ? s + '\u00d7' : 'max';
      if (s === 1) o.selected = true;
      sp.appendChild(o);
    });
    sp.addEventListener('change', function () { self.speed = Number(sp.value); });
    $('play').addEventListener('click', function () { self.toggle(); });
    $('step').addEventListener('click', function () { self.step(); });
    $('reset').addEventListener('click', function () { self.reset(); });
    $('export').addEventListener('click', function () { self.exportToml(); });
    $('open').addEventListener('change', function (ev) {
      var f = ev.target.files && ev.target.files[0];
      if (!f) return;
      f.text().then(function (text) { self.loadToml(text, f.name); });
      ev.target.value = '';
    });
    var box = $('knobs');
    KNOBS.forEach(function (k) {
      var row = document.createElement('label');
      row.className = 'knob';
      row.innerHTML = '<span class="name"></span><input type="range" min="0" max="1000" step="1"><output></output>';
      row.querySelector('.name').textContent = k.label;
      row.title = k.name + (k.unit ? ' (' + k.unit + ')' : '');
      var input = row.querySelector('input');
      input.id = 'knob-' + k.name;
      input.setAttribute('aria-label', k.name);
      k.input = input;
      k.output = row.querySelector('output');
      k.row = row;
      input.addEventListener('input', function () {
        var v = self.knobValue(k);
        k.output.textContent = WmrView.fmt(v);
        self.pending = { kind: 'knob', knob: k, value: v };
      });
      box.appendChild(row);
    });
    document.addEventListener('keydown', function (ev) {
      var tag = ev.target && ev.target.tagName;
      if (tag === 'SELECT' || (tag === 'INPUT' && ev.target.type !== 'range')) return;
      if (ev.ctrlKey || ev.metaKey || ev.altKey) return;
      if (ev.key === ' ') { ev.preventDefault(); self.toggle(); }
      else if (ev.key === 's' || ev.key === 'S' || (ev.key === 'ArrowRight' && tag !== 'INPUT')) { ev.preventDefault(); self.step(); }
      else if (ev.key === 'r' || ev.key === 'R') { ev.preventDefault(); self.reset(); }
    });
    // a space on a focused button would click it on key-up as well
    document.addEventListener('keyup', function (ev) { if (ev.key === ' ' && ev.target.tagName === 'BUTTON') ev.preventDefault(); });
    var canvas = $('world');
    this.view = new WmrView.View(canvas);
    canvas.addEventListener('pointerdown', function (ev) { self.pointerDown(ev); });
    canvas.addEventListener('pointermove', function (ev) { self.pointerMove(ev); });
    canvas.addEventListener('pointerup', function (ev) { self.pointerUp(ev); });
    canvas.addEventListener('pointercancel', function (ev) { self.pointerUp(ev); });
    window.addEventListener('resize', function () { if (self.setup) self.fit(); self.dirty = true; });
    this.plots = ['plot-errors', 'plot-torques', 'plot-f-v', 'plot-f-omega'].map($);
  };

  Playground.prototype.knobValue = function (k) {
    var u = Number(k.input.value) / 1000;
    var v = k.log ? k.min * Math.pow(k.max / k.min, u) : k.min + u * (k.max - k.min);
    // three significant digits, so that the exported file reads well
    return Number(v.toPrecision(3));
  };
  Playground.prototype.showKnobs = function () {
    var params = this.setup.params;
    KNOBS.forEach(function (k) {
      var p = params[k.name], v = num(p.value);
      var u = k.log ? Math.log(Math.max(v, 1e-12) / k.min) / Math.log(k.max / k.min) : (v - k.min) / (k.max - k.min);
      k.input.value = String(Math.round(1000 * Math.max(0, Math.min(1, u))));
      k.output.textContent = WmrView.fmt(v);
      k.input.disabled = !p.used;
      k.row.classList.toggle('unused', !p.used);
      k.row.title = k.name + (p.used ? '' : ' (not used by this law)');
    });
  };

  Playground.prototype.message = function (text, bad) {
    var m = $('message');
    m.textContent = text || '';
    m.className = bad ? 'bad' : '';
  };

  /** After the set-up changed: read it back and re-run from t = 0 to where the run was. */
  Playground.prototype.refresh = function (ticks) {
    this.setup = this.e.json('wmr_setup', 600);
    this.scenario = this.setup.scenario;
    document.body.classList.toggle('lidar', !!(this.scenario.sensors && this.scenario.sensors.lidar));
    this.perception = null; // what drawPerception last drew (for the browser test)
    this.dt = this.scenario.simulation.step;
    this.every = Math.max(1, Math.round(0.01 / this.dt));
    this.n = 0;
    this.target = ticks;
    this.showKnobs();
    $('law').title = this.scenario.controller.law + ' / ' + this.scenario.controller.kinematic_law;
    this.dirty = true;
  };

  Playground.prototype.fit = function () {
    var box = WmrView.bounds(this.scenario, this.setup.reference_path.concat(this.setup.reference_points));
    var phone = window.innerWidth <= 820;
    this.view.fitHeight(box, phone ? 260 : 320, phone ? 0.9 * window.innerWidth : Math.min(620, 0.68 * window.innerHeight));
  };

  Playground.prototype.load = function (name) {
    try {
      this.e.command('wmr_load_shipped', name);
      $('scenario').value = name;
      $('law').value = 'scenario';
      this.refresh(0);
      this.fit();
      this.message('');
    } catch (err) { this.message(String(err.message || err), true); }
  };

  Playground.prototype.loadToml = function (text, origin) {
    try {
      this.e.command('wmr_load_toml', text);
      $('law').value = 'scenario';
      this.refresh(0);
      this.fit();
      this.message('loaded ' + origin);
    } catch (err) { this.message(String(err.message || err), true); }
  };

  /** Apply a change of the set-up; on refusal show why and put the controls back. */
  Playground.prototype.change = function (f, quiet) {
    // the change restarts the run at t = 0; catch up to where it was
    var ticks = Math.max(this.target, this.e.x.wmr_ticks_done());
    try {
      f();
      this.refresh(ticks);
      if (!quiet) this.message('');
      return true;
    } catch (err) {
      this.message(String(err.message || err), true);
      this.showKnobs();
      return false;
    }
  };

  Playground.prototype.toggle = function () {
    if (!this.playing && this.e.x.wmr_status() !== 0) this.reset();
    this.playing = !this.playing;
    this.lastFrame = null;
    $('play').textContent = this.playing ? 'Pause' : 'Play';
    $('play').setAttribute('aria-pressed', String(this.playing));
  };
  Playground.prototype.step = function () {
    if (this.playing) this.toggle();
    this.target = Math.max(this.target, this.e.x.wmr_ticks_done()) + Math.max(1, Math.round(STEP_SECONDS / this.dt));
  };
  Playground.prototype.reset = function () {
    this.e.command('wmr_reset');
    this.n = 0;
    this.target = 0;
    this.dirty = true;
    this.message('');
  };

  Playground.prototype.exportToml = function () {
    var text = this.e.text('wmr_export');
    var name = (this.scenario.name || 'scenario') + '-playground.toml';
    var a = document.createElement('a');
    a.href = URL.createObjectURL(new Blob([text], { type: 'application/toml' }));
    a.download = name;
    document.body.appendChild(a);
    a.click();
    setTimeout(function () { URL.revokeObjectURL(a.href); a.remove(); }, 1000);
    $('toml').textContent = text;
    $('toml-box').open = true;
    this.message('exported ' + name + ': `wmr run ' + name + '` reproduces this run');
  };

  /** Append the rows the last step kept. */
  Playground.prototype.take = function () {
    var k = this.e.x.wmr_rows_count() >>> 0;
    if (k === 0) return;
    var R = this.R;
    if ((this.n + k) * R > this.data.length) {
      var bigger = new Float64Array(Math.max(this.data.length * 2, (this.n + k) * R));
      bigger.set(this.data.subarray(0, this.n * R));
      this.data = bigger;
    }
    var rows = new Float64Array(this.e.x.memory.buffer, this.e.x.wmr_rows_ptr() >>> 0, k * R);
    this.data.set(rows, this.n * R);
    this.n += k;
  };

  Playground.prototype.run = function (ticks) {
    var done = 0;
    while (done < ticks && this.e.x.wmr_status() === 0) {
      var k = this.e.x.wmr_step(Math.min(ticks - done, 200000), this.every);
      if (k === 0) break;
      done += k;
      this.take();
    }
    if (done > 0) this.dirty = true;
    return done;
  };

  Playground.prototype.applyPending = function () {
    var p = this.pending, e = this.e;
    this.pending = null;
    if (p.kind === 'knob') return this.change(function () { e.command('wmr_set_param', p.knob.name, p.value); });
    if (p.kind === 'obstacle') return this.change(function () { e.command('wmr_move_obstacle', null, p.i, p.x, p.y); });
    if (p.kind === 'start') return this.change(function () { e.command('wmr_move_start', null, p.x, p.y, p.heading); });
    if (p.kind === 'ref') return this.change(function () { e.command('wmr_move_reference_point', null, p.i, p.x, p.y); });
  };

  Playground.prototype.frame = function (now) {
    var t0 = performance.now();
    try {
      if (this.pending) this.applyPending();
      var doneNow = this.e.x.wmr_ticks_done();
      if (this.target > doneNow) {
        // catching up after a change (or a step): as fast as the frame budget allows
        var perMs = this.tickRate || 100;
        this.run(Math.min(this.target - doneNow, Math.max(500, Math.floor(perMs * FRAME_BUDGET_MS))));
      } else if (this.playing) {
        var elapsed = this.lastFrame == null ? 0 : Math.min(0.1, (now - this.lastFrame) / 1000);
        var ticks;
        if (isFinite(this.speed)) {
          this.acc += elapsed * this.speed / this.dt;
          ticks = Math.floor(this.acc);
          this.acc -= ticks;
          ticks = Math.min(ticks, Math.floor((this.tickRate || 100) * FRAME_BUDGET_MS) + 1);
        } else {
          ticks = Math.max(500, Math.floor((this.tickRate || 100) * FRAME_BUDGET_MS));
        }
        if (ticks > 0) this.run(ticks);
        if (this.e.x.wmr_status() !== 0) this.toggle();
      }
      var spent = performance.now() - t0, ran = this.e.x.wmr_ticks_done() - doneNow;
      if (ran > 2000 && spent > 2) this.tickRate = 0.8 * (this.tickRate || ran / spent) + 0.2 * ran / spent;
      this.lastFrame = now;
      if (this.dirty) this.draw(now);
    } catch (err) {
      this.crash(err);
    }
  };

  /** A trap in the module is a bug: show it, start a fresh instance, reload the scenario. */
  Playground.prototype.crash = function (err) {
    var self = this, e = this.e, msg = String(err && err.message || err);
    try { if (e.x.wmr_panic_message() === 0 && e.out()) msg = e.out(); } catch (ignored) { /* the instance is gone */ }
    this.playing = false;
    $('play').textContent = 'Play';
    console.warn('wmr playground: ' + msg);
    this.message('internal error (please report): ' + msg, true);
    WebAssembly.instantiate(e.module, {}).then(function (inst) {
      e.use(inst);
      self.e = e;
      self.load($('scenario').value || 'paper');
    });
    this.e = { x: { wmr_ticks_done: function () { return 0; }, wmr_status: function () { return 3; } } };
  };

  // ------------------------------------------------------------- dragging
  Playground.prototype.handles = function () {
    var s = this.scenario, out = [], i0 = s.robot.initial, fp = s.robot.footprint_radius;
    var h = i0.heading_deg * Math.PI / 180, L = Math.max(2 * fp, 26 / this.view.s);
    out.push({ kind: 'heading', p: [i0.x + L * Math.cos(h), i0.y + L * Math.sin(h)], r: 8 });
    out.push({ kind: 'start', p: [i0.x, i0.y], r: Math.max(9, fp * this.view.s) });
    this.setup.reference_points.forEach(function (p, i) { out.push({ kind: 'ref', i: i, p: p, r: 8 }); });
    return out;
  };
  Playground.prototype.hit = function (w) {
    var v = this.view, hs = this.handles();
    for (var j = 0; j < hs.length; j++) {
      var q = v.px(hs[j].p), c = v.px(w);
      if (Math.hypot(q[0] - c[0], q[1] - c[1]) <= hs[j].r) return hs[j];
    }
    var obs = this.scenario.obstacles, best = null, bestD = 10 / v.s, t = this.time();
    for (var i = 0; i < obs.length; i++) {
      var d = WmrView.distance(WmrView.shape(obs[i], t), w);
      if (d <= bestD) { best = { kind: 'obstacle', i: i, p: this.setup.anchors[i] }; bestD = d; }
    }
    return best;
  };
  Playground.prototype.eventWorld = function (ev) {
    var r = this.view.canvas.getBoundingClientRect();
    return this.view.world(ev.clientX - r.left, ev.clientY - r.top);
  };
  Playground.prototype.pointerDown = function (ev) {
    var w = this.eventWorld(ev), h = this.hit(w);
    if (!h) return;
    ev.preventDefault();
    this.view.canvas.setPointerCapture(ev.pointerId);
    this.drag = { h: h, from: w, anchor: h.p.slice() };
    this.view.canvas.style.cursor = 'grabbing';
  };
  Playground.prototype.pointerMove = function (ev) {
    var w = this.eventWorld(ev);
    if (!this.drag) {
      var h = this.hit(w);
      this.view.canvas.style.cursor = h ? 'grab' : 'default';
      var hv = h ? h.kind + (h.i != null ? h.i : '') : null;
      if (hv !== this.hover) { this.hover = hv; this.dirty = true; }
      return;
    }
    var d = this.drag, dx = w[0] - d.from[0], dy = w[1] - d.from[1];
    var x = Number((d.anchor[0] + dx).toFixed(3)), y = Number((d.anchor[1] + dy).toFixed(3));
    var i0 = this.scenario.robot.initial;
    if (d.h.kind === 'obstacle') this.pending = { kind: 'obstacle', i: d.h.i, x: x, y: y };
    else if (d.h.kind === 'ref') this.pending = { kind: 'ref', i: d.h.i, x: x, y: y };
    else if (d.h.kind === 'start') this.pending = { kind: 'start', x: x, y: y, heading: i0.heading_deg };
    else if (d.h.kind === 'heading') {
      var a = Math.atan2(w[1] - i0.y, w[0] - i0.x) * 180 / Math.PI;
      this.pending = { kind: 'start', x: i0.x, y: i0.y, heading: Math.round(a * 10) / 10 };
    }
  };
  Playground.prototype.pointerUp = function (ev) {
    if (!this.drag) return;
    this.drag = null;
    this.view.canvas.style.cursor = 'default';
    try { this.view.canvas.releasePointerCapture(ev.pointerId); } catch (ignored) { /* already released */ }
  };

  // ------------------------------------------------------------- drawing
  /** Time of the last row kept, s. */
  Playground.prototype.time = function () { return this.n > 0 ? this.data[(this.n - 1) * this.R] : 0; };

  Playground.prototype.col = function (name) {
    var c = COL[name], R = this.R, d = this.data;
    return function (i) { return d[i * R + c]; };
  };

  Playground.prototype.draw = function () {
    this.dirty = false;
    var v = this.view, ctx = v.context(), s = this.scenario, n = this.n, R = this.R, d = this.data;
    ctx.clearRect(0, 0, v.w, v.h);
    WmrView.drawGrid(ctx, v);
    var last = this.e.last(), t = n > 0 ? last[COL.t] : 0;
    var hi = this.drag && this.drag.h.kind === 'obstacle' ? this.drag.h.i : (this.hover && this.hover.indexOf('obstacle') === 0 ? Number(this.hover.slice(8)) : -1);
    WmrView.drawObstacles(ctx, v, s, t, hi);
    var rp = this.setup.reference_path;
    WmrView.drawPolyline(ctx, v, rp.map(function (p) { return p[0]; }), rp.map(function (p) { return p[1]; }), 0, rp.length,
      { color: WmrView.COLORS.reference, width: 1.5, dash: [6, 5] });
    if (s.sensors && s.sensors.lidar) this.drawPerception(ctx, v);
    var xs = new Array(n), ys = new Array(n);
    for (var i = 0; i < n; i++) { xs[i] = d[i * R + COL.x]; ys[i] = d[i * R + COL.y]; }
    WmrView.drawPolyline(ctx, v, xs, ys, 0, n, { color: WmrView.COLORS.trail, width: 2 });
    // handles: waypoints, the start pose and its heading
    var self = this;
    this.setup.reference_points.forEach(function (p, k) {
      var q = v.px(p);
      ctx.fillStyle = self.hover === 'ref' + k ? '#202124' : '#fff';
      ctx.strokeStyle = '#5f6368'; ctx.lineWidth = 1.5;
      ctx.fillRect(q[0] - 5, q[1] - 5, 10, 10); ctx.strokeRect(q[0] - 5, q[1] - 5, 10, 10);
    });
    var i0 = s.robot.initial, hs = this.handles();
    WmrView.drawRobot(ctx, v, i0.x, i0.y, i0.heading_deg * Math.PI / 180, s.robot.footprint_radius, s.robot.half_track, true);
    var hq = v.px(hs[0].p), sq = v.px(hs[1].p);
    ctx.strokeStyle = '#9aa0a6'; ctx.lineWidth = 1; ctx.setLineDash([2, 3]);
    ctx.beginPath(); ctx.moveTo(sq[0], sq[1]); ctx.lineTo(hq[0], hq[1]); ctx.stroke(); ctx.setLineDash([]);
    ctx.beginPath(); ctx.arc(hq[0], hq[1], 5, 0, 2 * Math.PI);
    ctx.fillStyle = this.hover === 'heading' ? '#202124' : '#fff'; ctx.fill(); ctx.strokeStyle = '#5f6368'; ctx.stroke();
    if (n > 0) {
      WmrView.drawMarker(ctx, v, [last[COL.x_ref], last[COL.y_ref]], '#5f6368', 5, false);
      WmrView.drawRobot(ctx, v, last[COL.x], last[COL.y], last[COL.theta], s.robot.footprint_radius, s.robot.half_track, false);
    }
    this.drawPlots(n, t);
    this.readout(last, n, t);
  };

  /** The latest scan's beams (rays to their hits, and the hits), the controller's local map
   * (its stored points, one cell each) and its planned path, as wmr_perception gives them. */
  Playground.prototype.drawPerception = function (ctx, v) {
    var pc = this.e.json('wmr_perception');
    this.perception = pc;
    var sc = pc.scan;
    if (sc) {
      var o = v.px(sc.origin);
      ctx.save();
      ctx.strokeStyle = PERCEPTION.ray; ctx.lineWidth = 1;
      ctx.beginPath();
      sc.hits.forEach(function (h) { var q = v.px(h); ctx.moveTo(o[0], o[1]); ctx.lineTo(q[0], q[1]); });
      ctx.stroke();
      ctx.restore();
    }
    if (pc.map) {
      // opaque whole-pixel squares: the colour is exact on the canvas
      var c = Math.max(3, Math.ceil(pc.map.cell * v.s));
      ctx.fillStyle = PERCEPTION.map;
      pc.map.points.forEach(function (p) {
        var q = v.px(p);
        ctx.fillRect(Math.round(q[0] - c / 2), Math.round(q[1] - c / 2), c, c);
      });
    }
    if (pc.path.length > 1) {
      WmrView.drawPolyline(ctx, v, pc.path.map(function (p) { return p[0]; }), pc.path.map(function (p) { return p[1]; }),
        0, pc.path.length, { color: PERCEPTION.plan, width: 2 });
    }
    if (sc) {
      ctx.fillStyle = PERCEPTION.hit;
      sc.hits.forEach(function (h) { var q = v.px(h); ctx.fillRect(Math.round(q[0]) - 1, Math.round(q[1]) - 1, 2, 2); });
    }
  };

  Playground.prototype.drawPlots = function (n, t) {
    var T = this.scenario.simulation.duration, tt = this.col('t');
    var noEso = this.scenario.controller.law !== 'eso' && this.scenario.controller.law !== 'ladrc';
    var common = function (o) { o.t0 = 0; o.t1 = T; o.n = n; o.t = tt; o.cursor = n > 0 ? t : null; return o; };
    WmrView.plot(this.plots[0], common({ title: 'tracking errors', unit: 'm, rad', series: [
      { label: 'e_x', color: '#0072b2', y: this.col('e_x') },
      { label: 'e_y', color: '#d55e00', y: this.col('e_y') },
      { label: 'e_\u03b8', color: '#009e73', y: this.col('e_theta') }] }));
    WmrView.plot(this.plots[1], common({ title: 'wheel torques', unit: 'N m', series: [
      { label: '\u03c4_r', color: '#0072b2', y: this.col('tau_r') },
      { label: '\u03c4_l', color: '#d55e00', y: this.col('tau_l') }] }));
    WmrView.plot(this.plots[2], common({ title: 'lumped disturbance, forward', unit: 'm/s\u00b2', note: noEso ? 'this law has no observer' : '', series: [
      { label: 'true', color: '#202124', y: this.col('f_v') },
      { label: 'ESO', color: '#d55e00', dash: [5, 3], y: this.col('eso_f_v') }] }));
    WmrView.plot(this.plots[3], common({ title: 'lumped disturbance, turning', unit: 'rad/s\u00b2', note: noEso ? 'this law has no observer' : '', series: [
      { label: 'true', color: '#202124', y: this.col('f_omega') },
      { label: 'ESO', color: '#d55e00', dash: [5, 3], y: this.col('eso_f_omega') }] }));
  };

  Playground.prototype.readout = function (last, n, t) {
    var f = WmrView.fmt, st = this.e.x.wmr_status();
    var state = st === 1 ? 'finished' : st === 2 ? 'DIVERGED' : this.playing ? 'running' : 'paused';
    $('time').textContent = 't = ' + t.toFixed(2) + ' / ' + f(this.scenario.simulation.duration) + ' s \u00b7 ' + state;
    if (n === 0) { $('state').textContent = 'press Play (space) or Step (s)'; return; }
    $('state').textContent = 'x ' + f(last[COL.x]) + ' m, y ' + f(last[COL.y]) + ' m, \u03b8 ' + f(last[COL.theta]) +
      ' rad, v ' + f(last[COL.v]) + ' m/s, clearance ' + f(last[COL.clearance]) + ' m';
    var now = performance.now();
    if (!this.playing || now - this.summaryAt > 250 || st !== 0) {
      this.summaryAt = now;
      var sm = this.e.json('wmr_summary');
      var flags = [];
      if (sm.collided) flags.push('COLLIDED');
      if (sm.avoidance_violated) flags.push('avoidance region entered');
      if (st === 2) flags.push(this.e.text('wmr_reason'));
      $('metrics').textContent = 'min clearance ' + f(num(sm.min_clearance)) + ' m \u00b7 max |e_xy| ' + f(sm.max_e_xy) +
        ' m \u00b7 max |\u03c4| ' + f(sm.max_abs_tau) + ' N m' + (flags.length ? ' \u00b7 ' + flags.join(', ') : '');
      $('metrics').className = flags.length ? 'bad' : '';
    }
  };

  // ------------------------------------------------------------- start
  var hash = location.hash || '';
  try { hash = decodeURIComponent(hash); } catch (ignored) { /* keep it as written */ }
  var test = /^#test=(.*)$/.exec(hash);
  if (test) document.body.classList.add('test-mode');
  boot().then(function (engine) {
    if (test) { runTest(engine, test[1]); return; }
    window.wmrPlayground = new Playground(engine);
    document.body.classList.add('ready');
  }).catch(function (err) {
    var out = $('wmr-test-result');
    out.textContent = JSON.stringify({ error: String(err && err.message || err) });
    out.hidden = false;
    $('message').textContent = 'cannot start the simulator: ' + String(err && err.message || err);
    $('message').className = 'bad';
  });
})();
