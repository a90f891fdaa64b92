"""Every Cypher query instructo runs (the user's own, through ``instructo graph``, aside).

They are run and tested on FalkorDB, the one backend (``kg/backend.py``), and kept to plain
openCypher so that another Cypher database could run them. Rules kept here: parameters
everywhere; no map properties (maps are stored as JSON strings); no nested lists in properties (point lists
are stored flat, x1, y1, z1, x2, ...); no ``datetime()`` (epoch seconds as
floats plus an ISO string); no ``EXISTS {}`` and no ``=~``. FalkorDB has no
uniqueness constraints, so every write that must be unique checks for its
twin in the same (atomic) query, as ``WITH count(x) AS taken WHERE taken = 0`` (FalkorDB 4.16
pushes ``WITH x WHERE x IS NULL`` into the OPTIONAL MATCH and lets duplicates through).

Graph shape:

    (:Agent:Entity)   (:Object:Entity)   (:RetiredObject:Entity)  an object the robot's scene no longer has
    (:Skill)-[:HAS_CHILD {order}]->(:SkillNode)-[:HAS_CHILD {order}]->...   (both also :SkillPart)
    (:SkillNode)-[:INSTANCE_OF]->(:Skill)         (:Skill)-[:LEARNED_FROM {order}]->(:Tasked)
    (:ForgottenSkill:SkillPart)       a saved skill removed by forget_skill, its tree and edges kept
    (:Tasked)-[:ASSIGNED_TO]->(:Agent)   (:Tasked)-[:USES]->(:Skill)   (:Tasked)-[:ACTS_ON {role}]->(:Object)
    (:Observed)-[:OF]->(:Entity)   (:Observed)-[:NEXT]->(:Observed)   (:Entity)-[:LATEST]->(:Observed)
    (:Tasked {kind: 'control'})-[:UNDID]->(:Tasked)      (an undo; the undone task also carries undone_by: its seq)
    (:Tasked {skill: achieve})-[:PLANNED {order}]->(:Tasked)   (the tasks an achieve's plans made)
    (:Counter {name})-[:COUNT {value}]->(the same Counter)   the 'element' and 'task' counters
    (:RequestKey {key, fingerprint, request, created})   an idempotency key's binding, until it expires
    (:Tasked)-[:RECORDED {first}]->(:Recording {task, first, count, events_json, written})
                                        a batch of the task's tree status changes (NodeEvent), in order

A Tasked event's ``session`` is the session (or service client) that sent it.

Every node carries an ``element_id`` from one counter, so ids are unique across the graph and
Tasked ids give the order in which the graph received the tasks; Tasked events also carry a
dense ``seq`` (1, 2, 3, ...). A counter is a ``(:Counter {name})`` node whose value is on a
self-loop edge, ``(:Counter)-[:COUNT {value}]->(itself)`` (schema version 2; version 1 kept it
on the node): see ENSURE_COUNTERS for why.
"""

SCHEMA_VERSION = 2

#: (label, property) pairs that get an index.
INDEXES = (
    ("Entity", "name"),
    ("Agent", "name"),
    ("Object", "name"),
    ("Skill", "name"),
    ("SkillPart", "element_id"),
    ("Tasked", "element_id"),
    ("Tasked", "seq"),
    ("Tasked", "request_id"),
    ("Tasked", "updated"),
    ("Tasked", "frame"),
    ("Observed", "element_id"),
    ("RequestKey", "key"),
    ("RequestKey", "created"),
    ("Recording", "task"),
)

# 'element' numbers every node; 'task' numbers Tasked events densely (1, 2, 3, ...) so that the
# last n tasks are an index range, not a sort of all of them.
# The value lives on an edge, not on the Counter node: in FalkorDB 4.16 setting a property of an
# existing node, once any node has been created since the last such update (every write here
# creates nodes), costs server time that grows with the graph, though not in simple proportion:
# 0.2 ms at 11k nodes, 1.5 ms at 110k, 0.3 ms at 1.1M (a graph grown in one go), wherever the
# node and whatever the property; setting an edge's property costs about 0.03 ms at each of those
# sizes. A task insert bumps two counters, so that was most of its time at 100k observations
# (bench/kg.py: 2.4 ms p50 before, about 1 ms after, same server and graph).
ENSURE_COUNTERS = """
MERGE (c:Counter {name: 'element'})
MERGE (c)-[e:COUNT]->(c)
ON CREATE SET e.value = 0
MERGE (t:Counter {name: 'task'})
MERGE (t)-[q:COUNT]->(t)
ON CREATE SET q.value = 0
RETURN e.value, q.value
"""

