// instructo's page: a console for instructions, the camera, the task history, the behaviour
// tree, the skill library and the scene, kept live by the service's WebSocket stream.
// Plain DOM, no build step. Text from the service is always set as text, never as HTML.
"use strict";

const $ = (selector) => document.querySelector(selector);
const HISTORY_KEY = "instructo.console.history";
const MAX_ROWS = 300;
// This page's session: the service writes it on the tasks sent from here, so show_last_n_tasks and
// save_last_n_tasks typed here read this page's own tasks (everyone=True: every session's).
const SESSION_ID = pageSession();

function pageSession() {
  let id = sessionStorage.getItem("instructo.session");
  if (!id) {
    id = `page-${Math.random().toString(36).slice(2, 12)}${Date.now().toString(36)}`;
    sessionStorage.setItem("instructo.session", id);
  }
  return id;
}

const state = {
  tasks: new Map(), // seq -> task
  cursor: null, // the stream cursor: largest task.updated seen
  frameSeq: 0, // the task whose frame is shown
  entries: new Map(), // seq -> console lines showing that task
  history: loadHistory(),
  historyIndex: null,
  draft: "",
  socket: null,
  retry: 0,
  commands: new Map(), // name -> the service's command table entry (/api/info): signature, traits
  opened: null, // the service's clock when this page opened (tasks ending after it show their frame)
  started: null, // when the service started: tasks before it are an earlier run's (maybe another scene)
  scene: null, // the scene the robot here runs
};

// What is special about a command comes from the service's table (its traits), never from its name.
function hasTrait(name, trait) {
  const command = state.commands.get(name);
  return Boolean(command && command.traits.includes(trait));
}

function commandWith(trait) {
  return [...state.commands.values()].find((command) => command.traits.includes(trait));
}

// --- talking to the service ------------------------------------------------------------------

async function api(path, options = {}) {
  const init = {
    credentials: "same-origin",
    headers: { Accept: "application/json", "X-Instructo-Session": SESSION_ID },
    ...options,
  };
  if (options.body !== undefined) {
    init.method = init.method || "POST";
    init.headers["Content-Type"] = "application/json";
    init.body = JSON.stringify(options.body);
  }
  let response;
  try {
    response = await fetch(path, init);
  } catch (error) {
    throw new Error("cannot reach the instructo service: is `instructo serve` still running?");
  }
  if (response.status === 401) {
    window.location.reload(); // the page asks for the token again
    throw new Error("the service asks for its token again");
  }
  const data = await response.json().catch(() => null);
  if (!response.ok) {
    const message = data && data.message ? data.message : `the service answered ${response.status}`;
    const error = new Error(message);
    error.kind = data && data.error;
    error.queued = (data && data.queued) || [];
    throw error;
  }
  return data;
}

function connectStream() {
  const scheme = location.protocol === "https:" ? "wss" : "ws";
  const since = state.cursor === null ? "" : `?since=${encodeURIComponent(state.cursor - 1)}`;
  const socket = new WebSocket(`${scheme}://${location.host}/api/stream${since}`);
  state.socket = socket;
  setConnection("connecting", "connecting…");
  socket.onopen = () => {
    state.retry = 0;
    setConnection("live", "live");
  };
  socket.onmessage = (message) => {
    const event = JSON.parse(message.data);
    if (event.type === "hello") {
      if (state.cursor === null) state.cursor = event.cursor;
    } else if (event.type === "task") {
      upsertTask(event.task);
    } else if (event.type === "tasks") {
      for (const task of event.tasks) upsertTask(task); // the replay after a reconnect, a page at a time
    } else if (event.type === "nodes") {
      heardNodes(event);
    } else if (event.type === "observation") {
      updateObservation(event.observation);
    } else if (event.type === "service") {
      if (event.graph === "unavailable") showError(`The knowledge graph is unavailable: ${event.message}`);
      else hideError();
    }
  };
  socket.onclose = () => {
    setConnection("down", "reconnecting…");
    const delay = Math.min(5000, 300 * 2 ** state.retry++);
    setTimeout(connectStream, delay);
  };
}

function setConnection(kind, text) {
  const conn = $("#conn");
  conn.dataset.state = kind;
  conn.textContent = text;
}

// --- tasks -------------------------------------------------------------------------------------

function upsertTask(task) {
  const before = state.tasks.get(task.seq);
  if (before && before.updated !== null && task.updated !== null && before.updated > task.updated) return;
  state.tasks.set(task.seq, task);
  if (task.updated !== null && (state.cursor === null || task.updated > state.cursor)) state.cursor = task.updated;
  renderRow(task, !before);
  updateEntry(task);
  const terminal = ["succeeded", "failed", "stopped"].includes(task.status);
  // The picture after a task only for one that ends while this page is open: on opening, the camera
  // shows the scene now (the live view), not the last frame some earlier session stored.
  if (terminal && task.frame_url && task.seq >= state.frameSeq && state.opened && task.updated >= state.opened) showFrame(task);
  if (live.task !== null && task.element_id === live.task) drawLive();
  if (terminal && (!before || before.status !== task.status)) {
    if (hasTrait(task.skill, "changes_library")) loadSkills();
    loadScene();
  }
  refreshBusy();
}

