// Totter index page: lists gait files and an experiment's best gaits.
"use strict";

(() => {
  const $ = (id) => document.getElementById(id);

  function cell(tr, value, tag = "td") {
    const el = document.createElement(tag);
    if (value instanceof Node) el.append(value); else el.textContent = value;
    tr.append(el);
  }

  function num(v, digits) { return typeof v === "number" ? v.toFixed(digits) : "–"; }

  function fill(table, entries, extra) {
    table.replaceChildren();
    const head = document.createElement("tr");
    // Rows come ranked from the server (finished runs by time first, then by distance).
    ["gait", ...extra.map((e) => e[0]), "representation", "finish (game s)", "distance (m)",
      "fitness"]
      .forEach((h) => cell(head, h, "th"));
    table.append(head);
    for (const e of entries) {
      const tr = document.createElement("tr");
      const a = document.createElement("a");
      a.href = `/watch?id=${encodeURIComponent(e.id)}`;
      a.textContent = e.name;
      a.className = "gait-link";
      cell(tr, a);
      extra.forEach(([, key]) => cell(tr, e[key] === undefined ? "–" : String(e[key])));
      // An entry's error says what is wrong with its file (and whether it still replays).
      cell(tr, e.error ? `problem: ${e.error}` : e.representation || "–");
      cell(tr, num(e.finish_seconds, 2));
      cell(tr, num(e.distance, 1));
      cell(tr, typeof e.fitness === "number" ?
        `${num(e.fitness, 2)}${e.fitness_name ? ` (${e.fitness_name})` : ""}` : "–");
      table.append(tr);
    }
  }

  fetch("/api/gaits").then((r) => r.json()).then((data) => {
    fill($("gaits"), data.gaits, []);
    $("gaits-note").textContent = data.gaits.length ? "" :
      "No gait files (start the server with --gaits DIR to list a folder of gait files).";
    if (data.store) {
      fill($("store"), data.store, [["status", "status"]]);
      $("store-note").textContent = data.store.length ? "" : "The store has no evaluated trials yet.";
    } else {
      $("store-note").textContent = data.store_error ||
        "No experiment store (start the server with --store RUN_DIR).";
    }
    document.body.dataset.loaded = "true";
  });
})();