# Schema version 1 -> 2: the counters' values move from the Counter nodes onto their COUNT edges,
# atomically with the version, so that a second process migrating at the same time does nothing.
MIGRATE_1_TO_2 = """
MATCH (m:Meta {name: 'schema'})
WHERE m.version = 1
SET m.version = 2
WITH m
MATCH (c:Counter)
WHERE c.value IS NOT NULL
CREATE (c)-[:COUNT {value: c.value}]->(c)
REMOVE c.value
RETURN count(c)
"""

ENSURE_SCHEMA_VERSION = """
MERGE (m:Meta {name: 'schema'})
ON CREATE SET m.version = $version
RETURN m.version
"""

# --- agents and objects ------------------------------------------------------------------------


def _add_entity(label: str) -> str:
    """Create an Agent or Object node unless an entity of that name exists (then: no row)."""
    return f"""
OPTIONAL MATCH (x:Entity {{name: $name}})
WITH count(x) AS taken WHERE taken = 0
MATCH (:Counter {{name: 'element'}})-[c:COUNT]->()
SET c.value = c.value + 1
CREATE (n:{label}:Entity {{element_id: c.value}})
SET n += $props
RETURN properties(n)
"""


ADD_AGENT = _add_entity("Agent")

ADD_OBJECT = _add_entity("Object")

LIST_AGENTS = "MATCH (a:Agent) RETURN properties(a) ORDER BY a.element_id"

LIST_OBJECTS = "MATCH (o:Object) RETURN properties(o) ORDER BY o.element_id"

# An object node's shape: name, color (for people), rgba, shape, size (its bounding box; radius and
# height too for a cylinder), centroid, affordances and mesh (flat points), mass, fixed, and its places
# as place_names plus places (flat points, in the same order).

# A known object's attributes, as its robot's scene describes them now (a scene file edited since).
UPDATE_OBJECT = """
MATCH (o:Object {name: $name})
SET o += $props
RETURN properties(o)
"""

# Switching cells: the objects not in the robot's scene (names $keep) are retired; their node, edges and
# observations stay (the history), but no query that lists or resolves objects finds them.
RETIRE_OBJECTS = """
MATCH (o:Object)
WHERE NOT o.name IN $keep
REMOVE o:Object
SET o:RetiredObject
RETURN o.name
"""

# A retired object back in a robot's scene: known again, with the scene's attributes.
REVIVE_OBJECT = """
MATCH (o:RetiredObject {name: $name})
REMOVE o:RetiredObject
SET o:Object
SET o += $props
RETURN properties(o)
"""

# Each entity's name and kind ('agent' or 'object'): what the observations part checks a batch against.
ENTITY_KINDS = """
MATCH (a:Agent) RETURN a.name AS name, 'agent' AS kind
UNION ALL
MATCH (o:Object) RETURN o.name AS name, 'object' AS kind
"""

# --- skills ------------------------------------------------------------------------------------

# $nodes: [{index, parent, order, base_skill, props}], parents before children; parent 0 is the
# skill itself. $size = 1 + size($nodes).
ADD_SKILL = """
OPTIONAL MATCH (x:Skill {name: $name})
WITH count(x) AS taken WHERE taken = 0
MATCH (:Counter {name: 'element'})-[c:COUNT]->()
SET c.value = c.value + $size
WITH c.value - $size + 1 AS sid
CREATE (s:Skill:SkillPart {element_id: sid})
SET s += $props
WITH s, sid
OPTIONAL MATCH (t:Tasked) WHERE t.element_id IN $learned_from
WITH s, sid, collect(t) AS sources
FOREACH (t IN sources | CREATE (s)-[:LEARNED_FROM]->(t))
WITH sid
UNWIND $nodes AS n
CREATE (x:SkillNode:SkillPart {element_id: sid + n.index})
SET x += n.props
WITH sid, x, n
OPTIONAL MATCH (b:Skill {name: n.base_skill})
FOREACH (bb IN CASE WHEN b IS NULL THEN [] ELSE [b] END | CREATE (x)-[:INSTANCE_OF]->(bb))
WITH sid, x, n
MATCH (p:SkillPart {element_id: sid + n.parent})
CREATE (p)-[:HAS_CHILD {order: n.order}]->(x)
RETURN count(*)
"""