function renderRow(task, fresh) {
  const body = $("#history tbody");
  let row = body.querySelector(`tr[data-seq="${task.seq}"]`);
  if (!row) {
    row = document.createElement("tr");
    row.dataset.seq = String(task.seq);
    row.addEventListener("click", () => openReplay(task.seq));
    for (const name of ["seq", "time", "sig", "status", "duration num", "reason"]) {
      const cell = document.createElement("td");
      cell.className = name;
      row.appendChild(cell);
    }
    const after = [...body.rows].find((r) => Number(r.dataset.seq) < task.seq); // newest on top
    body.insertBefore(row, after || null);
    if (fresh) row.classList.add("fresh");
    while (body.rows.length > MAX_ROWS) body.deleteRow(body.rows.length - 1);
  }
  row.classList.toggle("mine", task.session === SESSION_ID);
  row.classList.toggle("earlier", state.started !== null && task.timestamp < state.started);
  row.title = `${task.session === SESSION_ID ? "this page's" : `sent by ${task.session || "an unnamed session"}`}${state.started !== null && task.timestamp < state.started ? ", before this service started" : ""}: click to replay it`;
  row.classList.toggle("meta", !task.frame_url && !["queued", "running"].includes(task.status) && task.steps.length === 0);
  const cells = row.cells;
  cells[0].textContent = task.seq;
  cells[1].textContent = clock(task.timestamp);
  cells[2].textContent = task.signature;
  cells[3].replaceChildren(pill(task.status));
  if (task.undone_by !== null && task.undone_by !== undefined) {
    const undone = pill("undone");
    undone.textContent = `undone by #${task.undone_by}`;
    cells[3].append(" ", undone);
  }
  cells[4].textContent = task.duration === null ? "" : `${task.duration.toFixed(1)} s`;
  cells[5].textContent = task.reason;
  const warnings = task.warnings || [];
  if (warnings.length) {
    const note = document.createElement("div");
    note.className = "warning";
    note.textContent = `warning: ${warnings.join("; ")}`;
    cells[5].appendChild(note);
  }
  $("#history-empty").hidden = true;
  const mine = [...state.tasks.values()].filter((t) => t.session === SESSION_ID).length;
  $("#history-count").textContent = `every session's on ${state.agentName || "this robot"}: ${state.tasks.size} shown, ${mine} from this page (marked ●)`;
}

function pill(status) {
  const span = document.createElement("span");
  span.className = `pill ${status}`;
  span.textContent = status;
  return span;
}

function clock(epochSeconds) {
  return new Date(epochSeconds * 1000).toLocaleTimeString([], { hour12: false });
}

function refreshBusy() {
  const busy = [...state.tasks.values()].some((t) => t.status === "running" || t.status === "queued");
  $("#stop").classList.toggle("busy", busy);
}

// --- the camera ----------------------------------------------------------------------------------

function showFrame(task) {
  state.frameSeq = task.seq;
  const img = $("#frame");
  img.src = task.frame_url;
  img.dataset.seq = String(task.seq);
  img.hidden = false;
  $("#live").hidden = true; // the picture after the task replaces the live one
  $("#frame-empty").hidden = true;
  $("#frame-caption").textContent = `after #${task.seq} ${task.signature}: ${task.status}`;
}

// The live view: while a task runs the service streams the camera (a JSON header, then the JPEG).
function connectLive() {
  const scheme = location.protocol === "https:" ? "wss" : "ws";
  const socket = new WebSocket(`${scheme}://${location.host}/api/live`);
  socket.binaryType = "blob";
  let header = null;
  socket.onmessage = (message) => {
    if (typeof message.data === "string") {
      header = JSON.parse(message.data);
      if (header.type === "unavailable") socket.onclose = null; // no camera here: do not retry
      return;
    }
    if (!header || header.type !== "frame") return;
    const frame = header;
    header = null;
    const live = $("#live");
    const previous = live.dataset.url;
    live.dataset.url = URL.createObjectURL(message.data);
    live.src = live.dataset.url;
    if (previous) URL.revokeObjectURL(previous);
    live.dataset.seq = String(frame.seq);
    live.dataset.moving = String(frame.moving);
    live.dataset.received = String(Number(live.dataset.received || 0) + 1);
    // Over the picture after a task, only while a later task runs (a late frame of the task that
    // ended, or of one the page has not yet seen end, must not hide its picture again).
    const running = [...state.tasks.values()].some((t) => t.status === "running" && t.seq > state.frameSeq);
    if ((frame.moving && running) || $("#frame").hidden) {
      live.hidden = false;
      $("#frame").hidden = true;
      $("#frame-empty").hidden = true;
      const caption = $("#frame-caption");
      const badge = Object.assign(document.createElement("span"), { className: "live-badge", textContent: "● live " });
      const scene = state.scene ? ` (scene ${state.scene})` : "";
      caption.replaceChildren(badge, document.createTextNode(frame.task ? `${frame.task}, robot time ${frame.robot_time.toFixed(1)} s${scene}` : `the scene now${scene}`));
    }
  };
  socket.onclose = () => setTimeout(connectLive, 2000);
}

