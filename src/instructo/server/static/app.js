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
  if (terminal && task.frame_url && task.seq >= state.frameSeq) showFrame(task);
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
  $("#history-count").textContent = `${state.tasks.size} shown`;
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
  scheduleTree(busy ? 600 : 4000);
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
      caption.replaceChildren(badge, document.createTextNode(frame.task ? `${frame.task}, robot time ${frame.robot_time.toFixed(1)} s` : "the scene now"));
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

// --- the behaviour tree ------------------------------------------------------------------------------

let treeTimer = null;
let treeDelay = 4000;

function scheduleTree(delay) {
  if (treeTimer !== null && delay >= treeDelay) return;
  treeDelay = delay;
  clearTimeout(treeTimer);
  treeTimer = setTimeout(loadTree, delay);
}

async function loadTree() {
  treeTimer = null;
  if (!document.hidden) {
    try {
      const tree = await api("/api/tree");
      $("#tree").replaceChildren(treeList(tree.nodes));
      $("#tree-note").textContent = tree.running_signature
        ? `running ${tree.running_signature}${tree.steps > 1 ? `, step ${tree.step + 1} of ${tree.steps}` : ""}`
        : `idle${tree.queued ? `, ${tree.queued} queued` : ""}`;
    } catch (error) {
      $("#tree-note").textContent = error.message;
    }
  }
  scheduleTree(treeDelay);
}

function treeList(node) {
  const list = document.createElement("ul");
  list.appendChild(treeItem(node));
  return list;
}

function treeItem(node) {
  const item = document.createElement("li");
  item.className = node.status;
  const line = document.createElement("span");
  line.className = "node";
  line.title = node.status;
  const dot = Object.assign(document.createElement("span"), { className: "st" });
  const name = Object.assign(document.createElement("span"), { className: "name", textContent: node.name });
  line.append(dot, name);
  if (node.kind !== "behaviour") line.appendChild(Object.assign(document.createElement("span"), { className: "kind", textContent: node.kind }));
  if (node.message && node.status !== "INVALID") line.appendChild(Object.assign(document.createElement("span"), { className: "msg", textContent: node.message }));
  item.appendChild(line);
  if (node.children.length) {
    const children = document.createElement("ul");
    for (const child of node.children) children.appendChild(treeItem(child));
    item.appendChild(children);
  }
  return item;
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
  for (const example of document.querySelectorAll(".example")) example.addEventListener("click", () => insert(example.textContent));
  input.focus();

  try {
    const info = await api("/api/info");
    for (const command of info.commands) state.commands.set(command.name, command);
    addSteppingButtons();
    $("#agent").textContent = `${info.agent} · ${info.robot || "no robot here"} · v${info.version}`;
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