# Skills without tree nodes (base and meta skills).
ADD_LEAF_SKILL = """
OPTIONAL MATCH (x:Skill {name: $name})
WITH count(x) AS taken WHERE taken = 0
MATCH (:Counter {name: 'element'})-[c:COUNT]->()
SET c.value = c.value + 1
CREATE (s:Skill:SkillPart {element_id: c.value})
SET s += $props
RETURN properties(s)
"""

# A built-in skill's words as the command table now says them (its tree stays): never a saved skill.
REWORD_BUILT_IN_SKILL = """
MATCH (s:Skill {name: $name}) WHERE s.kind <> 'custom'
SET s.signature = $signature, s.description = $description, s.params_json = $params_json
RETURN s.name
"""

_SKILL_TREE_RETURN = """
OPTIONAL MATCH (s)-[:HAS_CHILD*1..]->(n:SkillNode)<-[h:HAS_CHILD]-(p)
RETURN properties(s), collect([p.element_id, h.order, properties(n)])
"""

LOAD_LIBRARY = "MATCH (s:Skill)" + _SKILL_TREE_RETURN

GET_SKILL = "MATCH (s:Skill {name: $name})" + _SKILL_TREE_RETURN

# Forget a saved skill: it leaves the library (no longer a :Skill, so its name is free again) but
# stays in the graph as a :ForgottenSkill with its tree, so the tasks that used it keep their USES
# edge and their history. Built-in skills are never forgotten (kind 'custom' only).
FORGET_SKILL = """
MATCH (s:Skill {name: $name})
WHERE s.kind = 'custom'
REMOVE s:Skill
SET s:ForgottenSkill, s.forgotten = $now
RETURN properties(s)
"""

# The summary of the skill's last evaluation (a JSON string) and its success rate.
RECORD_EVALUATION = """
MATCH (s:Skill {name: $name})
SET s.evaluation_json = $evaluation_json, s.last_success_rate = $success_rate, s.evaluated = $now
RETURN s.name
"""

# A saved skill's symbolic model (skills/models.py SkillModel.as_dict, a JSON string), learned when saved.
RECORD_MODEL = """
MATCH (s:Skill {name: $name})
SET s.model_json = $model_json
RETURN s.name
"""

# --- tasks -------------------------------------------------------------------------------------

# Idempotent on $request_id: a retried insert returns the task it already made.
FIND_TASK_BY_REQUEST = "MATCH (t:Tasked {request_id: $request_id}) RETURN properties(t)"

# The properties a Tasked event is created with (from $props; a missing one is not stored). They are
# written in the CREATE itself, not by a `SET t += $props` after it: in FalkorDB 4.16 a map merge
# costs about 2 ms of server time per node once the graph holds 100k observations (0.2 ms for the
# same node created with its properties), which made inserts grow with the graph (bench/kg.py).
# The node and its two edges are one CREATE: at 1M observations each write step of a query costs
# FalkorDB about 0.7 ms whatever it writes, so the insert has three (counters, CREATE, FOREACH).
TASK_PROPERTIES = (
    "skill", "signature", "agent", "params_json", "objects", "roles", "status", "reason", "source", "session",
    "timestamp", "time_iso", "updated", "request_id", "started", "finished",
)


def _inline(properties: tuple[str, ...], source: str) -> str:
    """A map literal taking each property from the map ``source``: ``skill: $props.skill, ...``."""
    return ", ".join(f"{name}: {source}.{name}" for name in properties)


_TASK_MAP = _inline(TASK_PROPERTIES, "$props")

INSERT_TASK = f"""
OPTIONAL MATCH (x:Tasked {{request_id: $request_id}})
WITH count(x) AS taken WHERE taken = 0
MATCH (a:Agent {{name: $agent}}), (s:Skill {{name: $skill}})
OPTIONAL MATCH (o:Object) WHERE o.name IN $object_names
WITH a, s, collect(o) AS objs
WHERE size(objs) = size($object_names)
MATCH (:Counter {{name: 'element'}})-[c:COUNT]->(), (:Counter {{name: 'task'}})-[q:COUNT]->()
SET c.value = c.value + 1, q.value = q.value + 1
CREATE (t:Tasked {{element_id: c.value, seq: q.value, name: 'Tasked', kind: s.kind, {_TASK_MAP}}}),
       (t)-[:ASSIGNED_TO]->(a), (t)-[:USES]->(s)
FOREACH (o IN objs | CREATE (t)-[:ACTS_ON {{role: $roles[o.name]}}]->(o))
RETURN t.element_id, t.seq, t.kind
"""