// --- the console -------------------------------------------------------------------------------

function logEntry(text) {
  const entry = document.createElement("div");
  entry.className = "entry";
  const cmd = document.createElement("div");
  cmd.className = "cmd";
  cmd.textContent = text;
  entry.appendChild(cmd);
  $("#log").appendChild(entry);
  scrollLog();
  return entry;
}

function addOut(entry, text, kind = "") {
  const out = document.createElement("div");
  out.className = `out ${kind}`;
  out.textContent = text;
  entry.appendChild(out);
  scrollLog();
  return out;
}

function scrollLog() {
  const log = $("#log");
  log.scrollTop = log.scrollHeight;
}

function describe(task) {
  let text = `#${task.seq} ${task.status}`;
  if (task.reason) text += `: ${task.reason}`;
  if (task.duration !== null && task.status !== "queued") text += ` (${task.duration.toFixed(1)} s)`;
  const value = task.value;
  if (value && Array.isArray(value.centroid) && Array.isArray(value.key_point)) {
    // what locate() saw, in cm like the instructions
    text += ` · ${value.name} at ${value.centroid.map(cm).join(", ")} cm, key point ${value.key_point.map(cm).join(", ")} cm`;
  }
  if ((task.warnings || []).length) text += `; warning: ${task.warnings.join("; ")}`;
  return text;
}

function updateEntry(task) {
  const out = state.entries.get(task.seq);
  if (!out) return;
  out.textContent = describe(task);
  out.className = `out ${task.status === "succeeded" ? "good" : ["failed", "stopped"].includes(task.status) ? "bad" : ""}`;
}

// Text that looks like Python goes to the instruction parser (which says precisely what it refuses);
// anything else is plain English, translated first.
const PYTHON = /[()=[\]{};]|^\s*(import|from|for|while|def|class|lambda|with|if|del|raise|return|try|async|await|global)\b/;

async function translate(entry, text) {
  const translation = await api("/api/translate", { body: { text } });
  if (!translation.calls.length) {
    let message = `not understood: ${translation.reason}`;
    if (translation.candidates.length) message += ` (did you mean: ${translation.candidates.join(" | ")}?)`;
    addOut(entry, message, "bad");
    showError(message);
    for (const candidate of translation.candidates) {
      const pick = Object.assign(document.createElement("button"), { className: "candidate", textContent: candidate });
      pick.addEventListener("click", () => { $("#input").value = candidate; $("#input").focus(); });
      entry.appendChild(pick);
    }
    return null;
  }
  addOut(entry, `means: ${translation.calls.join("; ")}`, "means");
  return translation.calls.join("\n");
}

async function run(text) {
  const entry = logEntry(text);
  remember(text);
  hideError();
  try {
    if (!PYTHON.test(text)) {
      text = await translate(entry, text);
      if (text === null) return;
    }
    const data = await api("/api/execute", { body: { text } });
    for (const result of data.results) {
      if (result.kind === "task") {
        const task = state.tasks.get(result.task.seq) || result.task;
        const out = addOut(entry, describe(task));
        state.entries.set(task.seq, out);
        upsertTask(result.task);
      } else if (result.kind === "table") {
        entry.appendChild(smallTable(result.table));
        if (result.table.columns.includes("kind")) loadSkills();
      } else {
        addOut(entry, JSON.stringify(result.state, null, 1));
      }
    }
  } catch (error) {
    for (const task of error.queued || []) {
      state.entries.set(task.seq, addOut(entry, describe(task)));
      upsertTask(task);
    }
    addOut(entry, error.message, "bad");
    showError(error.message);
  }
}

function smallTable(table) {
  const element = document.createElement("table");
  const head = element.createTHead().insertRow();
  for (const column of table.columns) head.appendChild(Object.assign(document.createElement("th"), { textContent: column }));
  const body = element.createTBody();
  for (const row of table.rows) {
    const tr = body.insertRow();
    for (const column of table.columns) {
      const value = row[column];
      tr.insertCell().textContent = typeof value === "number" && !Number.isInteger(value) ? value.toFixed(1) : value ?? "";
    }
  }
  if (!table.rows.length) body.insertRow().insertCell().textContent = "(none)";
  return element;
}

function loadHistory() {
  try {
    const saved = JSON.parse(localStorage.getItem(HISTORY_KEY) || "[]");
    return Array.isArray(saved) ? saved.filter((x) => typeof x === "string") : [];
  } catch (error) {
    return [];
  }
}

