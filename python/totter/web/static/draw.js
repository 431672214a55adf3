// Totter: draws one state of our QWOP simulation on a canvas, the way the pictures and
// videos (totter.render) draw it. What to draw and in which colours is not written here:
// it is the server's /api/world "look" (totter.render.look), the one set of drawing rules
// for the pictures and these pages. World units are 20 px; +y points down; angles turn
// clockwise on screen.
"use strict";

const TotterDraw = (() => {
  // The game-over panel's colour. The browser interface (totter.browser) detects the
  // game-over screen by sampling this colour, so keep the two in step.
  const PANEL_RGB = [28, 52, 104];
  const PANEL = `rgb(${PANEL_RGB.join(",")})`;

  function font(size, scale) { return `${Math.max(6, Math.round(size * scale))}px sans-serif`; }

  // The view: screen = ((x * 20 - cam) * scale, (y * 20 + y0) * scale), as
  // totter.render.draw.view_for.
  function viewFor(world, st, W, H) {
    const lay = world.look.layout;
    const scale = W / world.screen.width; // the game's screen (the engine's)
    const torso = st.b[0];
    let y0 = lay.world_y0;
    if (torso && Number.isFinite(torso[1]) && torso[1] < lay.follow_y) {
      y0 = Math.max(y0, (lay.follow_at * H) / scale - torso[1] * world.scale);
    }
    return {
      cam: st.cam, y0, scale,
      x: (wx) => (wx * world.scale - st.cam) * scale,
      y: (wy) => (wy * world.scale + y0) * scale,
    };
  }

  function background(ctx, world, v, W, H, colours) {
    const c = world.look.colours;
    const sky = ctx.createLinearGradient(0, 0, 0, H);
    sky.addColorStop(0, colours ? colours[0] : c.sky_top);
    sky.addColorStop(1, colours ? colours[1] : c.sky_bottom);
    ctx.fillStyle = sky;
    ctx.fillRect(0, 0, W, H);
    // Stands, scrolling at half the track's speed.
    const s = v.scale;
    const par = v.cam * 0.5;
    const top = v.y0 + world.ground_top * world.scale - 120;
    const first = Math.floor(par / 120);
    for (let i = -1; i < Math.floor(world.screen.width / 120) + 3; i++) {
      const x = first * 120 + i * 120 - par;
      const y = top + ((i + first) % 2 ? 10 : 0);
      ctx.fillStyle = c.stands;
      ctx.fillRect(x * s, y * s, 116 * s, 120 * s);
      ctx.fillStyle = c.stands_top;
      ctx.fillRect(x * s, y * s, 116 * s, 6 * s);
      crowd(ctx, world.look, x, y, first + i, s);
    }
  }

  // Heads and shoulders in rows in one stand, coloured in turn by place
  // (totter.render.draw._crowd).
  function crowd(ctx, look, x, y, block, s) {
    const c = look.crowd_layout;
    const n = look.crowd.length;
    const r = c.head;
    for (let row = 0; row < c.rows; row++) {
      for (let col = 0; col < c.columns; col++) {
        const cx = x + c.x0 + col * c.dx + (row % 2 ? c.dx / 2 : 0);
        const cy = y + c.y0 + row * c.dy;
        ctx.fillStyle = look.crowd[(((col * 7 + row * 3 + block * 5) % n) + n) % n];
        ctx.fillRect((cx - 1.6 * r) * s, (cy + r) * s, 3.2 * r * s, 2 * r * s);
        ctx.fillStyle = look.colours.stands_top;
        ctx.beginPath();
        ctx.arc(cx * s, cy * s, r * s, 0, 2 * Math.PI);
        ctx.fill();
      }
    }
  }

  function track(ctx, world, v, W, H) {
    const c = world.look.colours;
    const lay = world.look.layout;
    const s = v.scale;
    const top = v.y(world.ground_top);
    const x0 = Math.max(0, v.x(world.wall.x));
    const x1 = Math.min(W, v.x(world.track_end_x));
    if (x1 > x0) {
      ctx.fillStyle = c.track;
      ctx.fillRect(x0, top, x1 - x0, H - top);
      const sand = v.x(world.finish_x - lay.sand_before_finish);
      if (sand < x1) {
        ctx.fillStyle = c.sand;
        ctx.fillRect(Math.max(sand, x0), top, x1 - Math.max(sand, x0), H - top);
      }
      ctx.fillStyle = c.track_line;
      ctx.fillRect(x0, top, x1 - x0, 3 * s);
      ctx.fillRect(x0, top + 28 * s, x1 - x0, 2 * s);
    }
    // A tick every metre, a long one with its label every 10 m.
    const m = lay.marks;
    const left = v.cam / world.scale / world.units_per_metre;
    const right = (v.cam + W / s) / world.scale / world.units_per_metre;
    ctx.font = font(m.label_size, s);
    ctx.textAlign = "center";
    ctx.textBaseline = "alphabetic";
    for (let metre = Math.max(0, Math.floor(left) - 1); metre < Math.min(Math.floor(right) + 2, 111); metre++) {
      const sx = v.x(metre * world.units_per_metre);
      const major = metre % 10 === 0;
      ctx.fillStyle = c.mark;
      ctx.fillRect(sx - s, top + 3 * s, 2 * s, (major ? m.major : m.minor) * s);
      if (major) ctx.fillText(`${metre}m`, sx + 16 * s, top + m.label_y * s);
    }
    const start = v.x(world.start_x);
    ctx.fillStyle = c.start;
    ctx.fillRect(start - 3 * s, top, 6 * s, H - top);
    const fin = v.x(world.finish_x);
    if (fin > -40 * s && fin < W + 40 * s) {
      const rows = Math.ceil((H - top) / (6 * s));
      for (let i = 0; i < rows; i++) {
        for (let j = 0; j < 2; j++) {
          ctx.fillStyle = (i + j) % 2 ? c.finish_dark : c.finish_light;
          ctx.fillRect(fin - 6 * s + j * 6 * s, top + i * 6 * s, 6 * s, 6 * s);
        }
      }
      const b = lay.finish_banner;
      ctx.fillStyle = c.finish_dark;
      ctx.fillRect(fin - s, top - b.height * s, 2 * s, b.height * s);
      ctx.font = font(b.size, s);
      ctx.fillText("FINISH", fin, top - (b.height + 4) * s);
    }
    const w = world.wall;
    ctx.beginPath();
    for (const [sx, sy] of [[-1, -1], [1, -1], [1, 1], [-1, 1]]) {
      ctx.lineTo(v.x(w.x + sx * w.hw), v.y(w.y + sy * w.hh));
    }
    ctx.closePath();
    ctx.fillStyle = c.wall;
    ctx.fill();
    ctx.strokeStyle = c.outline;
    ctx.lineWidth = 1;
    ctx.stroke();
  }

  // Each shape moved by its body's state [x, y, angle] (totter.render.draw._paint).
  function paint(ctx, world, v, shapes, states) {
    ctx.lineWidth = Math.max(1, Math.round(world.look.layout.line_width * v.scale));
    ctx.lineJoin = "round";
    for (const shape of shapes) {
      const st = states[shape.part];
      if (!st) continue;
      const [x, y, a] = st;
      if (!Number.isFinite(x) || !Number.isFinite(y) || !Number.isFinite(a)) continue;
      const c = Math.cos(a), s = Math.sin(a);
      ctx.beginPath();
      for (const [px, py] of shape.points) {
        ctx.lineTo(v.x(x + c * px - s * py), v.y(y + s * px + c * py));
      }
      ctx.closePath();
      ctx.fillStyle = shape.fill;
      ctx.fill();
      if (shape.outline) {
        ctx.strokeStyle = shape.outline;
        ctx.stroke();
      }
    }
  }

  function roundRect(ctx, x, y, w, h, r) {
    ctx.beginPath();
    ctx.moveTo(x + r, y);
    ctx.arcTo(x + w, y, x + w, y + h, r);
    ctx.arcTo(x + w, y + h, x, y + h, r);
    ctx.arcTo(x, y + h, x, y, r);
    ctx.arcTo(x, y, x + w, y, r);
    ctx.closePath();
  }

  function keyCaps(ctx, look, mask, s) {
    const k = look.layout.keys;
    const c = look.colours;
    ctx.font = font(k.text_size, s);
    ctx.textAlign = "center";
    ctx.textBaseline = "middle";
    look.keys.forEach(({ key, bit }, i) => {
      const x = (k.x + i * (k.size + k.gap)) * s;
      const y = k.y * s;
      roundRect(ctx, x, y, k.size * s, k.size * s, 4 * s);
      ctx.fillStyle = mask & bit ? c.key_on : c.key_off;
      ctx.fill();
      ctx.strokeStyle = c.outline;
      ctx.lineWidth = Math.max(1, Math.round(1.5 * s));
      ctx.stroke();
      ctx.fillStyle = c.key_text;
      ctx.fillText(key, x + (k.size * s) / 2, y + (k.size * s) / 2);
    });
  }

  function text(ctx, look, key, value, s, align = "center") {
    const spot = look.layout[key];
    ctx.font = font(spot.size, s);
    ctx.textAlign = align;
    ctx.textBaseline = "alphabetic";
    ctx.fillStyle = look.colours.hud_text;
    ctx.fillText(value, spot.x * s, spot.y * s);
  }

  function strip(ctx, look, runners, s) {
    const st = look.layout.strip;
    const c = look.colours;
    const left = st.left * s, right = st.right * s, y = st.y * s;
    const r = Math.max(2, st.radius * s);
    ctx.strokeStyle = c.strip;
    ctx.lineWidth = Math.max(1, Math.round(s));
    ctx.beginPath(); ctx.moveTo(left, y); ctx.lineTo(right, y); ctx.stroke();
    ctx.lineWidth = Math.max(1, Math.round(2 * s));
    ctx.beginPath(); ctx.moveTo(right, y - 2 * r); ctx.lineTo(right, y + 2 * r); ctx.stroke();
    ctx.lineWidth = 1;
    for (const [metres, solid, finished] of runners) {
      const x = left + Math.min(Math.max(metres / 100, 0), 1) * (right - left);
      ctx.beginPath();
      ctx.arc(x, y, r, 0, 2 * Math.PI);
      ctx.fillStyle = solid ? c.strip : c.hud_back;
      ctx.fill();
      ctx.strokeStyle = c.strip;
      ctx.stroke();
      if (finished) {
        ctx.fillStyle = c.stamp;
        ctx.fillRect(x - r, y - 3 * r, 2 * r, r);
        ctx.strokeRect(x - r, y - 3 * r, 2 * r, r);
      }
    }
  }

  // The stamp at a game's end (totter.render.look.stamp_text), centred, stacked.
  function stamps(ctx, look, lines, W, s) {
    const st = look.layout.stamp;
    const c = look.colours;
    ctx.font = `bold ${font(st.size, s)}`;
    ctx.textAlign = "center";
    ctx.textBaseline = "middle";
    let y = st.y * s;
    for (const [value, kind] of lines) {
      const w = ctx.measureText(value).width + 2 * st.pad * s;
      const h = st.size * s + 2 * st.pad * s;
      roundRect(ctx, (W - w) / 2, y, w, h, 6 * s);
      ctx.fillStyle = kind === "fallen" ? c.stamp_fell : c.stamp;
      ctx.fill();
      ctx.strokeStyle = c.outline;
      ctx.lineWidth = Math.max(1, Math.round(2 * s));
      ctx.stroke();
      ctx.fillStyle = c.stamp_text;
      ctx.fillText(value, W / 2, y + h / 2);
      y += h + st.gap * s;
    }
  }

  // The look's texts: "{}" is the number (totter.render.look.TEXTS).
  function say(look, key, value, decimals) {
    return look.texts[key].replace("{}", value.toFixed(decimals));
  }

  function stampText(look, status, seconds, metres) {
    if (status === "finished") return say(look, "finished", seconds, look.clock_decimals);
    if (status === "fallen") return say(look, "fallen", metres, look.score_decimals);
    return "";
  }

  function panel(ctx, st, W, H, hint) {
    const x = 60, y = 70, w = W - 120, h = H - 140;
    ctx.fillStyle = PANEL;
    ctx.fillRect(x, y, w, h);
    ctx.strokeStyle = "white";
    ctx.lineWidth = 4;
    ctx.strokeRect(x + 6, y + 6, w - 12, h - 12);
    ctx.fillStyle = "white";
    ctx.textAlign = "center";
    ctx.textBaseline = "alphabetic";
    ctx.font = "bold 26px sans-serif";
    const finished = st.s === "finished";
    // The panel shows the score at the end (the runner may slide on after a fall).
    const d = st.end ? st.end.d : st.d;
    const t = st.end ? st.end.t : st.t;
    ctx.fillText(finished ? "FINISHED!" : "YOU FELL", W / 2, y + 52);
    ctx.font = "bold 56px sans-serif";
    ctx.fillText(`${d.toFixed(1)} metres`, W / 2, y + 130);
    ctx.font = "bold 30px sans-serif";
    if (finished) ctx.fillText(`in ${t.toFixed(1)} seconds`, W / 2, y + 180);
    if (hint) {
      ctx.font = "16px sans-serif";
      ctx.fillText("press R or space to try again", W / 2, y + h - 22);
    }
  }

  function intro(ctx, world, W, H) {
    ctx.globalAlpha = 0.75;
    ctx.fillStyle = world.look.colours.hud_back;
    ctx.fillRect(0, H / 2 - 40, W, 80);
    ctx.globalAlpha = 1;
    ctx.fillStyle = world.look.colours.hud_text;
    ctx.textAlign = "center";
    ctx.textBaseline = "alphabetic";
    ctx.font = "bold 26px sans-serif";
    ctx.fillText("Click to start", W / 2, H / 2 - 5);
    ctx.font = "16px sans-serif";
    ctx.fillText("Q W: thighs   O P: calves   R: restart", W / 2, H / 2 + 22);
  }

  /**
   * Draw one state.
   * @param {CanvasRenderingContext2D} ctx
   * @param {object} world  the server's /api/world description (with its "look")
   * @param {object} st  {b: 12 x [x, y, angle], h: hurdle [[x, y, a], [x, y, a]],
   *   cam: camera x in px, d: the game's score in metres, t: game seconds, s: status,
   *   started: bool, end: {d, t} at the game's end or null, mask: keys held (0-15)}
   * @param {object} opts  {panel: draw the game-over panel when ended (default true;
   *   without it the end is stamped as in the videos), intro: draw "click to start"
   *   before the start (default true), hint: show how to restart on the panel
   *   (default true), hud: draw the keys, score, clock and end stamp (default true),
   *   sky: [top, bottom] CSS colours of the sky instead of the look's}
   */
  function drawScene(ctx, world, st, opts = {}) {
    const W = ctx.canvas.width, H = ctx.canvas.height;
    const look = world.look;
    const v = viewFor(world, st, W, H);
    ctx.save();
    background(ctx, world, v, W, H, opts.sky);
    track(ctx, world, v, W, H);
    if (st.h) paint(ctx, world, v, look.hurdle, st.h);
    paint(ctx, world, v, look.runner, st.b);
    const ended = st.s === "fallen" || st.s === "finished";
    if (opts.hud !== false) {
      keyCaps(ctx, look, st.mask || 0, v.scale);
      text(ctx, look, "score", say(look, "score", st.d, look.score_decimals), v.scale);
      text(ctx, look, "clock", say(look, "clock", st.t, look.clock_decimals), v.scale);
      strip(ctx, look, [[st.d, true, st.s === "finished"]], v.scale);
    }
    const showPanel = ended && opts.panel !== false;
    if (ended && !showPanel && opts.hud !== false) {
      const end = st.end || { d: st.d, t: st.t };
      stamps(ctx, look, [[stampText(look, st.s, end.t, end.d), st.s]], W, v.scale);
    }
    if (showPanel) panel(ctx, st, W, H, opts.hint !== false);
    if (!st.started && opts.intro !== false) intro(ctx, world, W, H);
    ctx.restore();
  }

  return { drawScene, PANEL_RGB };
})();