GET_TASK = "MATCH (t:Tasked {element_id: $id}) RETURN properties(t)"

GET_TASK_BY_SEQ = "MATCH (t:Tasked {seq: $seq}) RETURN properties(t)"

POLL_TASKS = """
MATCH (t:Tasked)
WHERE t.element_id > $after AND ($agent IS NULL OR t.agent = $agent)
  AND ($statuses IS NULL OR t.status IN $statuses)
RETURN properties(t)
ORDER BY t.element_id
LIMIT $limit
"""

UPDATE_TASK_STATUS = """
MATCH (t:Tasked {element_id: $id})
WHERE t.status IN $allowed_from
SET t.status = $status, t.reason = $reason, t.updated = $now
SET t += $extra
RETURN properties(t)
"""

# The newest tasks among the last $window ones; the caller widens the window if it needs more.
LAST_TASKS = """
MATCH (:Counter {name: 'task'})-[q:COUNT]->()
WITH q.value - $window AS floor
MATCH (t:Tasked)
WHERE t.seq > floor AND ($include_meta OR NOT t.kind IN ['meta', 'control'])
  AND ($session IS NULL OR t.session = $session)
  AND ($include_undone OR t.undone_by IS NULL)
RETURN properties(t), floor
ORDER BY t.seq DESC
LIMIT $n
"""

# One write: the edge and the mark, only if the task is not undone yet and the undo is a control task.
MARK_UNDONE = """
MATCH (t:Tasked {element_id: $id}), (u:Tasked {element_id: $undo})
WHERE t.undone_by IS NULL AND u.kind = 'control'
CREATE (u)-[:UNDID]->(t)
SET t.undone_by = u.seq, t.updated = $now
RETURN properties(t)
"""

# An achieve() and the tasks its plans made, in order.
LINK_PLANNED = """
MATCH (p:Tasked {element_id: $plan})
UNWIND range(0, size($tasks) - 1) AS i
MATCH (t:Tasked {element_id: $tasks[i]})
CREATE (p)-[:PLANNED {order: i}]->(t)
RETURN count(t)
"""

TASK_KIND = """
MATCH (t:Tasked {element_id: $id}) RETURN t.kind
"""

TASK_CONTEXT = """
MATCH (t:Tasked {element_id: $id})-[:ASSIGNED_TO]->(a:Agent)
MATCH (t)-[:USES]->(s:SkillPart)
OPTIONAL MATCH (a)-[:LATEST]->(ao:Observed)
OPTIONAL MATCH (t)-[r:ACTS_ON]->(o:Object)
OPTIONAL MATCH (o)-[:LATEST]->(oo:Observed)
RETURN properties(t), properties(a), properties(ao), properties(s),
       collect([r.role, properties(o), properties(oo)])
"""

# Tasks written or changed at or after $since (epoch s), oldest change first: what a watcher polls.
TASKS_CHANGED = """
MATCH (t:Tasked)
WHERE t.updated >= $since
RETURN properties(t)
ORDER BY t.updated, t.element_id
LIMIT $limit
"""

# The same, as (element id, updated, status) only: cheap to read for a replay that has the rest cached.
TASK_VERSIONS_CHANGED = """
MATCH (t:Tasked)
WHERE t.updated >= $since
RETURN t.element_id, t.updated, t.status
ORDER BY t.updated, t.element_id
LIMIT $limit
"""

GET_TASKS = "MATCH (t:Tasked) WHERE t.element_id IN $ids RETURN properties(t)"

COUNT_TASKS = "MATCH (t:Tasked) RETURN count(t)"

# --- observations ------------------------------------------------------------------------------

# $chains: one entry per entity, [{entity, rows: [{index, props}] in time order, entity_props}].
# Each entity's new observations are chained after its previous latest one.
# The properties an Observed event is created with (from row.props), in the CREATE (see TASK_PROPERTIES).
OBSERVATION_PROPERTIES = (
    "entity", "timestamp", "time_iso", "robot_time", "translation", "orientation", "joint_positions", "suction",
    "held", "held_object", "source", "residual",
)

_OBSERVATION_MAP = _inline(OBSERVATION_PROPERTIES, "row.props")