function remember(text) {
  if (state.history[state.history.length - 1] !== text) state.history.push(text);
  state.history = state.history.slice(-200);
  state.historyIndex = null;
  try {
    localStorage.setItem(HISTORY_KEY, JSON.stringify(state.history));
  } catch (error) {
    /* private mode: history lasts as long as the page */
  }
}

function browseHistory(step) {
  const input = $("#input");
  if (!state.history.length) return false;
  if (state.historyIndex === null) {
    if (step > 0) return false;
    state.draft = input.value;
    state.historyIndex = state.history.length;
  }
  const next = state.historyIndex + step;
  if (next < 0) return true;
  if (next >= state.history.length) {
    state.historyIndex = null;
    input.value = state.draft;
  } else {
    state.historyIndex = next;
    input.value = state.history[next];
  }
  autosize();
  input.setSelectionRange(input.value.length, input.value.length);
  return true;
}

function autosize() {
  const input = $("#input");
  input.style.height = "auto";
  input.style.height = `${input.scrollHeight + 2}px`;
}

function insert(text) {
  const input = $("#input");
  input.value = text;
  autosize();
  input.focus();
}

// --- stop, and the stepping buttons -------------------------------------------------------------------

async function runControl(command) {
  const entry = logEntry(`${command.name}()`);
  try {
    const task = await api(`/api/commands/${command.name}`, { method: "POST", body: {} });
    state.entries.set(task.seq, addOut(entry, describe(task)));
    upsertTask(task);
  } catch (error) {
    addOut(entry, error.message, "bad");
    showError(error.message);
  }
}

async function stopRobot() {
  const stop = commandWith("stops");
  if (stop) await runControl(stop);
}

// A button for each command that holds or steps the running task (its "stepping" trait), before Stop.
function addSteppingButtons() {
  for (const command of [...state.commands.values()].filter((c) => c.traits.includes("stepping"))) {
    const button = Object.assign(document.createElement("button"), {
      type: "button",
      className: "stepping",
      textContent: command.name,
      title: command.doc.split("\n\n")[0].replace(/\s+/g, " "),
    });
    button.dataset.command = command.name;
    button.addEventListener("click", () => runControl(command));
    $("#stop").before(button);
  }
}

// --- the behaviour tree, live ------------------------------------------------------------------------
// The tree's shape comes from /api/tree once (and when a task begins); every node's status after
// that from the stream's "nodes" messages: the controller's recording as it is made, changes only.
// The task's steps (Algorithm 1's) are listed above the tree, finished ones collapsed to a line; a
// click on a step (or on a node that ran in it) sets break_before on it through its command.

const live = {
  shape: null, // /api/tree's nodes: the main tree with every node, before any ran
  info: null, // the rest of /api/tree: skill, step_names, paused, breakpoints
  task: null, // element id of the task shown
  events: new Map(), // index -> event, of that task
  open: new Map(), // step -> whether the user opened (true) or closed (false) it
  drawn: false,
};

async function loadTree() {
  try {
    const tree = await api("/api/tree");
    live.shape = tree.nodes;
    live.info = tree;
    drawLive();
  } catch (error) {
    $("#tree-note").textContent = error.message;
  }
}

function heardNodes(message) {
  if (message.task !== live.task) {
    live.task = message.task;
    live.events = new Map();
    live.open = new Map();
    loadTree(); // its skill and steps
  }
  for (const event of message.events) live.events.set(event.index, event);
  if (!live.drawn) {
    live.drawn = true;
    requestAnimationFrame(() => {
      live.drawn = false;
      drawLive();
    });
  }
}

function taskById(elementId) {
  return [...state.tasks.values()].find((t) => t.element_id === elementId);
}

function orderedEvents(events) {
  return [...events.values()].sort((a, b) => a.index - b.index);
}

// What each node's path last did: status, message, goal and step, after ``events`` in order.
function statusesAfter(events) {
  const nodes = new Map();
  for (const event of events) {
    if (event.kind === "control") continue;
    const before = nodes.get(event.path) || {};
    nodes.set(event.path, { ...event, goal: event.goal || (event.status === "invalid" ? before.goal : null) || before.goal || null });
  }
  return nodes;
}

function drawLive() {
  const events = orderedEvents(live.events);
  const task = live.task === null ? null : taskById(live.task);
  const info = live.info || {};
  const note = $("#tree-note");
  const paused = task && task.status === "paused";
  if (task) note.textContent = `#${task.seq} ${task.signature}: ${task.status}${paused && task.reason ? ` (${task.reason})` : ""}`;
  else note.textContent = info.running_signature ? `running ${info.running_signature}` : "idle: the tree of the next task shows here";
  $("#tree-panel").dataset.task = task ? String(task.seq) : "";
  $("#tree-panel").dataset.paused = String(Boolean(paused));
  const skill = (task && task.skill) || info.skill;
  const names = task && info.running_task === live.task ? info.step_names || [] : stepNamesFrom(events);
  $("#steps").replaceChildren(stepList(events, names, skill, task, info.breakpoints || []));
  if (live.shape) $("#tree").replaceChildren(statusTree(live.shape, statusesAfter(events), skill));
}

