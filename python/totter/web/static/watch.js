// Totter watch page: replays a gait computed by the server (rollout with a trace).
"use strict";

(() => {
  const $ = (id) => document.getElementById(id);
  const canvas = $("game");
  const ctx = canvas.getContext("2d");
  let world = null;
  let replay = null;
  let index = 0;
  let playing = false;
  let acc = 0;
  let lastTime = null;

  function text(el, value) { el.textContent = value; }

  function row(table, key, value) {
    const tr = document.createElement("tr");
    const th = document.createElement("th");
    const td = document.createElement("td");
    th.textContent = key;
    td.textContent = value;
    tr.append(th, td);
    table.append(tr);
  }

  function fmt(v) {
    return typeof v === "number" ? (Number.isInteger(v) ? String(v) : v.toFixed(3)) : String(v);
  }

  function last() { return replay ? replay.frames.length - 1 : 0; }

  function stateAt(i) {
    const o = replay.outcome;
    const end = i === last() && o.status !== "timeout";
    return {
      b: replay.frames[i],
      h: [replay.hurdle[i].slice(0, 3), replay.hurdle[i].slice(3, 6)],
      cam: replay.camera[i],
      d: replay.distance[i],
      t: Math.min(i, o.updates) / world.updates_per_second,
      s: end ? o.status : "running",
      started: true,
      end: end ? { d: o.distance, t: o.game_seconds } : null,
      mask: i > 0 ? replay.masks[i - 1] : 0,
    };
  }

  function show(i) {
    if (!replay) return;
    index = Math.max(0, Math.min(last(), i));
    TotterDraw.drawScene(ctx, world, stateAt(index), { intro: false, panel: false });
    $("scrub").value = String(index);
    text($("pos"), `${index} / ${last()}`);
    const mask = index > 0 ? replay.masks[index - 1] : 0;
    [8, 4, 2, 1].forEach((bit, k) => {
      $("keys").children[k].classList.toggle("on", (mask & bit) !== 0);
    });
    document.body.dataset.frame = String(index);
    if (index === last() && playing) setPlaying(false);
  }

  function setPlaying(on) {
    playing = on && replay !== null;
    text($("play"), playing ? "pause" : "play");
    document.body.dataset.playing = String(playing);
    lastTime = null;
    acc = 0;
  }

  function load(data) {
    replay = data;
    const o = data.outcome;
    text($("name"), data.name);
    text($("o-status"), o.status);
    text($("o-distance"), `${o.distance.toFixed(1)} m`);
    text($("o-seconds"), o.game_seconds.toFixed(2));
    text($("o-updates"), String(o.updates));
    const ot = $("outcome").dataset;
    ot.status = o.status;
    ot.distance = String(o.distance);
    ot.updates = String(o.updates);
    ot.seconds = String(o.game_seconds);
    const ft = $("fitness");
    ft.replaceChildren();
    if (data.fitness) for (const [k, v] of Object.entries(data.fitness)) row(ft, k, v.toFixed(3));
    else row(ft, "fitness", "n/a (totter.fitness not installed)");
    const gt = $("gait");
    gt.replaceChildren();
    row(gt, "representation", data.representation || "–");
    row(gt, "schedule loop", `${data.schedule_length} updates`);
    row(gt, "limit", `${data.max_updates} updates`);
    for (const [k, v] of Object.entries(data.stored || {})) row(gt, `stored ${k}`, fmt(v));
    text($("version"), data.version_ok ? "" :
      `recorded on ${data.game_version}; this engine is ${data.engine_version}`);
    $("scrub").max = String(last());
    document.body.dataset.loaded = "true";
    setPlaying(false);
    show(0);
  }

  async function fetchJSON(url, options) {
    const r = await fetch(url, options);
    const body = await r.json();
    if (!r.ok) throw new Error(body.error || `HTTP ${r.status}`);
    return body;
  }

  async function start() {
    world = await fetchJSON("/api/world");
    const id = new URLSearchParams(location.search).get("id");
    if (id) {
      try {
        load(await fetchJSON(`/api/replay?id=${encodeURIComponent(id)}`));
      } catch (e) { text($("error"), String(e.message || e)); }
    }
  }

  $("file").addEventListener("change", async () => {
    const f = $("file").files[0];
    if (!f) return;
    text($("error"), "");
    try {
      const body = await f.text();
      load(await fetchJSON(`/api/replay?name=${encodeURIComponent(f.name)}`,
        { method: "POST", body, headers: { "Content-Type": "application/json" } }));
    } catch (e) { text($("error"), String(e.message || e)); }
  });
  $("play").addEventListener("click", () => {
    if (replay && index === last()) show(0);
    setPlaying(!playing);
  });
  $("back").addEventListener("click", () => { setPlaying(false); show(index - 1); });
  $("fwd").addEventListener("click", () => { setPlaying(false); show(index + 1); });
  $("first").addEventListener("click", () => { setPlaying(false); show(0); });
  $("last").addEventListener("click", () => { setPlaying(false); show(last()); });
  $("scrub").addEventListener("input", () => { setPlaying(false); show(Number($("scrub").value)); });
  $("speed").addEventListener("change", () => { acc = 0; });
  window.addEventListener("keydown", (e) => {
    if (!replay || e.target.tagName === "SELECT" || e.target.tagName === "INPUT") return;
    if (e.code === "Space") { e.preventDefault(); $("play").click(); }
    else if (e.code === "ArrowLeft") { setPlaying(false); show(index - 1); }
    else if (e.code === "ArrowRight") { setPlaying(false); show(index + 1); }
    else if (e.code === "Home") { setPlaying(false); show(0); }
    else if (e.code === "End") { setPlaying(false); show(last()); }
  });

  function tick(now) {
    if (playing && replay) {
      if (lastTime !== null) {
        acc += ((now - lastTime) / 1000) * world.updates_per_second * Number($("speed").value);
        const n = Math.floor(acc);
        if (n > 0) { acc -= n; show(index + n); }
      }
      lastTime = now;
    }
    requestAnimationFrame(tick);
  }
  requestAnimationFrame(tick);
  start();
  window.totter = { get replay() { return replay; }, show };
})();
