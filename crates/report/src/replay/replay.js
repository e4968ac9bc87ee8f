// wmr report replay: plays the logged run back on a canvas, with a time scrubber linked to a
// marker on the plots. Data: #wmr-replay-data (the scenario and the rows, column arrays).
'use strict';
(function () {
  var $ = function (id) { return document.getElementById(id); };
  var data = JSON.parse($('wmr-replay-data').textContent);
  var s = data.scenario, r = data.rows, n = r.t.length;
  if (!n) return;
  var t0 = r.t[0], t1 = r.t[n - 1];
  var view = new WmrView.View($('wmr-replay-world'));
  var refPts = r.x_ref.map(function (x, i) { return [x, r.y_ref[i]]; });
  var pathPts = r.x.map(function (x, i) { return [x, r.y[i]]; });
  var plots = ['wmr-replay-errors', 'wmr-replay-torques', 'wmr-replay-f-v', 'wmr-replay-f-omega'].map($);
  var areas = [];
  var frame = n - 1, playing = false, last = null, clock = t1;
  var slider = $('wmr-replay-time'), play = $('wmr-replay-play'), speed = $('wmr-replay-speed');
  var noEso = s.controller && s.controller.law !== 'eso' && s.controller.law !== 'ladrc';

  function fit() {
    view.fitHeight(WmrView.bounds(s, refPts.concat(pathPts)), 240, 520);
  }

  /** The last frame at or before time t (binary search). */
  function frameAt(t) {
    var lo = 0, hi = n - 1;
    while (lo < hi) {
      var mid = (lo + hi + 1) >> 1;
      if (r.t[mid] <= t) lo = mid; else hi = mid - 1;
    }
    return lo;
  }

  function col(name) { var a = r[name]; return function (i) { return a[i] == null ? NaN : a[i]; }; }
  var tt = col('t');

  function draw() {
    var ctx = view.context(), t = r.t[frame];
    ctx.clearRect(0, 0, view.w, view.h);
    WmrView.drawGrid(ctx, view);
    WmrView.drawObstacles(ctx, view, s, t, -1);
    WmrView.drawPolyline(ctx, view, r.x_ref, r.y_ref, 0, n, { color: WmrView.COLORS.reference, width: 1.5, dash: [6, 5] });
    WmrView.drawPolyline(ctx, view, r.x, r.y, 0, n, { color: 'rgba(0, 114, 178, 0.22)', width: 2 });
    WmrView.drawPolyline(ctx, view, r.x, r.y, 0, frame + 1, { color: WmrView.COLORS.trail, width: 2 });
    WmrView.drawMarker(ctx, view, [r.x_ref[frame], r.y_ref[frame]], '#5f6368', 5, false);
    WmrView.drawRobot(ctx, view, r.x[frame], r.y[frame], r.theta[frame], s.robot.footprint_radius, s.robot.half_track, false);
    var common = function (o) { o.t0 = t0; o.t1 = t1; o.n = n; o.t = tt; o.cursor = t; return o; };
    areas = [
      WmrView.plot(plots[0], common({ title: 'tracking errors', unit: 'm, rad', series: [
        { label: 'e_x', color: '#0072b2', y: col('e_x') },
        { label: 'e_y', color: '#d55e00', y: col('e_y') },
        { label: 'e_\u03b8', color: '#009e73', y: col('e_theta') }] })),
      WmrView.plot(plots[1], common({ title: 'wheel torques', unit: 'N m', series: [
        { label: '\u03c4_r', color: '#0072b2', y: col('tau_r') },
        { label: '\u03c4_l', color: '#d55e00', y: col('tau_l') }] })),
      WmrView.plot(plots[2], common({ title: 'lumped disturbance, forward', unit: 'm/s\u00b2', note: noEso ? 'this law has no observer' : '', series: [
        { label: 'true', color: '#202124', y: col('f_v') },
        { label: 'ESO', color: '#d55e00', dash: [5, 3], y: col('eso_f_v') }] })),
      WmrView.plot(plots[3], common({ title: 'lumped disturbance, turning', unit: 'rad/s\u00b2', note: noEso ? 'this law has no observer' : '', series: [
        { label: 'true', color: '#202124', y: col('f_omega') },
        { label: 'ESO', color: '#d55e00', dash: [5, 3], y: col('eso_f_omega') }] })),
    ];
    var f = WmrView.fmt;
    $('wmr-replay-label').textContent = 't = ' + t.toFixed(2) + ' s \u00b7 clearance ' + f(r.clearance[frame] == null ? NaN : r.clearance[frame]) + ' m';
    slider.value = String(Math.round(1000 * (t1 > t0 ? (t - t0) / (t1 - t0) : 1)));
  }

  function seek(t) {
    clock = Math.max(t0, Math.min(t1, t));
    frame = frameAt(clock);
    draw();
  }

  function setPlaying(p) {
    playing = p;
    last = null;
    play.textContent = p ? 'Pause' : 'Play';
    if (p) requestAnimationFrame(tick);
  }

  function tick(now) {
    if (!playing) return;
    if (last != null) {
      clock += (now - last) / 1000 * Number(speed.value);
      if (clock >= t1) { clock = t1; playing = false; play.textContent = 'Play'; }
      frame = frameAt(clock);
      draw();
    }
    last = now;
    if (playing) requestAnimationFrame(tick);
  }

  play.addEventListener('click', function () {
    if (!playing && frame >= n - 1) seek(t0);
    setPlaying(!playing);
  });
  slider.addEventListener('input', function () {
    setPlaying(false);
    seek(t0 + Number(slider.value) / 1000 * (t1 - t0));
  });
  plots.forEach(function (c, k) {
    var scrub = function (ev) {
      if (ev.type === 'pointermove' && !(ev.buttons & 1)) return;
      setPlaying(false);
      seek(WmrView.plotTime(c, areas[k], ev));
    };
    c.addEventListener('pointerdown', scrub);
    c.addEventListener('pointermove', scrub);
  });
  window.addEventListener('resize', function () { fit(); draw(); });
  fit();
  draw();
  window.wmrReplay = { seek: seek, frames: n, time: function () { return r.t[frame]; } };
})();