function stepNamesFrom(events) {
  const names = [];
  for (const event of events) if (event.step > 0) names[event.step - 1] = event.step_name;
  return names.map((name) => name || "");
}

function stepList(events, names, skill, task, breakpoints) {
  const list = document.createElement("ol");
  list.className = "steps";
  const current = events.length ? events[events.length - 1].step : 0;
  const ended = events.find((e) => e.kind === "control" && e.status === "ended");
  const failed = task && ["failed", "stopped"].includes(task.status);
  names.forEach((name, i) => {
    const step = i + 1;
    const mine = ownEvents(events, step);
    let status = "pending";
    if (step < current) status = "success";
    else if (step === current) status = ended ? (failed ? "failure" : "success") : task && task.status === "paused" ? "paused" : "running";
    const item = document.createElement("li");
    item.className = `step ${status}`;
    item.dataset.step = String(step);
    // the step that matters now is open, finished ones one line each, unless the user chose otherwise
    const open = live.open.has(step) ? live.open.get(step) : ["running", "paused", "failure"].includes(status);
    item.classList.toggle("open", open);
    const line = document.createElement("div");
    line.className = "line";
    const toggle = Object.assign(document.createElement("button"), { type: "button", className: "toggle", textContent: open ? "▾" : "▸", title: "show or hide the step's nodes" });
    toggle.addEventListener("click", (event) => {
      event.stopPropagation();
      live.open.set(step, !open);
      drawLive();
    });
    const broken = breakpoints.some((b) => b.startsWith(`${skill} step ${step} `));
    const mark = Object.assign(document.createElement("span"), { className: `bp${broken ? " set" : ""}`, title: broken ? "a breakpoint: the task pauses before this step" : "click to pause before this step" });
    line.append(toggle, mark, Object.assign(document.createElement("span"), { className: "num", textContent: String(step) }),
      Object.assign(document.createElement("span"), { className: "name", textContent: name }),
      Object.assign(document.createElement("span"), { className: "state", textContent: status }));
    const goal = mine.map((e) => e.goal).filter(Boolean).pop();
    if (goal) line.appendChild(Object.assign(document.createElement("span"), { className: "goal", textContent: goalText(goal) }));
    line.title = `step ${step} of ${skill}: click to pause before it (break_before)`;
    line.addEventListener("click", () => setBreak(skill, step));
    item.appendChild(line);
    if (open) {
      const detail = document.createElement("ul");
      for (const [path, node] of statusesAfter(mine)) {
        if (!["pre", "action", "post"].includes(node.kind)) continue;
        const row = document.createElement("li");
        row.className = `sn ${node.status.toUpperCase()}`;
        row.dataset.path = path;
        row.append(Object.assign(document.createElement("span"), { className: "st" }),
          Object.assign(document.createElement("span"), { className: "name", textContent: node.name }),
          Object.assign(document.createElement("span"), { className: "kind", textContent: node.kind }));
        if (node.message) row.appendChild(Object.assign(document.createElement("span"), { className: "msg", textContent: node.message }));
        if (node.goal) row.appendChild(Object.assign(document.createElement("span"), { className: "goal", textContent: goalText(node.goal) }));
        detail.appendChild(row);
      }
      if (!detail.children.length) detail.appendChild(Object.assign(document.createElement("li"), { className: "sn", textContent: "not begun" }));
      item.appendChild(detail);
    }
    list.appendChild(item);
  });
  return list;
}

// The events of step ``step``'s own run. The tick that sets a step up (the Custom Skill node) only
// ends the step before and resets the base skill's nodes, with the new step's number on them: the
// step runs from the next tick.
function ownEvents(events, step) {
  const mine = events.filter((e) => e.step === step && e.kind !== "control");
  return mine.length ? mine.filter((e) => e.tick !== mine[0].tick) : mine;
}

// What a node set its goal up from, in words and cm (the recording's ``goal``: metres, world frame).
function goalText(goal) {
  const parts = [];
  if (goal.from === "key_point") {
    let text = `from ${goal.object}'s ${goal.key_point || "key point"}`;
    if (goal.sighting && goal.sighting.source) text += ` (${goal.sighting.source} sighting${goal.sighting.centroid ? ` at ${goal.sighting.centroid.map(cm).join(", ")} cm` : ""})`;
    parts.push(text);
  } else if (goal.from === "tip") parts.push("from the tip");
  else if (goal.from === "target") parts.push("an absolute target");
  else if (goal.object) parts.push(`sees ${goal.object}`);
  if (Array.isArray(goal.target)) parts.push(`→ ${goal.target.slice(0, 3).map(cm).join(", ")} cm`);
  if (goal.suction !== undefined && goal.suction !== null) parts.push(`suction ${goal.suction ? "on" : "off"}`);
  return parts.join(" ");
}

