// The child's screen: the Sandtray game in the browser, over the project's JSON websocket API.
//
// The game's facts (items, pictures, the test's questions, colours) come from the page's assets,
// made in Python (supervisor_ui/child_screen/page.py); the game's state from the session (its
// snapshot, views and events, as for any client). This script draws them, follows the child's
// finger and tells the session where an animal was dropped; the session decides what happens.
"use strict";
(() => {
  const A = JSON.parse(document.getElementById("assets").textContent);
  const MODE = document.body.classList.contains("mode-watch") ? "watch" : "play";
  const W = A.board.width;
  const H = A.board.height;
  const stage = document.getElementById("stage");
  const board = document.getElementById("board");
  const overlay = document.getElementById("overlay");
  const caption = document.getElementById("caption");
  const robotBox = document.getElementById("robot");
  const SVG_NS = "http://www.w3.org/2000/svg";
  const now = () => performance.timeOrigin + performance.now();

  // Icons, so that a child who does not read much finds the way (drawn here, no image files).
  const ICON = {
    robot:
      '<svg viewBox="0 0 120 150" class="robot-svg"><line x1="60" y1="6" x2="60" y2="22" ' +
      'stroke="#8a94a6" stroke-width="4"/><circle cx="60" cy="6" r="6" class="antenna"/>' +
      '<rect x="22" y="20" width="76" height="58" rx="24" fill="#f4f6fa" stroke="#8a94a6" ' +
      'stroke-width="3"/><circle cx="45" cy="48" r="9" class="eye"/><circle cx="75" cy="48" ' +
      'r="9" class="eye"/><path d="M46 64 Q60 72 74 64" stroke="#8a94a6" stroke-width="3" ' +
      'fill="none"/><rect x="30" y="82" width="60" height="50" rx="16" fill="#f4f6fa" ' +
      'stroke="#8a94a6" stroke-width="3"/><circle cx="60" cy="104" r="8" class="chest"/>' +
      '<rect x="8" y="86" width="16" height="38" rx="8" fill="#dfe4ee" class="arm left"/>' +
      '<rect x="96" y="86" width="16" height="38" rx="8" fill="#dfe4ee" class="arm right"/>' +
      '<rect x="38" y="132" width="16" height="16" rx="6" fill="#dfe4ee"/><rect x="66" ' +
      'y="132" width="16" height="16" rx="6" fill="#dfe4ee"/></svg>',
    hand:
      '<svg viewBox="0 0 60 70"><ellipse cx="30" cy="42" rx="18" ry="20" fill="#f4f6fa" ' +
      'stroke="#8a94a6" stroke-width="3"/><rect x="14" y="6" width="8" height="30" rx="4" ' +
      'fill="#f4f6fa" stroke="#8a94a6" stroke-width="2.5"/><rect x="24" y="2" width="8" ' +
      'height="32" rx="4" fill="#f4f6fa" stroke="#8a94a6" stroke-width="2.5"/><rect x="34" ' +
      'y="5" width="8" height="30" rx="4" fill="#f4f6fa" stroke="#8a94a6" stroke-width="2.5"/>' +
      "</svg>",
    heart:
      '<svg viewBox="0 0 32 30"><path d="M16 29 L3 16 A7.5 7.5 0 0 1 16 5 A7.5 7.5 0 0 1 29 16 Z"' +
      ' fill="#e8344e"/></svg>',
    cross:
      '<svg viewBox="0 0 40 40"><circle cx="20" cy="20" r="18" fill="#fff" stroke="#d33" ' +
      'stroke-width="3"/><path d="M12 12 L28 28 M28 12 L12 28" stroke="#d33" stroke-width="6" ' +
      'stroke-linecap="round"/></svg>',
    star:
      '<svg viewBox="0 0 40 40"><path d="M20 2 L25 14 L38 15 L28 24 L31 37 L20 30 L9 37 L12 24 ' +
      'L2 15 L15 14 Z" fill="#ffc21a" stroke="#d99a00" stroke-width="2"/></svg>',
    play: '<svg viewBox="0 0 40 40"><path d="M12 6 L34 20 L12 34 Z" fill="#fff"/></svg>',
    pause:
      '<svg viewBox="0 0 40 40"><rect x="9" y="6" width="8" height="28" rx="3" fill="#5b6b86"/>' +
      '<rect x="23" y="6" width="8" height="28" rx="3" fill="#5b6b86"/></svg>',
    trophy:
      '<svg viewBox="0 0 60 60"><path d="M16 6 H44 V22 A14 14 0 0 1 16 22 Z" fill="#ffc21a" ' +
      'stroke="#d99a00" stroke-width="2"/><path d="M16 10 H6 A10 10 0 0 0 16 26 M44 10 H54 A10 ' +
      '10 0 0 1 44 26" fill="none" stroke="#d99a00" stroke-width="3"/><rect x="26" y="34" ' +
      'width="8" height="12" fill="#d99a00"/><rect x="16" y="46" width="28" height="8" rx="2" ' +
      'fill="#b37d00"/></svg>',
    speaker:
      '<svg viewBox="0 0 40 40"><path d="M6 15 H13 L22 7 V33 L13 25 H6 Z" fill="#fff"/><path ' +
      'd="M27 13 A9 9 0 0 1 27 27 M31 9 A14 14 0 0 1 31 31" stroke="#fff" stroke-width="3" ' +
      'fill="none" stroke-linecap="round"/></svg>',
    tick:
      '<svg viewBox="0 0 40 40" class="tick"><circle cx="20" cy="20" r="18" fill="#2bb24c"/>' +
      '<path d="M11 21 L18 28 L30 13" stroke="#fff" stroke-width="5" fill="none" ' +
      'stroke-linecap="round" stroke-linejoin="round"/></svg>',
    back: '<svg viewBox="0 0 40 40"><path d="M28 6 L6 20 L28 34 Z" fill="#fff"/></svg>',
  };

  // ------------------------------------------------------------------------- state
  const S = {
    ws: null,
    connected: false,
    session: null, // the session_start event
    view: null, // the latest view
    clock: { t: 0, at: 0 }, // round time of the latest view, and when it came
    round: 0,
    roundPoints: {}, // round -> points, from round_end events
    robot: null, // the robot's action on screen
    drag: null, // the animal under the child's finger
    pending: {}, // animal -> a drop the session has not answered yet
    nextId: 1,
    over: false,
    test: null, // the knowledge test being taken: {phase, index, answers: {animal: [species]}}
    shown: "", // the overlay on screen
  };
  const metrics = { drops: [], robot: [], echoes: [] };
  const items = {};
  window.sandtrayScreen = { metrics, state: S, items, mode: MODE };

  // ------------------------------------------------------------------------- the board
  board.style.setProperty("--ratio", String(W / H));
  board.style.setProperty("--board", A.board_colour);
  for (const spec of A.items) {
    const el = document.createElement("div");
    el.className = `item ${spec.kind}`;
    el.dataset.name = spec.name;
    el.style.width = `${((2 * spec.radius) / W) * 100}%`;
    const pic = document.createElement("div");
    pic.className = "pic";
    pic.innerHTML = spec.picture; // made by the page's own Python from the tablet's meshes
    el.appendChild(pic);
    let fill = null;
    if (spec.kind === "animal") {
      const bar = document.createElement("div");
      bar.className = "bar";
      fill = document.createElement("i");
      bar.appendChild(fill);
      el.appendChild(bar);
      if (MODE === "play") attachDrag(el, spec.name);
    }
    board.appendChild(el);
    items[spec.name] = { spec, el, fill, at: [0, 0], energy: 1, alive: true };
  }
  const hand = document.createElement("div");
  hand.id = "robot-hand";
  hand.innerHTML = ICON.hand;
  board.appendChild(hand);
  document.getElementById("robot-figure").innerHTML = ICON.robot;
  document.querySelector("#points .icon").innerHTML = ICON.star;

  function place(name, x, y) {
    const it = items[name];
    it.at = [x, y];
    it.el.style.left = `${(x / W) * 100}%`;
    it.el.style.bottom = `${(y / H) * 100}%`;
    if (S.robot && S.robot.subject === name) placeHand(x, y);
  }

  function placeHand(x, y) {
    hand.style.left = `${(x / W) * 100}%`;
    hand.style.bottom = `${(y / H) * 100}%`;
  }

  function energyColour(e) {
    for (const [floor, colour] of A.energy_colours) if (e > floor) return colour;
    return A.energy_colours[A.energy_colours.length - 1][1];
  }

  function boardPoint(ev) {
    const r = board.getBoundingClientRect();
    const x = ((ev.clientX - r.left) / r.width) * W;
    const y = ((r.bottom - ev.clientY) / r.height) * H;
    return [x, y];
  }

  const clamp = (v, lo, hi) => Math.min(hi, Math.max(lo, v));

  // ------------------------------------------------------------------------- the child's finger
  function playing() {
    const v = S.view;
    return !!v && !v.paused && !v.over && v.waiting == null && S.connected && v.round >= 1;
  }

  function canGrab(name) {
    const it = items[name];
    if (!playing() || !it.alive || S.drag || S.pending[name]) return false;
    return !(S.robot && S.robot.subject === name && S.robot.moving);
  }

  function attachDrag(el, name) {
    el.addEventListener("pointerdown", (ev) => {
      if (!canGrab(name)) return;
      ev.preventDefault();
      el.setPointerCapture(ev.pointerId);
      const [px, py] = boardPoint(ev);
      const [x, y] = items[name].at;
      S.drag = { name, pointerId: ev.pointerId, dx: x - px, dy: y - py, from: [x, y] };
      el.classList.add("dragging");
    });
    el.addEventListener("pointermove", (ev) => {
      const d = S.drag;
      if (!d || d.name !== name || d.pointerId !== ev.pointerId) return;
      const [px, py] = boardPoint(ev);
      place(name, clamp(px + d.dx, 0, W), clamp(py + d.dy, 0, H));
    });
    el.addEventListener("pointerup", (ev) => {
      const d = S.drag;
      if (!d || d.name !== name || d.pointerId !== ev.pointerId) return;
      S.drag = null;
      el.classList.remove("dragging");
      const [px, py] = boardPoint(ev);
      const x = clamp(px + d.dx, 0, W);
      const y = clamp(py + d.dy, 0, H);
      place(name, x, y);
      drop(name, x, y, d.from);
    });
    el.addEventListener("pointercancel", (ev) => {
      const d = S.drag;
      if (!d || d.name !== name || d.pointerId !== ev.pointerId) return;
      S.drag = null;
      el.classList.remove("dragging");
      place(name, d.from[0], d.from[1]);
    });
  }

  function drop(name, x, y, from) {
    const id = S.nextId++;
    const rx = Math.round(x * 10000) / 10000;
    const ry = Math.round(y * 10000) / 10000;
    S.pending[name] = { id, from };
    metrics.drops.push({ id, animal: name, x: rx, y: ry, t: now() });
    send({ v: A.protocol, type: "child_move", id, animal: name, x: rx, y: ry });
  }

  function cancelDrag() {
    const d = S.drag;
    if (!d) return;
    S.drag = null;
    items[d.name].el.classList.remove("dragging");
  }

  // ------------------------------------------------------------------------- the server
  function connect() {
    const scheme = location.protocol === "https:" ? "wss" : "ws";
    const ws = new WebSocket(`${scheme}://${location.host}/ws`);
    S.ws = ws;
    ws.onopen = () => {
      const role = MODE === "play" ? "child" : "observer";
      ws.send(JSON.stringify({ v: A.protocol, type: "hello", role, name: `screen-${MODE}` }));
      S.connected = true;
      heartbeat();
    };
    ws.onmessage = (frame) => receive(JSON.parse(frame.data));
    ws.onclose = () => {
      S.connected = false;
      S.ws = null;
      cancelDrag();
      render();
      setTimeout(connect, 1000);
    };
  }

  function send(message) {
    if (S.ws && S.ws.readyState === WebSocket.OPEN) S.ws.send(JSON.stringify(message));
  }

  function heartbeat() {
    send({ v: A.protocol, type: "heartbeat", attending: document.visibilityState === "visible" });
  }
  setInterval(heartbeat, 500);
  document.addEventListener("visibilitychange", heartbeat);

  function receive(m) {
    if (m.type === "snapshot") {
      S.session = m.session;
      S.robot = null;
      S.pending = {};
      for (const ev of m.recent) onEvent(ev, false);
      if (m.view) onView(m.view);
      const waiting = m.view ? m.view.waiting : null;
      if (MODE === "play" && (waiting === "pre_test" || waiting === "post_test")) {
        const t = loadTest(waiting === "pre_test" ? "pre" : "post");
        if (t.sent) {
          // sent before the connection went: the session never took it, or it would not wait
          t.id = S.nextId++;
          send({ v: A.protocol, type: "knowledge_answers", id: t.id, phase: t.phase, answers: t.answers });
        }
      }
      render();
    } else if (m.type === "event") {
      onEvent(m.event, true);
    } else if (m.type === "view") {
      onView(m.view);
    } else if (m.type === "error" && m.re != null) {
      if (S.test && S.test.id === m.re) {
        S.test.sent = false; // not taken: the child can send it again
        S.shown = "";
        render();
      }
      for (const [name, p] of Object.entries(S.pending)) {
        if (p.id === m.re) {
          delete S.pending[name];
          const v = S.view;
          const at = v && v.positions[name] ? v.positions[name] : p.from;
          bounceTo(name, at[0], at[1]);
        }
      }
    }
  }

  function onView(v) {
    S.view = v;
    S.clock = { t: v.t, at: performance.now() };
    if (v.round !== S.round) S.round = v.round;
    const before = v.round < 1; // before the first round the board is set out, full and alive
    for (const [name, it] of Object.entries(items)) {
      const e = before ? 1 : (v.energies[name] ?? 0);
      it.energy = e;
      it.alive = before || v.alive.includes(name);
      it.el.classList.toggle("dead", it.spec.kind === "animal" && !it.alive);
      it.el.classList.toggle("eaten", it.spec.kind === "plant" && !it.alive);
      if (it.fill) {
        it.fill.style.width = `${clamp(e, 0, 1) * 100}%`;
        it.fill.style.background = energyColour(e);
      }
      if (followsView(name) && v.positions[name]) place(name, ...v.positions[name]);
    }
    if (S.robot && v.robot_action == null && !S.robot.reported) endRobot();
    hud();
    render();
  }

  function followsView(name) {
    if (S.drag && S.drag.name === name) return false;
    if (S.pending[name]) return false;
    if (S.robot && S.robot.subject === name && S.robot.moving) return false;
    return !items[name].el.classList.contains("bouncing");
  }

  function onEvent(ev, live) {
    switch (ev.type) {
      case "session_start":
        S.session = ev;
        S.over = false;
        S.roundPoints = {};
        break;
      case "round_start":
        S.round = ev.round;
        S.robot = null;
        S.pending = {};
        endRobotLook();
        for (const [name, at] of Object.entries(ev.game.positions)) place(name, at[0], at[1]);
        break;
      case "child_move":
        if (S.pending[ev.animal]) {
          const p = S.pending[ev.animal];
          delete S.pending[ev.animal];
          if (live) metrics.echoes.push({ id: p.id, seq: ev.seq, t: now() });
        }
        break;
      case "game":
        onGame(ev, live);
        break;
      case "execute":
        startRobot(ev, live);
        break;
      case "robot_done":
      case "robot_failed":
      case "robot_interrupted":
        if (S.robot) S.robot.reported = true;
        endRobot();
        break;
      case "round_end":
        S.roundPoints[ev.round] = ev.points;
        S.robot = null;
        endRobotLook();
        cancelDrag();
        if (live) chime("end");
        break;
      case "knowledge_test":
        if (S.test && S.test.phase === ev.phase) finishTest();
        break;
      case "session_end":
        S.over = true;
        break;
      default:
        break;
    }
    if (live) render();
  }

  function onGame(ev, live) {
    const [a, b] = ev.items;
    if (ev.kind === "move") {
      if (ev.by === "bounce") {
        bounceTo(a, ev.x, ev.y);
      } else if (!(S.drag && S.drag.name === a)) {
        place(a, ev.x, ev.y);
      }
      return;
    }
    if (!live) return;
    if (ev.kind === "eat") {
      flash(a, "yum");
      flash(b, "bitten");
      chime("eat");
    } else if (ev.kind === "failed_interaction") {
      flash(a, "yuck");
      flash(b, "yuck");
      chime("fail");
    } else if (ev.kind === "death") {
      flash(a, "dies");
      chime("death");
    }
  }

  function flash(name, kind) {
    const it = items[name];
    if (!it) return;
    const mark = document.createElement("div");
    mark.className = `mark ${kind}`;
    mark.innerHTML = kind === "yuck" ? ICON.cross : kind === "yum" ? ICON.heart : "";
    it.el.appendChild(mark);
    it.el.classList.add(`is-${kind}`);
    setTimeout(() => {
      mark.remove();
      it.el.classList.remove(`is-${kind}`);
    }, 1200);
  }

  function bounceTo(name, x, y) {
    const el = items[name].el;
    el.classList.add("bouncing");
    // the browser draws the drop first, then the way back
    requestAnimationFrame(() => {
      place(name, x, y);
      setTimeout(() => el.classList.remove("bouncing"), 520);
    });
  }

  // ------------------------------------------------------------------------- the robot
  function roundTime() {
    const v = S.view;
    if (!v) return 0;
    const frozen = v.paused || v.waiting != null || v.over;
    const wall = Math.min((performance.now() - S.clock.at) / 1000, 0.25);
    return S.clock.t + (frozen ? 0 : wall);
  }

  function startRobot(ev, live) {
    const [kind, subject] = ev.action.split(":");
    endRobotLook();
    const moving = A.move_kinds.includes(kind) && ev.destination != null;
    S.robot = {
      seq: ev.seq,
      kind,
      subject: subject ?? null,
      t: ev.t,
      duration: Math.max(ev.duration, 0.001),
      moving,
      from: subject && items[subject] ? items[subject].at.slice() : null,
      to: ev.destination,
      reported: false,
    };
    robotBox.classList.add("busy");
    if (S.drag && S.drag.name === subject && moving) {
      const d = S.drag;
      cancelDrag();
      place(d.name, d.from[0], d.from[1]);
      S.robot.from = d.from.slice();
    }
    if (subject && items[subject]) {
      items[subject].el.classList.add(moving ? "held" : "pulse");
      if (moving) {
        hand.classList.add("on");
        placeHand(...items[subject].at);
      }
    }
    if (ev.utterance) say(ev.utterance, ev.duration, live && !ev.performed_by);
    if (live) {
      requestAnimationFrame(() => metrics.robot.push({ seq: ev.seq, kind, t: now() }));
    }
    if (moving) requestAnimationFrame(animateRobot);
  }

  function animateRobot() {
    const r = S.robot;
    if (!r || !r.moving || r.reported) return;
    const p = clamp((roundTime() - r.t) / r.duration, 0, 1);
    const e = p < 0.5 ? 2 * p * p : 1 - (-2 * p + 2) ** 2 / 2; // ease in and out
    const x = r.from[0] + (r.to[0] - r.from[0]) * e;
    const y = r.from[1] + (r.to[1] - r.from[1]) * e;
    place(r.subject, x, y);
    requestAnimationFrame(animateRobot);
  }

  function endRobot() {
    const r = S.robot;
    S.robot = null;
    endRobotLook();
    if (r) hideCaption(1500);
    const v = S.view;
    if (r && r.subject && v && v.positions[r.subject] && followsView(r.subject)) {
      place(r.subject, ...v.positions[r.subject]);
    }
  }

  function endRobotLook() {
    robotBox.classList.remove("busy");
    hand.classList.remove("on");
    for (const it of Object.values(items)) it.el.classList.remove("held", "pulse");
  }

  // The caption stays while the robot acts, and a moment after (so it can be read to the end).
  let captionTimer = 0;
  function say(text, duration, aloud) {
    caption.textContent = text;
    robotBox.classList.add("speaking");
    hideCaption(Math.max(duration, 2.5) * 4000); // at the latest, should the end never come
    if (aloud && MODE === "play") speak(text);
  }

  function hideCaption(afterMs) {
    clearTimeout(captionTimer);
    captionTimer = setTimeout(() => robotBox.classList.remove("speaking"), afterMs);
  }

  function speak(text) {
    if (!("speechSynthesis" in window)) return;
    try {
      window.speechSynthesis.cancel();
      const u = new SpeechSynthesisUtterance(text);
      u.rate = 0.95;
      window.speechSynthesis.speak(u);
    } catch (e) {
      // no voice here: the caption says it
    }
  }

  // ------------------------------------------------------------------------- sounds
  let audio = null;
  function chime(kind) {
    if (MODE !== "play") return;
    try {
      audio = audio || new AudioContext();
      const notes = { eat: [660, 880], fail: [300, 200], death: [330, 220, 165], end: [523, 659, 784] };
      const t0 = audio.currentTime;
      (notes[kind] || []).forEach((f, k) => {
        const o = audio.createOscillator();
        const g = audio.createGain();
        o.frequency.value = f;
        g.gain.setValueAtTime(0.12, t0 + k * 0.12);
        g.gain.exponentialRampToValueAtTime(0.001, t0 + k * 0.12 + 0.2);
        o.connect(g).connect(audio.destination);
        o.start(t0 + k * 0.12);
        o.stop(t0 + k * 0.12 + 0.22);
      });
    } catch (e) {
      // no sound here
    }
  }

  // ------------------------------------------------------------------------- points and lives
  function hud() {
    const v = S.view;
    if (!v) return;
    document.querySelector("#points b").textContent = String(Math.round(v.points));
    const toEnd = S.session && S.session.rules ? S.session.rules.deaths_to_end : 3;
    const dead = v.round < 1 ? 0 : v.animals.filter((a) => !v.alive.includes(a)).length;
    const lives = document.getElementById("lives");
    if (lives.childElementCount !== toEnd) {
      lives.innerHTML = "";
      for (let k = 0; k < toEnd; k++) {
        const h = document.createElement("span");
        h.className = "icon life";
        h.innerHTML = ICON.heart;
        lives.appendChild(h);
      }
    }
    [...lives.children].forEach((h, k) => h.classList.toggle("lost", k >= toEnd - dead));
  }

  // ------------------------------------------------------------------------- screens
  function storageKey(what) {
    const s = S.session || {};
    return `sandtray:${location.port}:${s.seed}:${s.scenario}:${what}`;
  }

  function started() {
    return sessionStorage.getItem(storageKey("started")) === "1";
  }

  function wanted() {
    if (!S.connected) return "connecting";
    const v = S.view;
    if (!S.session || !v) return "waiting";
    if (S.over || v.over) return "end";
    if (v.waiting === "child_screen") return "away";
    if (v.waiting === "pre_test" || v.waiting === "post_test") {
      if (MODE === "watch") return "watch-test";
      const phase = v.waiting === "pre_test" ? "pre" : "post";
      if (phase === "pre" && !started()) return "start";
      if (S.test && S.test.sent) return "checking";
      return `test-${phase}`;
    }
    if (v.waiting === "child_ready") {
      if (MODE === "watch") return "watch-ready";
      return v.round <= 1 ? "ready" : "between";
    }
    if (v.paused) return "pause";
    return "";
  }

  function render() {
    const want = wanted();
    document.body.dataset.screen = want || "play";
    if (want === S.shown && !want.startsWith("test-")) return;
    if (want.startsWith("test-")) {
      renderTest(want.slice(5));
      S.shown = want;
      return;
    }
    S.shown = want;
    overlay.innerHTML = "";
    overlay.className = want ? `show ${want}` : "";
    if (!want) return;
    const card = div("card");
    overlay.appendChild(card);
    if (want === "connecting" || want === "waiting") {
      card.append(big(ICON.robot, "robot-big"), dots());
    } else if (want === "start") {
      card.append(big(ICON.robot, "robot-big wave"));
      card.append(button("play", ICON.play, "Start", () => {
        sessionStorage.setItem(storageKey("started"), "1");
        speak("Hello! First, show me what the animals eat.");
        render();
      }));
    } else if (want === "ready") {
      card.append(demo(), button("play", ICON.play, "Play", ready));
    } else if (want === "between") {
      const last = S.roundPoints[S.view.round - 1];
      card.append(roundDots(S.view.round - 1), pointsLine(last));
      card.append(button("play", ICON.play, "Play again", ready));
    } else if (want === "end") {
      const total = Object.values(S.roundPoints).reduce((a, b) => a + b, 0);
      card.append(big(ICON.trophy, "trophy"), pointsLine(total), big(ICON.robot, "robot-big wave"));
    } else if (want === "pause") {
      card.append(big(ICON.pause, "pause"));
    } else if (want === "checking") {
      card.append(big(ICON.robot, "robot-big"), dots());
    } else if (want === "away") {
      card.append(big(ICON.pause, "pause"), text("The child's screen is away."));
    } else if (want === "watch-test") {
      card.append(big(ICON.robot, "robot-big"), text("The child is answering the test."));
    } else if (want === "watch-ready") {
      card.append(big(ICON.play, "play-big"), text("Waiting for the child to tap play."));
    }
  }

  function ready() {
    send({ v: A.protocol, type: "child_ready", id: S.nextId++ });
  }

  function div(cls) {
    const d = document.createElement("div");
    d.className = cls;
    return d;
  }

  function big(svg, cls) {
    const d = div(`big ${cls}`);
    d.innerHTML = svg;
    return d;
  }

  function text(words) {
    const p = document.createElement("p");
    p.textContent = words;
    return p;
  }

  function dots() {
    return div("dots");
  }

  function button(cls, svg, label, onTap) {
    const b = document.createElement("button");
    b.className = `tap ${cls}`;
    b.setAttribute("aria-label", label);
    b.innerHTML = svg;
    b.addEventListener("click", onTap);
    return b;
  }

  function pointsLine(points) {
    const d = div("score");
    d.innerHTML = ICON.star;
    const b = document.createElement("b");
    b.textContent = points == null ? "" : String(Math.round(points));
    d.appendChild(b);
    return d;
  }

  function roundDots(done) {
    const d = div("rounds");
    const n = S.view ? S.view.rounds : 0;
    for (let k = 1; k <= n; k++) {
      const s = document.createElement("span");
      s.className = k <= done ? "done" : "";
      s.innerHTML = ICON.star;
      d.appendChild(s);
    }
    return d;
  }

  function demo() {
    // a finger takes an animal to its food, a plant if it eats one: the game, shown without words
    const d = div("demo");
    const eats = S.session && S.session.web ? S.session.web.eats : {};
    const plants = new Set(A.items.filter((i) => i.kind === "plant").map((i) => i.species));
    const links = A.test.flatMap((q) => (eats[q.animal] || []).map((food) => [q.animal, food]));
    const [animal, food] = links.find(([, f]) => plants.has(f)) || links[0] || [null, null];
    const a = div("demo-animal");
    a.innerHTML = animal ? A.species[animal] : "";
    const f = div("demo-food");
    f.innerHTML = food ? A.species[food] : "";
    const finger = div("demo-finger");
    finger.innerHTML = ICON.hand;
    d.append(f, a, finger);
    return d;
  }

  // ------------------------------------------------------------------------- the knowledge test
  function loadTest(phase) {
    if (S.test && S.test.phase === phase) return S.test;
    const stored = sessionStorage.getItem(storageKey(`test-${phase}`));
    S.test = stored ? JSON.parse(stored) : { phase, index: 0, answers: {}, sent: false };
    return S.test;
  }

  function saveTest() {
    sessionStorage.setItem(storageKey(`test-${S.test.phase}`), JSON.stringify(S.test));
  }

  function finishTest() {
    sessionStorage.removeItem(storageKey(`test-${S.test.phase}`));
    S.test = null;
  }

  function renderTest(phase) {
    const t = loadTest(phase);
    const q = A.test[t.index];
    const fresh = S.shown !== `test-${phase}` || overlay.dataset.index !== String(t.index);
    if (!fresh) return;
    overlay.innerHTML = "";
    overlay.className = `show test ${phase}`;
    overlay.dataset.index = String(t.index);
    const card = div("card test-card");
    const head = div("question");
    const animal = big(A.species[q.animal] || "", "animal");
    animal.dataset.animal = q.animal;
    const listen = button("listen", ICON.speaker, "Hear the question", () => ask(q.animal));
    const words = text(`What does the ${q.animal} eat?`);
    head.append(animal, words, listen);
    const grid = div("options");
    const marked = new Set(t.answers[q.animal] || []);
    for (const option of q.options) {
      const b = document.createElement("button");
      b.className = "option";
      b.dataset.option = option;
      b.setAttribute("aria-label", option);
      b.setAttribute("aria-pressed", String(marked.has(option)));
      b.innerHTML = (A.species[option] || "") + ICON.tick;
      b.addEventListener("click", () => {
        if (marked.has(option)) marked.delete(option);
        else marked.add(option);
        b.setAttribute("aria-pressed", String(marked.has(option)));
        t.answers[q.animal] = q.options.filter((o) => marked.has(o));
        saveTest();
      });
      grid.appendChild(b);
    }
    const foot = div("steps");
    const back = button("back", ICON.back, "Back", () => {
      t.index = Math.max(0, t.index - 1);
      saveTest();
      renderTest(phase);
    });
    back.disabled = t.index === 0;
    const progress = div("progress");
    A.test.forEach((_, k) => {
      const s = document.createElement("span");
      s.className = k < t.index ? "done" : k === t.index ? "now" : "";
      progress.appendChild(s);
    });
    const last = t.index === A.test.length - 1;
    const next = button(
      last ? "done" : "next",
      last ? ICON.tick : ICON.play,
      last ? "Done" : "Next",
      () => {
        if (!last) {
          t.index += 1;
          saveTest();
          renderTest(phase);
          return;
        }
        t.sent = true;
        t.id = S.nextId++;
        saveTest();
        send({ v: A.protocol, type: "knowledge_answers", id: t.id, phase, answers: t.answers });
        render();
      },
    );
    foot.append(back, progress, next);
    card.append(head, grid, foot);
    overlay.appendChild(card);
    ask(q.animal);
  }

  function ask(animal) {
    speak(`What does the ${animal} eat? Tap all its food.`);
  }

  // ------------------------------------------------------------------------- start
  if (location.search.includes("token=")) {
    // the cookie carries the token from now on: keep it out of the address bar and of history
    history.replaceState(null, "", location.pathname);
  }
  render();
  connect();
})();
