// wmr report replay, extras for runs that have them (the report embeds this script only then):
// the lidar's scan at the time shown (its beams faint, its hit points as dots) and the robot's
// footprint polygon (robot.footprint) in place of the circle. Data: #wmr-replay-data's `scans`
// ({t: [s], o: [[x, y] m], p: [[x0, y0, x1, y1, ...] m]}) and its scenario. It wraps
// WmrView.drawObstacles, which the replay calls with the time shown, and WmrView.drawRobot,
// so it runs before the replay's own script.
'use strict';
(function () {
  var el = document.getElementById('wmr-replay-data');
  if (!el || typeof WmrView === 'undefined') return;
  var data = JSON.parse(el.textContent);
  var scans = data.scans, s = data.scenario || {};
  var poly = s.robot && s.robot.footprint && s.robot.footprint.length > 2 ? s.robot.footprint : null;

  /** The last scan at or before time t (-1: none yet). */
  function scanAt(t) {
    var lo = 0, hi = scans.t.length - 1;
    if (hi < 0 || !(scans.t[0] <= t)) return -1;
    while (lo < hi) {
      var mid = (lo + hi + 1) >> 1;
      if (scans.t[mid] <= t) lo = mid; else hi = mid - 1;
    }
    return lo;
  }

  if (scans && scans.t && scans.t.length) {
    var drawObstacles = WmrView.drawObstacles;
    WmrView.drawObstacles = function (ctx, view, scenario, t, highlight) {
      drawObstacles(ctx, view, scenario, t, highlight);
      var k = scanAt(t);
      if (k < 0) return;
      var o = view.px(scans.o[k]), p = scans.p[k];
      ctx.save();
      ctx.strokeStyle = 'rgba(213, 94, 0, 0.12)';
      ctx.lineWidth = 1;
      ctx.beginPath();
      for (var i = 0; i + 1 < p.length; i += 2) {
        var q = view.px([p[i], p[i + 1]]);
        ctx.moveTo(o[0], o[1]); ctx.lineTo(q[0], q[1]);
      }
      ctx.stroke();
      ctx.fillStyle = 'rgba(213, 94, 0, 0.85)';
      for (var j = 0; j + 1 < p.length; j += 2) {
        var h = view.px([p[j], p[j + 1]]);
        ctx.fillRect(h[0] - 1.5, h[1] - 1.5, 3, 3);
      }
      ctx.restore();
    };
  }

  if (poly) {
    var drawRobot = WmrView.drawRobot;
    WmrView.drawRobot = function (ctx, view, x, y, theta, footprint, halfTrack, ghost) {
      drawRobot(ctx, view, x, y, theta, 0, halfTrack, ghost);
      if (!isFinite(x) || !isFinite(y) || !isFinite(theta)) return;
      var c = Math.cos(theta), sn = Math.sin(theta);
      ctx.save();
      ctx.globalAlpha = ghost ? 0.45 : 1;
      ctx.beginPath();
      poly.forEach(function (v, i) {
        var q = view.px([x + c * v[0] - sn * v[1], y + sn * v[0] + c * v[1]]);
        if (i === 0) ctx.moveTo(q[0], q[1]); else ctx.lineTo(q[0], q[1]);
      });
      ctx.closePath();
      ctx.fillStyle = 'rgba(0, 114, 178, 0.16)'; ctx.fill();
      ctx.strokeStyle = WmrView.COLORS.robot; ctx.lineWidth = 1.5; ctx.stroke();
      ctx.restore();
    };
  }
})();