async function setBreak(skill, step) {
  const command = state.commands.get("break_before");
  if (!command || !skill) return;
  const entry = logEntry(`break_before('${skill}', ${step})`);
  try {
    const task = await api(`/api/commands/${command.name}`, { method: "POST", body: { skill, step } });
    state.entries.set(task.seq, addOut(entry, describe(task)));
    upsertTask(task);
    setTimeout(loadTree, 300); // the breakpoints as the controller lists them
  } catch (error) {
    addOut(entry, error.message, "bad");
    showError(error.message);
  }
}

// The main tree: every node of /api/tree's shape, with the status the events gave it. A subtree in
// which nothing ran is one line (click its name to open it).
function statusTree(shape, statuses, skill) {
  const list = document.createElement("ul");
  list.appendChild(shapeItem(shape, "", statuses, skill));
  return list;
}

function shapeItem(node, parent, statuses, skill) {
  const path = parent ? `${parent}/${node.name}` : node.name;
  const heard = statuses.get(path);
  const status = (heard ? heard.status : "invalid").toUpperCase();
  const item = document.createElement("li");
  item.className = status;
  item.dataset.path = path;
  const line = document.createElement("span");
  line.className = "node";
  line.title = heard && heard.step ? `${status} in step ${heard.step}: click to pause before that step` : status;
  line.append(Object.assign(document.createElement("span"), { className: "st" }),
    Object.assign(document.createElement("span"), { className: "name", textContent: node.name }));
  if (node.kind !== "behaviour") line.appendChild(Object.assign(document.createElement("span"), { className: "kind", textContent: node.kind }));
  if (heard && heard.message && status !== "INVALID") line.appendChild(Object.assign(document.createElement("span"), { className: "msg", textContent: heard.message }));
  if (heard && heard.goal && status !== "INVALID") line.appendChild(Object.assign(document.createElement("span"), { className: "goal", textContent: goalText(heard.goal) }));
  if (heard && heard.step) line.addEventListener("click", () => setBreak(skill, heard.step));
  item.appendChild(line);
  if (node.children.length) {
    const ran = [...statuses.keys()].some((p) => p.startsWith(`${path}/`));
    const children = document.createElement("ul");
    for (const child of node.children) children.appendChild(shapeItem(child, path, statuses, skill));
    if (!ran && parent) {
      item.classList.add("folded");
      const more = Object.assign(document.createElement("button"), { type: "button", className: "unfold", textContent: `+${countNodes(node) - 1}` , title: "nothing ran here: show its nodes" });
      more.addEventListener("click", (event) => { event.stopPropagation(); item.classList.toggle("folded"); });
      line.appendChild(more);
    }
    item.appendChild(children);
  }
  return item;
}

function countNodes(node) {
  return 1 + node.children.reduce((sum, child) => sum + countNodes(child), 0);
}

// --- replay ---------------------------------------------------------------------------------------------
// A task from the history as a timeline (GET /api/tasks/{seq}/replay): its recorded status changes,
// the tip's path and the objects' poses from the graph's observations, and the frames kept around it.
// The slider's positions are the events, in the order they were recorded.

const replay = { data: null };

async function openReplay(seq) {
  const panel = $("#replay-panel");
  panel.hidden = false;
  panel.dataset.seq = String(seq);
  $("#replay-title").textContent = `#${seq}: loading…`;
  try {
    replay.data = await api(`/api/tasks/${seq}/replay`);
  } catch (error) {
    $("#replay-title").textContent = `#${seq}: ${error.message}`;
    return;
  }
  const data = replay.data;
  $("#replay-title").textContent = `#${data.task.seq} ${data.task.signature}: ${data.task.status}, ${data.events.length} changes, ${(data.end - data.start).toFixed(1)} s`;
  const slider = $("#replay-slider");
  slider.max = String(Math.max(0, data.events.length - 1));
  slider.value = "0";
  slider.disabled = data.events.length === 0;
  const list = $("#replay-events");
  list.replaceChildren();
  for (const event of data.events) {
    const item = document.createElement("li");
    item.dataset.index = String(event.index);
    item.className = `ev ${event.status}`;
    item.textContent = `${(event.time - data.start).toFixed(2)} s · ${event.step ? `step ${event.step} ` : ""}${event.name} ${event.status}${event.message ? ` · ${event.message}` : ""}`;
    item.title = event.path;
    item.addEventListener("click", () => { slider.value = String(data.events.indexOf(event)); showReplayAt(); });
    list.appendChild(item);
  }
  if (!data.events.length) list.appendChild(Object.assign(document.createElement("li"), { textContent: "no recording: the task never ran in the tree" }));
  panel.scrollIntoView({ block: "nearest" });
  showReplayAt();
}

