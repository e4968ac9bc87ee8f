// wmr view: draws a wmr world (obstacles with their avoidance and detection regions, the
// reference, the robot) and time plots on 2-D canvases. Shared by the report's replay and the
// browser playground; hand-written, no dependencies. Input is the scenario in its serde form
// (as in summary.json) and plain arrays of numbers.
'use strict';
var WmrView = (function () {
  var COLORS = {
    detection: 'rgba(0, 114, 178, 0.10)',
    detectionEdge: 'rgba(0, 114, 178, 0.45)',
    avoidance: 'rgba(213, 94, 0, 0.22)',
    avoidanceEdge: 'rgba(213, 94, 0, 0.7)',
    body: '#4a4a4a',
    reference: '#7a7a7a',
    trail: '#0072b2',
    robot: '#0072b2',
    grid: '#e6e8eb',
    axis: '#9aa0a6',
    text: '#3c4043',
  };

  /** Obstacle i's geometry at time t: {type:'circle', c, r} | {type:'poly', pts} | {type:'seg', a, b, half}. */
  function shape(o, t) {
    var v = o.velocity || [0, 0];
    var dx = v[0] * (t || 0), dy = v[1] * (t || 0);
    var mv = function (p) { return [p[0] + dx, p[1] + dy]; };
    if (o.kind === 'circle') return { type: 'circle', c: mv(o.center), r: o.radius };
    if (o.kind === 'polygon') return { type: 'poly', pts: o.vertices.map(mv) };
    if (o.kind === 'rectangle') {
      var a = (o.rotation_deg || 0) * Math.PI / 180, c = Math.cos(a), s = Math.sin(a);
      var w = o.size[0] / 2, h = o.size[1] / 2;
      var corners = [[-w, -h], [w, -h], [w, h], [-w, h]];
      return {
        type: 'poly',
        pts: corners.map(function (p) { return mv([o.center[0] + c * p[0] - s * p[1], o.center[1] + s * p[0] + c * p[1]]); }),
      };
    }
    if (o.kind === 'segment') return { type: 'seg', a: mv(o.start), b: mv(o.end), half: (o.thickness || 0) / 2 };
    return null;
  }

  /** (d_s, d_d) of an obstacle, falling back to the scenario's [avoidance]. */
  function radii(o, scenario) {
    var a = scenario.avoidance || { safe_distance: 0.3, detection_distance: 0.6 };
    return [o.safe_distance != null ? o.safe_distance : a.safe_distance,
      o.detection_distance != null ? o.detection_distance : a.detection_distance];
  }

  function segDist(p, a, b) {
    var vx = b[0] - a[0], vy = b[1] - a[1], wx = p[0] - a[0], wy = p[1] - a[1];
    var L = vx * vx + vy * vy, u = L > 0 ? Math.max(0, Math.min(1, (wx * vx + wy * vy) / L)) : 0;
    return Math.hypot(wx - u * vx, wy - u * vy);
  }

  /** Distance from point p to a shape's surface (negative inside a circle; 0 inside a polygon). */
  function distance(sh, p) {
    if (!sh) return Infinity;
    if (sh.type === 'circle') return Math.hypot(p[0] - sh.c[0], p[1] - sh.c[1]) - sh.r;
    if (sh.type === 'seg') return segDist(p, sh.a, sh.b) - sh.half;
    var pts = sh.pts, n = pts.length, inside = true, best = Infinity, sign = 0;
    for (var i = 0; i < n; i++) {
      var a = pts[i], b = pts[(i + 1) % n];
      var cr = (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]);
      if (cr !== 0) {
        if (sign === 0) sign = Math.sign(cr);
        else if (Math.sign(cr) !== sign) inside = false;
      }
      best = Math.min(best, segDist(p, a, b));
    }
    return inside ? 0 : best;
  }

  /** A world-to-canvas mapping (CSS pixels, y up) that fits a box. */
  function View(canvas) {
    this.canvas = canvas;
    this.box = { x0: -1, x1: 1, y0: -1, y1: 1 };
    this.resize();
  }
  View.prototype.resize = function () {
    var c = this.canvas, dpr = window.devicePixelRatio || 1;
    var w = Math.max(50, c.clientWidth), h = Math.max(50, c.clientHeight);
    if (c.width !== Math.round(w * dpr) || c.height !== Math.round(h * dpr)) {
      c.width = Math.round(w * dpr);
      c.height = Math.round(h * dpr);
    }
    this.w = w;
    this.h = h;
    this.dpr = dpr;
    this.fit(this.box);
  };
  View.prototype.fit = function (box) {
    this.box = box;
    var pad = 28;
    var sx = (this.w - 2 * pad) / Math.max(1e-9, box.x1 - box.x0);
    var sy = (this.h - 2 * pad) / Math.max(1e-9, box.y1 - box.y0);
    this.s = Math.max(1e-6, Math.min(sx, sy));
    this.ox = this.w / 2 - this.s * (box.x0 + box.x1) / 2;
    this.oy = this.h / 2 + this.s * (box.y0 + box.y1) / 2;
  };
  /** Fit `box`, first giving the canvas the height (CSS px, within [minH, maxH]) that suits
   * the box's aspect at the canvas's width. */
  View.prototype.fitHeight = function (box, minH, maxH) {
    var w = Math.max(50, this.canvas.clientWidth), pad = 56;
    var want = (w - pad) * (box.y1 - box.y0) / Math.max(1e-9, box.x1 - box.x0) + pad;
    this.canvas.style.height = Math.round(Math.max(minH, Math.min(maxH, want))) + 'px';
    this.box = box;
    this.resize();
  };
  View.prototype.px = function (p) { return [this.ox + this.s * p[0], this.oy - this.s * p[1]]; };
  View.prototype.world = function (x, y) { return [(x - this.ox) / this.s, (this.oy - y) / this.s]; };
  View.prototype.context = function () {
    var ctx = this.canvas.getContext('2d');
    ctx.setTransform(this.dpr, 0, 0, this.dpr, 0, 0);
    return ctx;
  };

  /** The box that holds the world of a scenario over [0, T] plus extra points. */
  function bounds(scenario, points) {
    var b = { x0: Infinity, x1: -Infinity, y0: Infinity, y1: -Infinity };
    var add = function (p, r) {
      if (!p || !isFinite(p[0]) || !isFinite(p[1])) return;
      r = r || 0;
      b.x0 = Math.min(b.x0, p[0] - r); b.x1 = Math.max(b.x1, p[0] + r);
      b.y0 = Math.min(b.y0, p[1] - r); b.y1 = Math.max(b.y1, p[1] + r);
    };
    (points || []).forEach(function (p) { add(p, 0); });
    var T = (scenario.simulation && scenario.simulation.duration) || 0;
    (scenario.obstacles || []).forEach(function (o) {
      var rd = radii(o, scenario)[1];
      [0, T].forEach(function (t) {
        var sh = shape(o, t);
        if (!sh) return;
        if (sh.type === 'circle') add(sh.c, sh.r + rd);
        else if (sh.type === 'seg') { add(sh.a, sh.half + rd); add(sh.b, sh.half + rd); }
        else sh.pts.forEach(function (p) { add(p, rd); });
      });
    });
    var i = scenario.robot && scenario.robot.initial;
    if (i) add([i.x, i.y], (scenario.robot.footprint_radius || 0.25) * 2);
    if (!isFinite(b.x0)) b = { x0: -1, x1: 1, y0: -1, y1: 1 };
    var m = 0.04 * Math.max(b.x1 - b.x0, b.y1 - b.y0, 1);
    return { x0: b.x0 - m, x1: b.x1 + m, y0: b.y0 - m, y1: b.y1 + m };
  }

  /** Path of a shape grown by d (the Minkowski sum with a disc of radius d), in pixels. */
  function grownPath(ctx, view, sh, d) {
    ctx.beginPath();
    if (sh.type === 'circle') {
      var c = view.px(sh.c);
      ctx.arc(c[0], c[1], Math.max(0, (sh.r + d) * view.s), 0, 2 * Math.PI);
      return;
    }
    var pts = sh.type === 'seg' ? [sh.a, sh.b] : sh.pts;
    var r = (d + (sh.type === 'seg' ? sh.half : 0)) * view.s;
    var q = pts.map(function (p) { return view.px(p); });
    var n = q.length, area = 0;
    for (var i = 0; i < n; i++) area += q[i][0] * q[(i + 1) % n][1] - q[(i + 1) % n][0] * q[i][1];
    if (area < 0) q.reverse();
    if (r <= 0) {
      q.forEach(function (p, k) { if (k === 0) ctx.moveTo(p[0], p[1]); else ctx.lineTo(p[0], p[1]); });
      ctx.closePath();
      return;
    }
    for (var k = 0; k < n; k++) {
      var p = q[(k + n - 1) % n], v = q[k], nx = q[(k + 1) % n];
      // in y-down pixels with the vertices in clockwise order (positive shoelace sum), the
      // outward normal of an edge (dx, dy) is (dy, -dx); the corner's arc runs clockwise
      // (increasing canvas angle) from the incoming edge's normal to the outgoing one's
      var a0 = Math.atan2(-(v[0] - p[0]), v[1] - p[1]);
      var a1 = Math.atan2(-(nx[0] - v[0]), nx[1] - v[1]);
      if (a1 < a0) a1 += 2 * Math.PI;
      ctx.arc(v[0], v[1], r, a0, a1, false);
    }
    ctx.closePath();
  }

  function niceStep(span, target) {
    var raw = span / Math.max(1, target), p = Math.pow(10, Math.floor(Math.log10(raw)));
    var m = raw / p;
    return (m < 1.5 ? 1 : m < 3.5 ? 2 : m < 7.5 ? 5 : 10) * p;
  }

  function fmt(x) {
    if (!isFinite(x)) return String(x);
    var a = Math.abs(x);
    if (a !== 0 && (a < 1e-3 || a >= 1e5)) return x.toExponential(2);
    return String(Math.round(x * 1000) / 1000);
  }

  /** Light metre grid with labels. */
  function drawGrid(ctx, view) {
    var tl = view.world(0, 0), br = view.world(view.w, view.h);
    var step = niceStep(Math.max(br[0] - tl[0], tl[1] - br[1]), 8);
    ctx.save();
    ctx.strokeStyle = COLORS.grid;
    ctx.lineWidth = 1;
    ctx.fillStyle = COLORS.axis;
    ctx.font = '11px system-ui, sans-serif';
    for (var x = Math.ceil(tl[0] / step) * step; x <= br[0]; x += step) {
      var px = view.px([x, 0])[0];
      ctx.beginPath(); ctx.moveTo(px, 0); ctx.lineTo(px, view.h); ctx.stroke();
      ctx.fillText(fmt(x), px + 2, view.h - 4);
    }
    for (var y = Math.ceil(br[1] / step) * step; y <= tl[1]; y += step) {
      var py = view.px([0, y])[1];
      ctx.beginPath(); ctx.moveTo(0, py); ctx.lineTo(view.w, py); ctx.stroke();
      ctx.fillText(fmt(y), 3, py - 3);
    }
    ctx.fillText('m', view.w - 12, 12);
    ctx.restore();
  }

  /** Every obstacle at time t: detection region, avoidance region, body. `highlight`: index. */
  function drawObstacles(ctx, view, scenario, t, highlight) {
    var obs = scenario.obstacles || [];
    var shapes = obs.map(function (o) { return shape(o, t); });
    ctx.save();
    obs.forEach(function (o, i) {
      var sh = shapes[i];
      if (!sh) return;
      var r = radii(o, scenario);
      grownPath(ctx, view, sh, r[1]);
      ctx.fillStyle = COLORS.detection; ctx.fill();
      ctx.setLineDash([4, 4]); ctx.strokeStyle = COLORS.detectionEdge; ctx.lineWidth = 1; ctx.stroke();
      ctx.setLineDash([]);
    });
    obs.forEach(function (o, i) {
      var sh = shapes[i];
      if (!sh) return;
      var r = radii(o, scenario);
      grownPath(ctx, view, sh, r[0]);
      ctx.fillStyle = COLORS.avoidance; ctx.fill();
      ctx.strokeStyle = COLORS.avoidanceEdge; ctx.lineWidth = 1; ctx.stroke();
    });
    obs.forEach(function (o, i) {
      var sh = shapes[i];
      if (!sh) return;
      grownPath(ctx, view, sh, 0);
      ctx.fillStyle = i === highlight ? '#202124' : COLORS.body; ctx.fill();
      if (sh.type === 'seg' && sh.half * view.s < 1.5) {
        var a = view.px(sh.a), b = view.px(sh.b);
        ctx.beginPath(); ctx.moveTo(a[0], a[1]); ctx.lineTo(b[0], b[1]);
        ctx.strokeStyle = COLORS.body; ctx.lineWidth = 3; ctx.stroke();
      }
      if (sh.type === 'circle' && sh.r * view.s < 2) {
        var c = view.px(sh.c);
        ctx.beginPath(); ctx.arc(c[0], c[1], 3, 0, 2 * Math.PI); ctx.fill();
      }
    });
    ctx.restore();
  }

  /** A polyline through xs[i], ys[i] for i in [from, to). */
  function drawPolyline(ctx, view, xs, ys, from, to, style) {
    if (to - from < 2) return;
    ctx.save();
    ctx.strokeStyle = style.color;
    ctx.lineWidth = style.width || 2;
    ctx.setLineDash(style.dash || []);
    ctx.lineJoin = 'round';
    ctx.beginPath();
    var started = false;
    for (var i = from; i < to; i++) {
      var x = xs[i], y = ys[i];
      if (!isFinite(x) || !isFinite(y)) { started = false; continue; }
      var p = view.px([x, y]);
      if (started) ctx.lineTo(p[0], p[1]); else { ctx.moveTo(p[0], p[1]); started = true; }
    }
    ctx.stroke();
    ctx.restore();
  }

  /** The robot: footprint, axle with wheels, heading (nose) arrow. */
  function drawRobot(ctx, view, x, y, theta, footprint, halfTrack, ghost) {
    if (!isFinite(x) || !isFinite(y) || !isFinite(theta)) return;
    var c = view.px([x, y]), r = footprint * view.s, b = halfTrack * view.s;
    var ux = Math.cos(theta), uy = -Math.sin(theta);
    ctx.save();
    ctx.globalAlpha = ghost ? 0.45 : 1;
    ctx.beginPath(); ctx.arc(c[0], c[1], r, 0, 2 * Math.PI);
    ctx.fillStyle = 'rgba(0, 114, 178, 0.16)'; ctx.fill();
    ctx.strokeStyle = COLORS.robot; ctx.lineWidth = 1.5; ctx.setLineDash(ghost ? [3, 3] : []); ctx.stroke();
    ctx.setLineDash([]);
    // wheels: short thick bars at +-b across the heading
    ctx.strokeStyle = '#202124'; ctx.lineWidth = Math.max(2, 0.04 * view.s);
    [-1, 1].forEach(function (side) {
      var wx = c[0] - side * uy * b, wy = c[1] + side * ux * b, L = Math.max(3, 0.05 * view.s);
      ctx.beginPath(); ctx.moveTo(wx - ux * L, wy - uy * L); ctx.lineTo(wx + ux * L, wy + uy * L); ctx.stroke();
    });
    // heading arrow to the rim
    var tip = [c[0] + ux * r, c[1] + uy * r];
    ctx.strokeStyle = COLORS.robot; ctx.lineWidth = 2;
    ctx.beginPath(); ctx.moveTo(c[0], c[1]); ctx.lineTo(tip[0], tip[1]); ctx.stroke();
    var h = Math.max(5, 0.3 * r);
    ctx.beginPath();
    ctx.moveTo(tip[0], tip[1]);
    ctx.lineTo(tip[0] - ux * h - uy * h * 0.6, tip[1] - uy * h + ux * h * 0.6);
    ctx.lineTo(tip[0] - ux * h + uy * h * 0.6, tip[1] - uy * h - ux * h * 0.6);
    ctx.closePath(); ctx.fillStyle = COLORS.robot; ctx.fill();
    ctx.beginPath(); ctx.arc(c[0], c[1], 2.5, 0, 2 * Math.PI); ctx.fillStyle = '#202124'; ctx.fill();
    ctx.restore();
  }

  /** A dot (the reference's current point). */
  function drawMarker(ctx, view, p, color, radius, filled) {
    if (!p || !isFinite(p[0]) || !isFinite(p[1])) return;
    var c = view.px(p);
    ctx.save();
    ctx.beginPath(); ctx.arc(c[0], c[1], radius || 5, 0, 2 * Math.PI);
    ctx.lineWidth = 2; ctx.strokeStyle = color;
    if (filled) { ctx.fillStyle = color; ctx.fill(); } else ctx.stroke();
    ctx.restore();
  }

  /** The width of a legend. */
  function legendWidth(ctx, items) {
    ctx.save();
    ctx.font = '11px system-ui, sans-serif';
    var w = items.reduce(function (a, it) { return a + ctx.measureText(it.label).width + 26; }, 0);
    ctx.restore();
    return w;
  }

  /** A legend ending at x (right-aligned), centred on y; `box`: on a white background. */
  function legend(ctx, x, y, items, box) {
    ctx.save();
    ctx.font = '11px system-ui, sans-serif';
    ctx.textBaseline = 'middle';
    var widths = items.map(function (it) { return ctx.measureText(it.label).width + 26; });
    var total = widths.reduce(function (a, b) { return a + b; }, 0), cx = x - total;
    if (box) {
      ctx.fillStyle = 'rgba(255, 255, 255, 0.85)';
      ctx.fillRect(cx - 4, y - 8, total + 4, 16);
    }
    items.forEach(function (it, i) {
      ctx.strokeStyle = it.color; ctx.lineWidth = 2; ctx.setLineDash(it.dash || []);
      ctx.beginPath(); ctx.moveTo(cx, y); ctx.lineTo(cx + 16, y); ctx.stroke();
      ctx.setLineDash([]);
      ctx.fillStyle = COLORS.text; ctx.fillText(it.label, cx + 19, y);
      cx += widths[i];
    });
    ctx.restore();
  }

  /**
   * A time plot on its own canvas. opts: {title, unit, t0, t1, n, t: (i) => time,
   * series: [{label, color, dash, y: (i) => value}], cursor: time or null, note}.
   * Returns the plot area {x, w} so that a click can be mapped back to a time.
   */
  function plot(canvas, opts) {
    var dpr = window.devicePixelRatio || 1;
    var W = Math.max(50, canvas.clientWidth), H = Math.max(40, canvas.clientHeight);
    if (canvas.width !== Math.round(W * dpr) || canvas.height !== Math.round(H * dpr)) {
      canvas.width = Math.round(W * dpr); canvas.height = Math.round(H * dpr);
    }
    var ctx = canvas.getContext('2d');
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    ctx.clearRect(0, 0, W, H);
    var L = 46, R = 14, T = 22, B = 18, pw = W - L - R, ph = H - T - B;
    var n = opts.n, lo = Infinity, hi = -Infinity;
    opts.series.forEach(function (s) {
      for (var i = 0; i < n; i++) {
        var v = s.y(i);
        if (isFinite(v)) { if (v < lo) lo = v; if (v > hi) hi = v; }
      }
    });
    if (!isFinite(lo)) { lo = -1; hi = 1; }
    if (hi - lo < 1e-9) { lo -= 0.5; hi += 0.5; }
    var pad = 0.06 * (hi - lo); lo -= pad; hi += pad;
    var t0 = opts.t0, t1 = opts.t1 > opts.t0 ? opts.t1 : opts.t0 + 1;
    var X = function (t) { return L + (t - t0) / (t1 - t0) * pw; };
    var Y = function (v) { return T + (hi - v) / (hi - lo) * ph; };
    ctx.font = '11px system-ui, sans-serif';
    ctx.fillStyle = COLORS.text;
    ctx.textBaseline = 'alphabetic';
    ctx.fillText(opts.title + (opts.unit ? ' (' + opts.unit + ')' : ''), L, 14);
    // axes and grid
    ctx.strokeStyle = COLORS.grid; ctx.lineWidth = 1;
    var ys = niceStep(hi - lo, 4);
    ctx.fillStyle = COLORS.axis;
    ctx.textAlign = 'right';
    for (var v = Math.ceil(lo / ys) * ys; v <= hi; v += ys) {
      var yy = Y(v);
      ctx.beginPath(); ctx.moveTo(L, yy); ctx.lineTo(L + pw, yy); ctx.stroke();
      ctx.fillText(fmt(Math.abs(v) < ys * 1e-6 ? 0 : v), L - 4, yy + 4);
    }
    ctx.textAlign = 'center';
    var ts = niceStep(t1 - t0, 6);
    for (var t = Math.ceil(t0 / ts) * ts; t <= t1 + 1e-9; t += ts) {
      var xx = X(t);
      ctx.beginPath(); ctx.moveTo(xx, T); ctx.lineTo(xx, T + ph); ctx.stroke();
      ctx.textAlign = xx + 12 > W ? 'right' : 'center';
      ctx.fillText(fmt(t), Math.min(xx, W - 1), H - 5);
    }
    ctx.textAlign = 'left';
    ctx.strokeStyle = COLORS.axis;
    ctx.strokeRect(L, T, pw, ph);
    // series, min/max per pixel column so that no spike is lost
    ctx.save();
    ctx.beginPath(); ctx.rect(L, T, pw, ph); ctx.clip();
    opts.series.forEach(function (s) {
      ctx.strokeStyle = s.color; ctx.lineWidth = s.width || 1.5; ctx.setLineDash(s.dash || []);
      ctx.beginPath();
      var col = null, mn = 0, mx = 0, first = 0, last = 0, started = false;
      var flush = function () {
        if (col === null) return;
        var x = col + 0.5;
        if (!started) { ctx.moveTo(x, Y(first)); started = true; } else ctx.lineTo(x, Y(first));
        if (mx !== mn) { ctx.lineTo(x, Y(mn)); ctx.lineTo(x, Y(mx)); }
        ctx.lineTo(x, Y(last));
      };
      for (var i = 0; i < n; i++) {
        var v = s.y(i);
        if (!isFinite(v)) continue;
        var c = Math.floor(X(opts.t(i)));
        if (c !== col) {
          flush();
          col = c; mn = mx = first = last = v;
        } else {
          if (v < mn) mn = v;
          if (v > mx) mx = v;
          last = v;
        }
      }
      flush();
      ctx.stroke();
    });
    ctx.restore();
    ctx.setLineDash([]);
    if (opts.cursor != null && isFinite(opts.cursor)) {
      var cx = X(opts.cursor);
      ctx.strokeStyle = '#d93025'; ctx.lineWidth = 1.5;
      ctx.beginPath(); ctx.moveTo(cx, T); ctx.lineTo(cx, T + ph); ctx.stroke();
    }
    // the legend beside the title, or inside the plot's top-right corner when they would meet
    ctx.font = '11px system-ui, sans-serif';
    var titleW = ctx.measureText(opts.title + (opts.unit ? ' (' + opts.unit + ')' : '')).width;
    var lw = legendWidth(ctx, opts.series);
    if (L + titleW + 12 < W - R - lw) legend(ctx, W - R, 11, opts.series, false);
    else legend(ctx, W - R - 2, T + 10, opts.series, true);
    if (opts.note) {
      ctx.fillStyle = COLORS.axis; ctx.fillText(opts.note, L + 6, T + 14);
    }
    return { x: L, w: pw, t0: t0, t1: t1 };
  }

  /** The time under a pointer event on a plot drawn by `plot` (area as it returned). */
  function plotTime(canvas, area, ev) {
    var r = canvas.getBoundingClientRect();
    var u = (ev.clientX - r.left - area.x) / area.w;
    return area.t0 + Math.max(0, Math.min(1, u)) * (area.t1 - area.t0);
  }

  return {
    COLORS: COLORS, shape: shape, radii: radii, distance: distance, View: View, bounds: bounds,
    drawGrid: drawGrid, drawObstacles: drawObstacles, drawPolyline: drawPolyline, drawRobot: drawRobot,
    drawMarker: drawMarker, plot: plot, plotTime: plotTime, fmt: fmt,
  };
})();