WRITE_OBSERVATIONS = f"""
MATCH (:Counter {{name: 'element'}})-[c:COUNT]->()
SET c.value = c.value + $count
WITH c.value - $count AS base
UNWIND $chains AS ch
MATCH (e:Entity {{name: ch.entity}})
SET e += ch.entity_props
WITH base, e, ch
OPTIONAL MATCH (e)-[l:LATEST]->(prev:Observed)
DELETE l
WITH base, e, ch, prev
UNWIND ch.rows AS row
CREATE (o:Observed {{element_id: base + row.index, name: 'Observed', {_OBSERVATION_MAP}}})-[:OF]->(e)
WITH e, prev, collect(o) AS obs
WITH e, prev, obs, obs[0] AS first, obs[size(obs) - 1] AS last
CREATE (e)-[:LATEST]->(last)
FOREACH (p IN CASE WHEN prev IS NULL THEN [] ELSE [prev] END | CREATE (p)-[:NEXT]->(first))
FOREACH (i IN range(0, size(obs) - 2) |
  FOREACH (a IN [obs[i]] | FOREACH (b IN [obs[i + 1]] | CREATE (a)-[:NEXT]->(b))))
RETURN count(*)
"""

LATEST_OBSERVATIONS = """
MATCH (e:Entity)-[:LATEST]->(o:Observed)
WHERE NOT e:RetiredObject
RETURN e.name, properties(o)
"""

OBSERVATION_HISTORY = """
MATCH (e:Entity {name: $entity})<-[:OF]-(o:Observed)
WHERE o.timestamp >= $since
RETURN properties(o)
ORDER BY o.element_id
LIMIT $limit
"""

# The entity's newest observation at or before $at (epoch s).
LATEST_SIGHTING = """
MATCH (e:Entity {name: $entity})<-[:OF]-(o:Observed)
WHERE o.source IN $sources
RETURN properties(o)
ORDER BY o.element_id DESC
LIMIT 1
"""

OBSERVATION_AT = """
MATCH (e:Entity {name: $entity})<-[:OF]-(o:Observed)
WHERE o.timestamp <= $at
RETURN properties(o)
ORDER BY o.timestamp DESC, o.element_id DESC
LIMIT 1
"""

COUNT_OBSERVATIONS = "MATCH (o:Observed) RETURN count(o)"

# --- recordings --------------------------------------------------------------------------------

# A batch of one task's node status changes: a Recording node (its events as a JSON list, events
# $first .. $first + $count - 1 of the task) linked from the Tasked event. One node per batch, not
# per event: the controller writes a batch every half second or so while a task runs, so the graph
# grows by a few nodes per task, and a replay reads them back in one query.
APPEND_RECORDING = """
MATCH (t:Tasked {element_id: $task})
MATCH (:Counter {name: 'element'})-[c:COUNT]->()
SET c.value = c.value + 1
CREATE (t)-[:RECORDED {first: $first}]->(:Recording {element_id: c.value, task: $task, first: $first,
        count: $count, events_json: $events_json, written: $now})
RETURN c.value
"""

# A task's recording, batch by batch in order.
TASK_RECORDING = """
MATCH (:Tasked {element_id: $task})-[:RECORDED]->(r:Recording)
RETURN r.first, r.events_json
ORDER BY r.first
"""

# --- request keys ------------------------------------------------------------------------------

# An idempotency key bound to the first request it came with (the service's, scoped per client).
CLAIM_REQUEST_KEY = """
MERGE (r:RequestKey {key: $key})
ON CREATE SET r.fingerprint = $fingerprint, r.request = $request, r.created = $now
RETURN r.fingerprint, r.request, r.created
"""

# Bindings made before $before (epoch s) have expired: deleted, so that their keys bind anew.
EXPIRE_REQUEST_KEYS = """
MATCH (r:RequestKey)
WHERE r.created < $before
DELETE r
RETURN count(r)
"""

# --- frames ------------------------------------------------------------------------------------

# The tasks whose camera frames (file names $names) a frame bound deleted: the record stays, and
# says when its frame went; `updated` moves so that watchers (the service's stream) learn it.
MARK_FRAMES_PRUNED = """
UNWIND $names AS name
MATCH (t:Tasked {frame: name})
WHERE t.frame_pruned IS NULL
SET t.frame_pruned = $now, t.updated = $now
RETURN t.seq
ORDER BY t.seq
"""