function showReplayAt() {
  const data = replay.data;
  if (!data) return;
  const position = Number($("#replay-slider").value);
  const event = data.events[position];
  const at = event ? event.time : data.end;
  const panel = $("#replay-panel");
  panel.dataset.position = String(position);
  $("#replay-at").textContent = event
    ? `${position + 1}/${data.events.length} · ${(at - data.start).toFixed(2)} s · ${event.step ? `step ${event.step} '${event.step_name}' · ` : ""}${event.name} → ${event.status}`
    : "nothing recorded";
  for (const item of $("#replay-events").children) item.classList.toggle("now", item.dataset.index === String(event ? event.index : -1));
  const now = $("#replay-events .now");
  if (now) now.scrollIntoView({ block: "nearest" });
  // the frame: the last one kept at or before this moment (the scene before the task, then after it)
  const last = position === data.events.length - 1;
  const frames = data.frames.filter((f) => f.time <= at || (last && f.label === "after"));
  const frame = frames.length ? frames[frames.length - 1] : data.frames[0];
  const img = $("#replay-frame");
  if (frame) {
    if (img.dataset.url !== frame.url) { img.src = frame.url; img.dataset.url = frame.url; }
    img.hidden = false;
    img.dataset.label = frame.label;
    $("#replay-frame-caption").textContent = `${frame.label} the task (the frame saved after #${frame.seq})`;
  } else {
    img.hidden = true;
    $("#replay-frame-caption").textContent = "no camera frame kept for this task";
  }
  // the tree as it was then
  const statuses = statusesAfter(data.events.slice(0, position + 1));
  if (live.shape) $("#replay-tree").replaceChildren(statusTree(live.shape, statuses, data.task.skill));
  drawPoses(data, at);
}

function poseAt(observations, at) {
  let found = null;
  for (const observation of observations) {
    if (observation.timestamp <= at) found = observation;
    else break;
  }
  return found || observations[0] || null;
}

// A top view (x right, y up, cm) of the tip's path and the objects where they were at ``at``.
function drawPoses(data, at) {
  const svg = $("#replay-map");
  const NS = "http://www.w3.org/2000/svg";
  svg.replaceChildren();
  const agent = data.agent;
  const entries = Object.entries(data.observations).filter(([, obs]) => obs.length);
  const points = entries.flatMap(([, obs]) => obs.map((o) => o.translation));
  if (!points.length) return;
  const xs = points.map((p) => p[0]), ys = points.map((p) => p[1]);
  const pad = 0.05, minX = Math.min(...xs) - pad, maxX = Math.max(...xs) + pad, minY = Math.min(...ys) - pad, maxY = Math.max(...ys) + pad;
  const scale = Math.min(300 / (maxX - minX), 200 / (maxY - minY));
  const px = (p) => [(p[0] - minX) * scale + 10, (maxY - p[1]) * scale + 10];
  svg.setAttribute("viewBox", `0 0 ${(maxX - minX) * scale + 20} ${(maxY - minY) * scale + 20}`);
  const rows = [];
  for (const [entity, observations] of entries) {
    const pose = poseAt(observations, at);
    if (entity === agent) {
      const path = document.createElementNS(NS, "polyline");
      path.setAttribute("points", observations.filter((o) => o.timestamp <= at).map((o) => px(o.translation).join(",")).join(" "));
      path.setAttribute("class", "tip-path");
      svg.appendChild(path);
      const dot = document.createElementNS(NS, "circle");
      const [cx, cy] = px(pose.translation);
      Object.entries({ cx, cy, r: 5, class: "tip" }).forEach(([k, v]) => dot.setAttribute(k, String(v)));
      svg.appendChild(dot);
    } else {
      const box = document.createElementNS(NS, "rect");
      const [x, y] = px(pose.translation);
      Object.entries({ x: x - 6, y: y - 6, width: 12, height: 12, class: "object" }).forEach(([k, v]) => box.setAttribute(k, String(v)));
      const title = document.createElementNS(NS, "title");
      title.textContent = entity;
      box.appendChild(title);
      svg.appendChild(box);
      const label = document.createElementNS(NS, "text");
      label.setAttribute("x", String(x + 8));
      label.setAttribute("y", String(y + 4));
      label.textContent = entity;
      svg.appendChild(label);
    }
    rows.push([entity, pose]);
  }
  const body = $("#replay-poses tbody");
  body.replaceChildren();
  for (const [entity, pose] of rows) {
    const row = body.insertRow();
    row.dataset.name = entity;
    row.insertCell().textContent = entity;
    for (const value of pose.translation) Object.assign(row.insertCell(), { className: "num", textContent: cm(value) });
  }
}

// --- skills and scene ------------------------------------------------------------------------------

async function loadSkills() {
  try {
    const table = await api("/api/skills");
    const list = $("#skills");
    list.replaceChildren();
    for (const skill of table.rows) {
      const item = document.createElement("li");
      item.title = "click to put it in the console";
      const sig = Object.assign(document.createElement("span"), { className: "sig", textContent: skill.signature });
      const kind = Object.assign(document.createElement("span"), { className: `kind ${skill.kind}`, textContent: skill.kind });
      const desc = Object.assign(document.createElement("div"), { className: "desc", textContent: skill.description });
      item.append(sig, kind, desc);
      if (typeof skill.success_rate === "number") {
        const rate = Object.assign(document.createElement("span"), {
          className: "rate",
          textContent: `${Math.round(skill.success_rate * 100)}% of ${skill.evaluated_scenes} scenes`,
          title: "success rate of the last `instructo evaluate`",
        });
        kind.after(rate);
      }
      item.dataset.name = skill.name;
      item.addEventListener("click", () => insert(skill.signature));
      list.appendChild(item);
    }
  } catch (error) {
    showError(error.message);
  }
}

