// The report's interactive figures: plain JavaScript, no libraries, no network.
// Reads the JSON in <script id="rlsweep-data"> and draws one chart into every
// <div class="ichart" data-metric="…">. Per chart: click a legend entry to hide
// or show it; hover for mean / σ / min / max / n at an episode; drag across the
// plot to zoom on x, double-click (or "reset zoom") to zoom out; "runs" shows
// every run's own curve (at most 300 at once); the group-by boxes pick which
// grid axes keep series apart (unticked axes are pooled); x is the episode, the
// environment steps, or the wall-clock time since the run started (a
// configuration with a run without times is left out of that axis).
// Reference curves (the sweep file's report.references) are drawn dashed grey
// with their ±σ band on the episode axis.
(function () {
  "use strict";
  var data = JSON.parse(document.getElementById("rlsweep-data").textContent);
  var NS = "http://www.w3.org/2000/svg";
  var W = 900, H = 400, M = { l: 72, r: 16, t: 12, b: 44 };
  // Most runs' own curves drawn at once.
  var MAX_RUNS = 300;
  // Most series a tooltip lists.
  var TIP_ROWS = 12;
  var PALETTE = ["#0072b2", "#e69f00", "#000000", "#56b4e9", "#d55e00", "#009e73", "#cc79a7", "#f0e442"];
  // Series past the palette's length take the next dash pattern: colour × dash tells 24 apart.
  // Reference curves are grey, each with a dash of its own.
  var DASHES = ["none", "9 4", "2 3"];
  var REF_DASHES = ["7 4", "7 3 2 3", "3 5"];

  function el(name, attrs, parent) {
    var e = document.createElementNS(NS, name);
    for (var k in attrs) e.setAttribute(k, attrs[k]);
    if (parent) parent.appendChild(e);
    return e;
  }
  function html(tag, attrs, parent, text) {
    var e = document.createElement(tag);
    for (var k in attrs) e.setAttribute(k, attrs[k]);
    if (text !== undefined) e.textContent = text;
    if (parent) parent.appendChild(e);
    return e;
  }
  function tick(x) {
    if (Math.abs(x - Math.round(x)) < 1e-9 * Math.max(1, Math.abs(x))) return String(Math.round(x));
    return String(parseFloat(x.toFixed(3)));
  }
  function fmt(x) { return isFinite(x) ? x.toFixed(1) : "—"; }
  // Round-number ticks covering [lo, hi].
  function ticks(lo, hi, n) {
    var span = hi - lo || 1, step = Math.pow(10, Math.floor(Math.log10(span / n)));
    [1, 2, 5, 10].some(function (m) { if (span / (step * m) <= n) { step *= m; return true; } return false; });
    var out = [];
    for (var v = Math.ceil(lo / step) * step; v <= hi + step * 1e-9; v += step) out.push(v);
    return out;
  }

  // One run's (x, y) points for a metric: x = episode, env steps or seconds.
  function points(run, metric, xAxis) {
    var xs = xAxis === "steps" ? run.steps : xAxis === "time" ? run.time : run.episode, out = [];
    if (!xs) return out;
    if (metric === "test_return") {
      run.tests.forEach(function (t) {
        var i = run.episode.indexOf(t[0]);
        out.push([t[0], xAxis === "episode" ? t[0] : (i >= 0 ? xs[i] : 0), t[1]]);
      });
    } else {
      var ys = metric === "return" ? run.ret : run.rm;
      for (var i = 0; i < ys.length; i++) out.push([run.episode[i], xs[i], ys[i]]);
    }
    return out; // [episode, x, y]
  }

  // A configuration's x at an episode: the episode, or its runs' mean steps or seconds there.
  function xOf(c, xAxis) {
    if (xAxis === "episode") return function (e) { return e; };
    var table = xAxis === "steps" ? c.steps : c.time, at = {};
    if (!table) return null;
    table.forEach(function (p) { at[p[0]] = p[1]; });
    return function (e) { return at[e]; };
  }

  // Series for the chosen axes: configurations that agree on them pool, from
  // their across-seed curves ([episode, n, mean, σ, min, max]): counts add,
  // means weight by n, variances combine — the statistics of their runs together.
  function series(metric, keep, xAxis) {
    var groups = [], byKey = {};
    data.configs.forEach(function (c) {
      var key = keep.map(function (a) { return c.values[a]; }).join(" · ") || "all runs";
      if (!(key in byKey)) { byKey[key] = groups.length; groups.push({ label: key, configs: [], runIds: [] }); }
      groups[byKey[key]].configs.push(c);
      groups[byKey[key]].runIds = groups[byKey[key]].runIds.concat(c.runs);
    });
    return groups.filter(function (g) { return g.runIds.length > 0; }).map(function (g, gi) {
      var at = {}; // episode → pooled sums
      g.configs.forEach(function (c) {
        var x = xOf(c, xAxis);
        if (!x) return;
        c.curves[metric].forEach(function (p) {
          var e = p[0], n = p[1], xv = x(e);
          if (!n || xv === undefined) return;
          var a = at[e] = at[e] || { n: 0, sum: 0, sq: 0, x: 0, min: Infinity, max: -Infinity };
          a.n += n; a.sum += n * p[2]; a.sq += (n - 1) * p[3] * p[3] + n * p[2] * p[2]; a.x += n * xv;
          a.min = Math.min(a.min, p[4]); a.max = Math.max(a.max, p[5]);
        });
      });
      var stats = Object.keys(at).map(Number).sort(function (a, b) { return a - b; }).map(function (e) {
        var a = at[e], mean = a.sum / a.n;
        var sd = a.n > 1 ? Math.sqrt(Math.max(0, (a.sq - a.n * mean * mean) / (a.n - 1))) : 0;
        return { episode: e, x: a.x / a.n, n: a.n, mean: mean, sd: sd, min: a.min, max: a.max };
      });
      return { label: g.label, color: PALETTE[gi % PALETTE.length], dash: DASHES[Math.floor(gi / PALETTE.length) % DASHES.length],
        stats: stats, runIds: g.runIds, hidden: false };
    });
  }

  // The runs' own curves: in the page, or in its sidecar script, loaded from
  // disk the first time a chart asks for them; every chart redraws then.
  var redraws = [], loading = false;
  function runsReady() {
    if (data.runs) return true;
    if (!loading && data.runs_file) {
      loading = true;
      var script = document.createElement("script");
      script.src = data.runs_file;
      script.onload = function () { data.runs = window.RLSWEEP_RUNS || {}; redraws.forEach(function (f) { f(); }); };
      document.body.appendChild(script);
    }
    return false;
  }

  // The reference curves of a metric, as series (the episode axis only: they have no steps or times).
  function references(metric) {
    return (data.refs || []).filter(function (r) { return r.metric === metric; }).map(function (r, ri) {
      var stats = r.rows.map(function (q) {
        return { episode: q[0], x: q[0], n: "reference", mean: q[1], sd: q[2], min: q[1] - q[2], max: q[1] + q[2] };
      });
      return { label: r.label, color: "#6e6e6e", dash: REF_DASHES[ri % REF_DASHES.length], stats: stats, runIds: [],
        hidden: false, reference: true };
    });
  }

  function chart(div) {
    var metric = div.getAttribute("data-metric");
    var state = { keep: data.axes.slice(), xAxis: "episode", showRuns: false, zoom: null, hidden: {} };
    var controls = html("div", { class: "controls" }, div);
    if (data.axes.length > 0) {
      html("span", {}, controls, "group by: ");
      data.axes.forEach(function (a) {
        var label = html("label", {}, controls);
        var box = html("input", { type: "checkbox", class: "groupby", "data-axis": a }, label);
        box.checked = true;
        label.appendChild(document.createTextNode(" " + a + " "));
        box.addEventListener("change", function () {
          state.keep = data.axes.filter(function (x) {
            return controls.querySelector('input.groupby[data-axis="' + x + '"]').checked;
          });
          state.hidden = {};
          draw();
        });
      });
    }
    html("span", {}, controls, " x: ");
    var xSel = html("select", { class: "xaxis" }, controls);
    var timed = data.configs.some(function (c) { return c.time; });
    [["episode", "episode"], ["steps", "environment steps"]].concat(timed ? [["time", "wall-clock time (s)"]] : [])
      .forEach(function (o) { html("option", { value: o[0] }, xSel, o[1]); });
    xSel.addEventListener("change", function () { state.xAxis = xSel.value; state.zoom = null; draw(); });
    var runsLabel = html("label", {}, controls);
    var runsBox = html("input", { type: "checkbox", class: "show-runs" }, runsLabel);
    runsLabel.appendChild(document.createTextNode(" runs "));
    runsBox.addEventListener("change", function () { state.showRuns = runsBox.checked; draw(); });
    var reset = html("button", { type: "button", class: "reset-zoom" }, controls, "reset zoom");
    reset.addEventListener("click", function () { state.zoom = null; draw(); });

    var legend = html("div", { class: "legend" }, div);
    var svg = el("svg", { viewBox: "0 0 " + W + " " + H, width: W, height: H, class: "plot" }, div);
    var tip = html("div", { class: "tooltip", hidden: "" }, div);
    var current = [], sx, sy;

    function draw() {
      current = series(metric, state.keep, state.xAxis).concat(state.xAxis === "episode" ? references(metric) : []);
      legend.textContent = "";
      html("span", { class: "legend-title" }, legend, (state.keep.join(" · ") || "pooled") + ": ");
      current.forEach(function (s) {
        s.hidden = !!state.hidden[s.label];
        var item = html("span", { class: "legend-item" + (s.hidden ? " off" : ""), "data-label": s.label }, legend);
        var swatch = el("svg", { class: "swatch", viewBox: "0 0 24 10", width: 24, height: 10 }, item);
        el("line", { x1: 0, y1: 5, x2: 24, y2: 5, stroke: s.color, "stroke-width": 3, "stroke-dasharray": s.dash }, swatch);
        item.appendChild(document.createTextNode(s.label + (s.reference ? "" : " (n=" + s.runIds.length + ")")));
        item.addEventListener("click", function () { state.hidden[s.label] = !state.hidden[s.label]; draw(); });
      });
      while (svg.firstChild) svg.removeChild(svg.firstChild);
      var shown = current.filter(function (s) { return !s.hidden; });
      var all = [];
      shown.forEach(function (s) { s.stats.forEach(function (p) { all.push(p); }); });
      var x0 = Infinity, x1 = -Infinity;
      all.forEach(function (p) { x0 = Math.min(x0, p.x); x1 = Math.max(x1, p.x); });
      if (state.zoom) { x0 = state.zoom[0]; x1 = state.zoom[1]; }
      if (!(x1 > x0)) { x0 -= 1; x1 += 1; }
      var y0 = Infinity, y1 = -Infinity;
      all.forEach(function (p) {
        if (p.x < x0 || p.x > x1) return;
        var lo = state.showRuns ? p.min : p.mean - p.sd, hi = state.showRuns ? p.max : p.mean + p.sd;
        y0 = Math.min(y0, lo); y1 = Math.max(y1, hi);
      });
      if (!(y1 > y0)) { y0 -= 1; y1 += 1; }
      var pad = (y1 - y0) * 0.05; y0 -= pad; y1 += pad;
      sx = function (x) { return M.l + (x - x0) / (x1 - x0) * (W - M.l - M.r); };
      sy = function (y) { return H - M.b - (y - y0) / (y1 - y0) * (H - M.t - M.b); };
      el("rect", { x: M.l, y: M.t, width: W - M.l - M.r, height: H - M.t - M.b, fill: "#fff", stroke: "#999" }, svg);
      ticks(x0, x1, 8).forEach(function (v) {
        el("line", { x1: sx(v), x2: sx(v), y1: M.t, y2: H - M.b, stroke: "#eee" }, svg);
        el("text", { x: sx(v), y: H - M.b + 16, "text-anchor": "middle", "font-size": 12, class: "xtick" }, svg).textContent = tick(v);
      });
      ticks(y0, y1, 6).forEach(function (v) {
        el("line", { x1: M.l, x2: W - M.r, y1: sy(v), y2: sy(v), stroke: "#eee" }, svg);
        el("text", { x: M.l - 6, y: sy(v) + 4, "text-anchor": "end", "font-size": 12 }, svg).textContent = tick(v);
      });
      el("text", { x: (M.l + W - M.r) / 2, y: H - 6, "text-anchor": "middle", "font-size": 13 }, svg).textContent =
        { steps: "environment steps", time: "wall-clock time since the run started (s)" }[state.xAxis] || "episode";
      el("text", { x: 14, y: (M.t + H - M.b) / 2, "text-anchor": "middle", "font-size": 13,
        transform: "rotate(-90 14 " + (M.t + H - M.b) / 2 + ")" }, svg).textContent = div.getAttribute("data-y-label");
      var clip = "clip-" + metric;
      el("rect", { x: M.l, y: M.t, width: W - M.l - M.r, height: H - M.t - M.b }, el("clipPath", { id: clip }, el("defs", {}, svg)));
      var g = el("g", { "clip-path": "url(#" + clip + ")" }, svg);
      var drawnRuns = 0, wanted = 0;
      shown.forEach(function (s) { wanted += s.runIds.length; });
      shown.forEach(function (s) {
        var upper = s.stats.map(function (p) { return sx(p.x) + "," + sy(p.mean + p.sd); });
        var lower = s.stats.slice().reverse().map(function (p) { return sx(p.x) + "," + sy(p.mean - p.sd); });
        el("polygon", { points: upper.concat(lower).join(" "), fill: s.color, "fill-opacity": 0.18, class: "band" }, g);
        if (state.showRuns && runsReady()) {
          s.runIds.forEach(function (id) {
            if (drawnRuns >= MAX_RUNS || !data.runs[id]) return;
            var pts = points(data.runs[id], metric, state.xAxis);
            if (!pts.length) return;
            drawnRuns++;
            el("polyline", { points: pts.map(function (p) { return sx(p[1]) + "," + sy(p[2]); }).join(" "), fill: "none",
              stroke: s.color, "stroke-opacity": 0.35, "stroke-width": 1, class: "run" }, g);
          });
        }
        el("polyline", { points: s.stats.map(function (p) { return sx(p.x) + "," + sy(p.mean); }).join(" "), fill: "none",
          stroke: s.color, "stroke-width": 2, "stroke-dasharray": s.dash,
          class: s.reference ? "mean reference" : "mean", "data-label": s.label }, g);
      });
      if (state.showRuns) {
        var said = !data.runs ? "loading the runs' curves from " + data.runs_file + " …"
          : drawnRuns < wanted ? drawnRuns + " of " + wanted + " runs drawn (hide series to see the others)" : "";
        if (said) html("span", { class: "runs-note" }, legend, " — " + said);
      }
      el("line", { class: "cursor", x1: 0, x2: 0, y1: M.t, y2: H - M.b, stroke: "#888", visibility: "hidden" }, svg);
      el("rect", { class: "zoom-box", x: 0, y: M.t, width: 0, height: H - M.t - M.b, fill: "#888", "fill-opacity": 0.15, visibility: "hidden" }, svg);
    }

    // Mouse position in the SVG's own units.
    function at(ev) {
      var r = svg.getBoundingClientRect();
      return { x: (ev.clientX - r.left) * W / r.width, y: (ev.clientY - r.top) * H / r.height };
    }
    function invert(px) {
      var shown = current.filter(function (s) { return !s.hidden; }), best = null;
      shown.forEach(function (s) {
        s.stats.forEach(function (p) { if (!best || Math.abs(sx(p.x) - px) < Math.abs(sx(best.x) - px)) best = p; });
      });
      return best;
    }
    var dragFrom = null;
    svg.addEventListener("mousedown", function (ev) { dragFrom = at(ev).x; });
    svg.addEventListener("mousemove", function (ev) {
      var p = at(ev), near = invert(p.x), cursor = svg.querySelector(".cursor");
      if (dragFrom !== null) {
        var box = svg.querySelector(".zoom-box");
        box.setAttribute("x", Math.min(dragFrom, p.x)); box.setAttribute("width", Math.abs(p.x - dragFrom));
        box.setAttribute("visibility", "visible");
      }
      if (!near) { tip.hidden = true; return; }
      cursor.setAttribute("x1", sx(near.x)); cursor.setAttribute("x2", sx(near.x)); cursor.setAttribute("visibility", "visible");
      tip.textContent = "";
      var unit = { steps: " steps", time: " s" }[state.xAxis];
      html("b", {}, tip, "episode " + near.episode + (unit ? " (≈" + tick(Math.round(near.x * 10) / 10) + unit + ")" : ""));
      var rows = [];
      current.filter(function (s) { return !s.hidden; }).forEach(function (s, i) {
        var q = s.stats.filter(function (p) { return p.episode === near.episode; })[0];
        if (q) rows.push({ s: s, q: q, i: i, dy: Math.abs(sy(q.mean) - p.y) });
      });
      // Many series: the ones whose mean passes nearest the cursor, in legend order.
      var listed = rows.length <= TIP_ROWS ? rows : rows.slice().sort(function (a, b) { return a.dy - b.dy; })
        .slice(0, TIP_ROWS).sort(function (a, b) { return a.i - b.i; });
      listed.forEach(function (r) {
        html("div", { style: "color:" + r.s.color }, tip,
          r.s.label + ": mean " + fmt(r.q.mean) + ", σ " + fmt(r.q.sd) +
          (r.s.reference ? "" : ", min " + fmt(r.q.min) + ", max " + fmt(r.q.max) + ", n=" + r.q.n));
      });
      if (listed.length < rows.length) {
        html("div", { class: "more" }, tip, "… and " + (rows.length - listed.length) + " more (the " + TIP_ROWS +
          " nearest the cursor shown)");
      }
      tip.hidden = false;
    });
    svg.addEventListener("mouseleave", function () { tip.hidden = true; dragFrom = null; });
    svg.addEventListener("mouseup", function (ev) {
      var to = at(ev).x;
      if (dragFrom !== null && Math.abs(to - dragFrom) > 5) {
        var inv = function (px) { var a = sx(0), b = sx(1); return (px - a) / (b - a); };
        state.zoom = [inv(Math.min(dragFrom, to)), inv(Math.max(dragFrom, to))];
        draw();
      }
      dragFrom = null;
    });
    svg.addEventListener("dblclick", function () { state.zoom = null; draw(); });
    redraws.push(draw);
    draw();
  }

  Array.prototype.forEach.call(document.querySelectorAll("div.ichart"), chart);
})();