let sceneTimer = null;

function loadScene() {
  clearTimeout(sceneTimer);
  sceneTimer = setTimeout(async () => {
    try {
      renderScene(await api("/api/state"));
    } catch (error) {
      /* the stream's observations keep it fresh meanwhile */
    }
  }, 150);
}

const cm = (metres) => (metres === null || metres === undefined ? "" : (metres * 100).toFixed(1));

function renderScene(scene) {
  const robot = scene.robot;
  const tip = robot.tip_translation;
  $("#robot").replaceChildren(
    document.createTextNode("tip "),
    Object.assign(document.createElement("b"), { textContent: tip ? tip.map(cm).join(", ") : "unknown" }),
    document.createTextNode(` · vacuum ${robot.vacuum ? "on" : "off"}`),
    document.createTextNode(robot.held_object ? ` · holding ${robot.held_object}` : ""),
  );
  const body = $("#scene tbody");
  body.replaceChildren();
  for (const [name, object] of Object.entries(scene.objects)) {
    const row = body.insertRow();
    row.dataset.name = name;
    const label = row.insertCell();
    const swatch = Object.assign(document.createElement("span"), { className: "swatch" });
    swatch.style.background = object.color;
    label.append(swatch, document.createTextNode(name));
    for (const value of object.centroid) Object.assign(row.insertCell(), { className: "num", textContent: cm(value) });
    const held = row.insertCell();
    held.className = "held";
    held.textContent = object.held ? "held" : "";
  }
}

function updateObservation(observation) {
  const row = $(`#scene tbody tr[data-name="${CSS.escape(observation.entity)}"]`);
  if (row) {
    observation.translation.forEach((value, i) => {
      row.cells[i + 1].textContent = cm(value);
    });
    if (observation.held !== null) row.cells[4].textContent = observation.held ? "held" : "";
  } else if (observation.entity === $("#agent").dataset.name) {
    const bold = $("#robot b");
    if (bold) bold.textContent = observation.translation.map(cm).join(", ");
  }
}

// --- errors -----------------------------------------------------------------------------------------

function showError(message) {
  $("#error-text").textContent = message;
  $("#error").hidden = false;
}

function hideError() {
  $("#error").hidden = true;
}

// --- start ------------------------------------------------------------------------------------------

async function start() {
  const form = $("#console");
  const input = $("#input");
  form.addEventListener("submit", (event) => {
    event.preventDefault();
    const text = input.value.trim();
    if (!text) return;
    input.value = "";
    autosize();
    run(text);
  });
  input.addEventListener("keydown", (event) => {
    if (event.key === "Enter" && !event.shiftKey) {
      event.preventDefault();
      form.requestSubmit();
    } else if (event.key === "ArrowUp" && !input.value.slice(0, input.selectionStart).includes("\n")) {
      if (browseHistory(-1)) event.preventDefault();
    } else if (event.key === "ArrowDown" && !input.value.slice(input.selectionEnd).includes("\n")) {
      if (browseHistory(1)) event.preventDefault();
    }
  });
  input.addEventListener("input", autosize);
  document.addEventListener("keydown", (event) => {
    if (event.key === "Escape") {
      event.preventDefault();
      stopRobot();
    }
  });
  $("#stop").addEventListener("click", stopRobot);
  $("#error-close").addEventListener("click", hideError);
  $("#replay-slider").addEventListener("input", showReplayAt);
  $("#replay-close").addEventListener("click", () => { $("#replay-panel").hidden = true; replay.data = null; });
  for (const example of document.querySelectorAll(".example")) example.addEventListener("click", () => insert(example.textContent));
  input.focus();

  try {
    const info = await api("/api/info");
    for (const command of info.commands) state.commands.set(command.name, command);
    addSteppingButtons();
    state.opened = info.server_time;
    state.started = info.started;
    state.scene = info.scene;
    state.agentName = info.agent;
    $("#agent").textContent = `${info.agent} · ${info.robot || "no robot here"}${info.scene ? ` · scene ${info.scene}` : ""} · v${info.version}`;
    $("#agent").dataset.name = info.agent;
    document.title = `instructo · ${info.agent}`;
    if (info.meshcat_url) {
      const link = $("#meshcat");
      link.href = info.meshcat_url;
      link.hidden = false;
    }
    const tasks = await api("/api/tasks?n=100");
    for (const task of tasks) upsertTask(task);
    if (tasks.length === 0) state.cursor = info.server_time;
  } catch (error) {
    showError(error.message);
  }
  loadSkills();
  loadScene();
  loadTree();
  connectStream();
  connectLive();
}

start();
