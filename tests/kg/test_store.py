from __future__ import annotations

import dataclasses
import math
import time

import pytest

from instructo.errors import GraphError, ValidationError
from instructo.kg import (
    AgentRecord,
    GraphStore,
    ObjectRecord,
    ObservationRecord,
    SkillKind,
    SkillNode,
    SkillRecord,
    TaskRequest,
    TaskStatus,
)

from .factories import PICKUP, brick


def pickup(color: str = "red", **kw) -> TaskRequest:
    return TaskRequest(
        skill="pickup_brick",
        signature=f"pickup_brick({color!r}, offset=3)",
        agent="panda",
        params={"offset": 0.03},
        objects=(("target", f"brick_{color}"),),
        **kw,
    )


def count(store: GraphStore, cypher: str) -> int:
    return store._backend.query(cypher).rows[0][0]


# --- agents and objects ----------------------------------------------------------------------


def test_object_keeps_the_papers_table_one_attributes(store: GraphStore):
    stored = store.add_object(brick("brick1", "red"))
    assert stored.element_id is not None
    assert (stored.name, stored.color, stored.centroid) == ("brick1", "red", (0.0, 0.0, 0.0))
    assert stored.affordances == ((0.0, 0.0, 0.025), (0.02, 0.0, 0.0))
    assert len(stored.mesh) == 8 and stored.mesh[-1] == (0.02, 0.02, 0.025)
    assert store.objects() == [stored]


def test_duplicate_names_are_refused_and_change_nothing(scene: GraphStore):
    before = count(scene, "MATCH (n) RETURN count(n)")
    with pytest.raises(ValidationError, match="already has an agent or object named 'brick_red'"):
        scene.add_object(brick("brick_red", "pink"))
    with pytest.raises(ValidationError, match="'panda'"):
        scene.add_agent(AgentRecord("panda"))
    with pytest.raises(ValidationError, match="already has a skill named 'pickup_brick'"):
        scene.add_skill(PICKUP)
    assert count(scene, "MATCH (n) RETURN count(n)") == before
    assert [o.color for o in scene.objects()] == ["red", "green", "blue"]


@pytest.mark.parametrize(
    "bad, message",
    [
        (dict(size=(0.04, math.nan, 0.05)), "size must be 3 finite numbers"),
        (dict(size=(0.04, 0.05)), "size must be 3 finite numbers"),
        (dict(name=""), "object name must be a non-empty string"),
        (dict(color=3), "object color must be a non-empty string"),
        (dict(affordances=((0, 0),)), "each point of affordances"),
        (dict(mass=-1.0), "mass must be a positive number"),
    ],
)
def test_bad_objects_get_a_clear_error_and_write_nothing(store: GraphStore, bad, message):
    record = brick("brick1", "red")
    with pytest.raises(ValidationError, match=message):
        store.add_object(record.__class__(**{**record.__dict__, **bad}))
    assert store.objects() == []


def test_register_scene_is_idempotent(scene: GraphStore):
    agent, objects = scene.register_scene(AgentRecord("panda"), [brick("brick_red", "red"), brick("b4", "x")])
    assert agent.name == "panda" and [o.name for o in objects] == ["brick_red", "b4"]
    again = scene.register_scene(AgentRecord("panda"), [brick("brick_red", "red"), brick("b4", "x")])
    assert [o.element_id for o in again[1]] == [o.element_id for o in objects]
    assert [o.name for o in scene.objects()] == ["brick_red", "b4"]


TRAY = ObjectRecord(
    name="tray",
    color="grey",
    size=(0.3, 0.2, 0.02),
    affordances=((0.0, 0.0, 0.01),),
    shape="box",
    rgba=(0.35, 0.35, 0.38, 1.0),
    fixed=True,
    places=(("slot1", (-0.1, -0.05, 0.01)), ("slot2", (0.1, 0.05, 0.01))),
)
PUCK = ObjectRecord(
    name="puck", color="red", size=(0.04, 0.04, 0.03), affordances=((0.0, 0.0, 0.015),), shape="cylinder",
    rgba=(0.85, 0.1, 0.1, 1.0), mass=0.04,
)  # fmt: skip


def test_object_nodes_carry_shape_dimensions_fixed_places_and_affordances(store: GraphStore):
    store.register_scene(AgentRecord("panda"), [TRAY, PUCK])
    tray, puck = store.objects()
    assert tray == dataclasses.replace(TRAY, element_id=tray.element_id)
    assert tray.place("slot2") == (0.1, 0.05, 0.01) and tray.fixed
    assert puck.shape == "cylinder" and puck.dimensions == {"radius": 0.02, "height": 0.03}
    node = store.cypher("MATCH (o:Object {name: 'puck'}) RETURN o.radius, o.height, o.rgba, o.fixed").rows[0]
    assert node == [0.02, 0.03, [0.85, 0.1, 0.1, 1.0], False]


def test_switching_cells_retires_the_objects_the_new_scene_lacks_and_keeps_their_history(store: GraphStore):
    store.register_scene(AgentRecord("panda"), [brick("red", "red"), brick("cyan", "cyan")])
    store.observations.write([ObservationRecord("cyan", 1.0, 0.0, (0.5, 0.0, 0.025), (0.0, 0.0, 0.0, 1.0))])
    _, stored = store.register_scene(AgentRecord("panda"), [brick("red", "red"), TRAY])
    assert [o.name for o in store.objects()] == ["red", "tray"] == [o.name for o in stored]
    assert "cyan" not in store.observations.latest()  # no longer known ...
    assert len(store.observations.history("cyan")) == 1  # ... but its history stays
    store.add_skill(PICKUP)
    with pytest.raises(ValidationError, match="cyan"):
        store.insert_task(TaskRequest("pickup_brick", "pickup_brick()", "panda", objects=(("target", "cyan"),)))
    # back to the first cell: the same node, known again, with that scene's attributes
    cyan = store.objects()
    store.register_scene(AgentRecord("panda"), [brick("red", "red"), brick("cyan", "teal")])
    again = {o.name: o for o in store.objects()}
    assert set(again) == {"red", "cyan"} and again["cyan"].color == "teal"
    assert again["red"].element_id == {o.name: o for o in cyan}["red"].element_id


def test_a_scene_with_a_bad_object_writes_nothing(store: GraphStore):
    store.register_scene(AgentRecord("panda"), [brick("red", "red")])
    before = store.cypher("MATCH (n) RETURN count(n)").rows
    with pytest.raises(ValidationError, match="unknown shape 'sphere'"):
        store.register_scene(AgentRecord("panda"), [dataclasses.replace(PUCK, shape="sphere")])
    assert store.cypher("MATCH (n) RETURN count(n)").rows == before
    assert [o.name for o in store.objects()] == ["red"]


# --- skills ----------------------------------------------------------------------------------


def test_skill_tree_round_trips_with_order_and_parameters(scene: GraphStore):
    stored = scene.skill("pickup_brick")
    assert stored is not None
    assert stored.children == PICKUP.children
    assert stored.params == {"velocity": 0.1, "style": "normal"}
    steps = scene._backend.query(
        "MATCH (:Skill {name: 'pickup_brick'})-[:HAS_CHILD*]->(n:SkillNode)-[:INSTANCE_OF]->(b:Skill) "
        "RETURN n.name, b.name ORDER BY n.element_id"
    ).rows
    assert steps == [["Locate", "Perception"], ["Approach", "Cartesian"], ["Up", "Cartesian"]]


def test_library_lists_every_skill_in_insertion_order(scene: GraphStore):
    names = [s.name for s in scene.library()]
    assert names == ["Cartesian", "Gripper", "Perception", "show_last_n_tasks", "pickup_brick"]
    assert scene.library()[-1].kind is SkillKind.COMPOSITE


def test_custom_skill_links_the_tasks_it_was_learned_from(scene: GraphStore):
    tasks = [scene.insert_task(pickup(c)) for c in ("red", "green")]
    custom = SkillRecord(
        "Twice",
        SkillKind.CUSTOM,
        "Twice(mapping)",
        roles=("brick_red", "brick_green"),
        children=(SkillNode("step", "s1", "Perception", {"object": "brick_red"}),),
        learned_from=tuple(t.element_id for t in tasks),
    )
    stored = scene.add_skill(custom)
    assert stored.learned_from == tuple(t.element_id for t in tasks)
    assert stored.roles == ("brick_red", "brick_green")
    linked = scene._backend.query(
        "MATCH (:Skill {name: 'Twice'})-[:LEARNED_FROM]->(t:Tasked) RETURN t.element_id ORDER BY t.element_id"
    ).rows
    assert [row[0] for row in linked] == [t.element_id for t in tasks]
    assert stored.model is None
    model = {"skill": "Twice", "params": ["brick_red"], "pre": ["hand_empty"], "add": [], "delete": []}
    scene.record_model("Twice", model)
    again = scene.skill("Twice")
    assert again is not None and again.model == model and again.children == stored.children
    with pytest.raises(ValidationError, match="no skill 'Nope'"):
        scene.record_model("Nope", model)


def test_a_forgotten_skill_leaves_the_library_and_its_tasks_keep_their_history(scene: GraphStore):
    custom = SkillRecord(
        "Twice",
        SkillKind.CUSTOM,
        "Twice(mapping)",
        roles=("brick_red",),
        children=(SkillNode("step", "s1", "Perception", {"object": "brick_red"}),),
    )
    scene.add_skill(custom)
    request = TaskRequest("Twice", "do_skill_from_library('Twice')", "panda", objects=(("brick_red", "brick_red"),))
    used = scene.insert_task(request)
    forgotten = scene.forget_skill("Twice")
    assert forgotten.name == "Twice" and scene.skill("Twice") is None
    assert "Twice" not in [s.name for s in scene.library()]
    context = scene.task_context(used.element_id)  # the task still reaches the skill it ran, and its tree
    assert context.skill.name == "Twice" and context.task.signature == "do_skill_from_library('Twice')"
    assert count(scene, "MATCH (:ForgottenSkill {name: 'Twice'})-[:HAS_CHILD]->(:SkillNode) RETURN count(*)") == 1
    scene.add_skill(custom)  # the name is free again
    assert scene.skill("Twice") is not None
    with pytest.raises(ValidationError, match="built-in composite skill; only saved skills can be forgotten"):
        scene.forget_skill("pickup_brick")
    with pytest.raises(ValidationError, match="no skill named 'Nope'"):
        scene.forget_skill("Nope")
    assert scene.skill("pickup_brick") is not None


def test_bad_skill_node_kind_is_refused(scene: GraphStore):
    bad = SkillRecord("Bad", SkillKind.CUSTOM, "Bad()", children=(SkillNode("loop", "x"),))
    with pytest.raises(ValidationError, match="skill node kind must be one of"):
        scene.add_skill(bad)
    assert scene.skill("Bad") is None


# --- tasks -----------------------------------------------------------------------------------


def test_insert_links_the_task_to_agent_skill_and_objects(scene: GraphStore):
    task = scene.insert_task(pickup())
    assert task.status is TaskStatus.QUEUED and task.name == "Tasked"
    assert task.signature == "pickup_brick('red', offset=3)"
    assert abs(task.timestamp - time.time()) < 5 and task.time_iso.startswith("20")
    linked = scene._backend.query(
        "MATCH (a:Agent)<-[:ASSIGNED_TO]-(t:Tasked {element_id: $id})-[:USES]->(s:Skill), "
        "(t)-[r:ACTS_ON]->(o:Object) RETURN a.name, s.name, r.role, o.name",
        {"id": task.element_id},
    ).rows
    assert linked == [["panda", "pickup_brick", "target", "brick_red"]]


@pytest.mark.parametrize(
    "change, message",
    [
        (dict(skill="fly"), r"unknown skill 'fly'; the library has \['Cartesian'"),
        (dict(agent="ur5"), r"unknown agent 'ur5'; the graph knows \['panda'\]"),
        (dict(objects=(("target", "brick_pink"),)), r"unknown object\(s\) \['brick_pink'\]"),
        (dict(params={"offset": math.inf}), "finite numbers"),
        (dict(params=[1, 2]), "task params must be a mapping"),
        (dict(objects=(("a", "brick_red"), ("b", "brick_red"))), "one role in a task"),
        (dict(status=TaskStatus.RUNNING), "a new task may start as"),
    ],
)
def test_bad_tasks_are_refused_and_write_nothing(scene: GraphStore, change, message):
    counter = count(scene, "MATCH (:Counter {name: 'element'})-[c:COUNT]->() RETURN c.value")
    request = pickup()
    with pytest.raises(ValidationError, match=message):
        scene.insert_task(request.__class__(**{**request.__dict__, **change}))
    assert scene.count_tasks() == 0
    assert count(scene, "MATCH (:Counter {name: 'element'})-[c:COUNT]->() RETURN c.value") == counter


def test_retrying_an_insert_with_the_same_request_id_makes_no_duplicate(scene: GraphStore):
    first = scene.insert_task(pickup(), request_id="abc")
    again = scene.insert_task(pickup(), request_id="abc")
    assert again.element_id == first.element_id and scene.count_tasks() == 1
    found = scene.request_keys.task("abc")
    assert found is not None and (found.element_id, found.seq) == (first.element_id, first.seq)
    assert scene.request_keys.task("never-sent") is None


def test_tasks_changed_finds_new_and_updated_tasks_since_a_time(scene: GraphStore):
    old = scene.insert_task(pickup("red"))
    cursor = time.time()
    time.sleep(0.01)
    new = scene.insert_task(pickup("green"))
    assert [t.element_id for t in scene.tasks_changed(cursor)] == [new.element_id]
    time.sleep(0.01)
    moved = scene.update_task(old.element_id, TaskStatus.RUNNING)
    changed = scene.tasks_changed(cursor)
    assert [t.element_id for t in changed] == [new.element_id, old.element_id]  # oldest change first
    assert changed[-1].status is TaskStatus.RUNNING and changed[-1].updated > new.updated
    assert scene.tasks_changed(moved.updated + 1) == []
    assert len(scene.tasks_changed(0, limit=1)) == 1
    with pytest.raises(ValidationError, match="since must be a finite number"):
        scene.tasks_changed(float("nan"))


def test_poll_returns_new_tasks_after_the_cursor_in_order(scene: GraphStore):
    ids = [scene.insert_task(pickup(c)).element_id for c in ("red", "green", "blue")]
    assert ids == sorted(ids)
    assert [t.element_id for t in scene.poll_tasks(0)] == ids
    assert [t.element_id for t in scene.poll_tasks(ids[0])] == ids[1:]
    assert scene.poll_tasks(ids[-1]) == []
    assert [t.element_id for t in scene.poll_tasks(0, limit=2)] == ids[:2]
    assert scene.poll_tasks(0, agent="other") == []
    scene.update_task(ids[1], TaskStatus.RUNNING)
    running = scene.poll_tasks(0, statuses=[TaskStatus.RUNNING])
    assert [t.element_id for t in running] == [ids[1]]


def test_status_follows_the_lifecycle(scene: GraphStore):
    task = scene.insert_task(pickup())
    started = time.time()
    running = scene.update_task(task.element_id, TaskStatus.RUNNING, started=started)
    assert running.status is TaskStatus.RUNNING and running.started == pytest.approx(started)
    done = scene.update_task(
        task.element_id,
        TaskStatus.FAILED,
        "nothing to grasp",
        finished=started + 2.5,
        result={"frame": "frames/1.png"},
    )
    assert (done.status, done.reason, done.result) == (
        TaskStatus.FAILED,
        "nothing to grasp",
        {"frame": "frames/1.png"},
    )
    assert done.duration == pytest.approx(2.5)
    with pytest.raises(ValidationError, match=r"task \d+ is failed; it cannot become running"):
        scene.update_task(task.element_id, TaskStatus.RUNNING)
    with pytest.raises(ValidationError, match="no task with element id 999999"):
        scene.update_task(999999, TaskStatus.RUNNING)
    assert scene.task(task.element_id).status is TaskStatus.FAILED


def test_last_tasks_oldest_first_with_or_without_meta(scene: GraphStore):
    for color in ("red", "green", "blue"):
        scene.insert_task(pickup(color))
    scene.insert_task(
        TaskRequest("show_last_n_tasks", "show_last_n_tasks(3)", "panda", {"n": 3}, status=TaskStatus.SUCCEEDED)
    )
    signatures = [t.signature for t in scene.last_tasks(2)]
    assert signatures == ["pickup_brick('blue', offset=3)", "show_last_n_tasks(3)"]
    robot_only = [t.signature for t in scene.last_tasks(2, include_meta=False)]
    assert robot_only == ["pickup_brick('green', offset=3)", "pickup_brick('blue', offset=3)"]
    assert scene.last_tasks(0) == []
    with pytest.raises(ValidationError, match="n must be a whole number"):
        scene.last_tasks(-1)


def test_last_tasks_of_one_session_and_without_the_undone(scene: GraphStore):
    scene.add_skill(SkillRecord("undo", SkillKind.CONTROL, "undo()"))
    red = scene.insert_task(pickup("red", session="alice"))
    green = scene.insert_task(pickup("green", session="bob"))
    blue = scene.insert_task(pickup("blue", session="alice"))
    assert green.session == "bob" and scene.task(green.element_id).session == "bob"
    assert [t.seq for t in scene.last_tasks(5, session="alice")] == [red.seq, blue.seq]
    assert [t.seq for t in scene.last_tasks(5, session="carol")] == []
    undo = scene.insert_task(TaskRequest("undo", "undo()", "panda", session="alice"))
    marked = scene.mark_undone(blue.element_id, undo.element_id)
    assert marked.undone and marked.undone_by == undo.seq and marked.updated >= blue.updated
    assert count(scene, "MATCH (:Tasked {kind: 'control'})-[:UNDID]->(t:Tasked) RETURN count(t)") == 1
    kept = scene.last_tasks(5, include_meta=False, session="alice", include_undone=False)
    assert [t.seq for t in kept] == [red.seq]
    with pytest.raises(ValidationError, match=f"was undone already, by #{undo.seq}"):
        scene.mark_undone(blue.element_id, undo.element_id)
    with pytest.raises(ValidationError, match="is not an undo"):
        scene.mark_undone(red.element_id, green.element_id)
    assert not scene.task(red.element_id).undone


@pytest.mark.parametrize("session", ["a b", "x" * 65, "name;drop", 7])
def test_bad_session_ids_are_refused(scene: GraphStore, session):
    with pytest.raises(ValidationError, match="session id"):
        scene.insert_task(pickup(session=session))
    with pytest.raises(ValidationError, match="session id"):
        scene.last_tasks(1, session=session)
    assert scene.count_tasks() == 0


# --- observations and context ----------------------------------------------------------------


def observe(entity: str, robot_time: float, x: float, **kw) -> ObservationRecord:
    return ObservationRecord(entity, 1.7e9 + robot_time, robot_time, (x, 0.0, 0.025), (0, 0, 0, 1), **kw)


def test_observations_chain_per_entity_in_time_order(scene: GraphStore):
    scene.observations.write(
        [
            observe("brick_red", 0.2, 0.2),
            observe("brick_red", 0.1, 0.1),
            observe("panda", 0.1, 0.4, suction=False),
        ]
    )
    scene.observations.write([observe("brick_red", 0.3, 0.3, held=True)])
    chain = scene._backend.query(
        "MATCH (first:Observed {entity: 'brick_red'}) WHERE NOT ()-[:NEXT]->(first) "
        "MATCH p = (first)-[:NEXT*0..]->(o:Observed) WITH o, length(p) AS hops "
        "RETURN o.robot_time ORDER BY hops"
    ).rows
    assert [row[0] for row in chain] == [0.1, 0.2, 0.3]
    latest = scene.observations.latest()
    assert latest["brick_red"].robot_time == 0.3 and latest["brick_red"].held is True
    assert latest["panda"].suction is False
    assert [o.robot_time for o in scene.observations.history("brick_red")] == [0.1, 0.2, 0.3]
    assert scene.observations.count() == 4


def test_observations_of_unknown_entities_are_refused(scene: GraphStore):
    with pytest.raises(ValidationError, match=r"unknown entities \['ghost'\]"):
        scene.observations.write([observe("brick_red", 0.1, 0.1), observe("ghost", 0.1, 0.1)])
    assert scene.observations.count() == 0


def test_agent_tip_follows_its_latest_observation(scene: GraphStore):
    scene.observations.write([observe("panda", 0.1, 0.45, suction=True)])
    assert scene.agents()[0].tip_translation == (0.45, 0.0, 0.025)


def test_task_context_by_traversal(scene: GraphStore):
    scene.observations.write([observe("brick_red", 0.1, 0.1), observe("panda", 0.1, 0.4, suction=True)])
    scene.observations.write([observe("brick_red", 0.5, 0.5)])
    request = TaskRequest(
        "pickup_brick",
        "x",
        "panda",
        {"offset": 0.03},
        objects=(("target", "brick_green"), ("reference", "brick_red")),
    )
    task = scene.insert_task(request)
    context = scene.task_context(task.element_id)
    assert context.task.element_id == task.element_id
    assert context.agent.name == "panda" and context.agent_latest.suction is True
    assert context.skill.name == "pickup_brick" and context.skill.params["style"] == "normal"
    assert [(c.role, c.record.name) for c in context.objects] == [
        ("target", "brick_green"),
        ("reference", "brick_red"),
    ]
    assert context.objects[0].latest is None
    assert context.objects[1].latest.robot_time == 0.5
    with pytest.raises(ValidationError, match="no task with element id"):
        scene.task_context(10**9)


def test_last_tasks_widens_its_window_past_many_meta_tasks(scene: GraphStore):
    scene.insert_task(pickup("red"))
    for i in range(9):
        scene.insert_task(
            TaskRequest("show_last_n_tasks", f"show_last_n_tasks({i})", "panda", {"n": i}, status=TaskStatus.SUCCEEDED)
        )
    assert [t.signature for t in scene.last_tasks(1, include_meta=False)] == ["pickup_brick('red', offset=3)"]
    assert [t.seq for t in scene.last_tasks(3)] == [8, 9, 10]


def test_a_pruned_frame_is_marked_once_and_the_record_stays(scene: GraphStore) -> None:
    store = scene
    tasks = [store.insert_task(pickup(c)) for c in ("red", "green")]
    for i, task in enumerate(tasks, start=1):
        store.update_task(task.element_id, TaskStatus.RUNNING, started=1.0)
        store.update_task(task.element_id, TaskStatus.SUCCEEDED, finished=2.0, result={"frame": f"task-{i:06d}.png"})
    assert store.frames.mark_pruned(["task-000001.png", "task-000404.png"], when=1234.5) == [tasks[0].seq]
    assert store.frames.mark_pruned(["task-000001.png"]) == []  # once
    first, second = store.task(tasks[0].element_id), store.task(tasks[1].element_id)
    assert (first.frame_pruned, first.status, first.result["frame"]) == (
        1234.5,
        TaskStatus.SUCCEEDED,
        "task-000001.png",
    )
    assert second.frame_pruned is None
    assert first in store.tasks_changed(1234.5)  # watchers learn it


# --- schema ----------------------------------------------------------------------------------


def test_counters_count_on_their_edges_not_on_their_nodes(scene: GraphStore):
    first, second = scene.insert_task(pickup()), scene.insert_task(pickup("green"))
    rows = scene._backend.query(
        "MATCH (c:Counter)-[e:COUNT]->(same) RETURN c.name, e.value, c.value, same = c ORDER BY c.name"
    ).rows
    assert rows == [["element", second.element_id, None, True], ["task", second.seq, None, True]]
    assert (first.seq, second.seq) == (1, 2) and second.element_id == first.element_id + 1


def test_a_version_1_graph_is_migrated_and_keeps_counting(store: GraphStore):
    """Version 1 kept the counters' values on the Counter nodes; they move onto their edges."""
    backend = store._backend
    backend.drop_graph()
    backend.query(
        "CREATE (:Meta {name: 'schema', version: 1}), (:Counter {name: 'element', value: 40}), "
        "(:Counter {name: 'task', value: 7})"
    )
    migrated = GraphStore(backend)
    assert count(migrated, "MATCH (m:Meta) RETURN m.version") == 2
    migrated.add_agent(AgentRecord("panda"))
    migrated.add_object(brick("brick_red", "red"))
    migrated.add_skill(PICKUP)
    task = migrated.insert_task(pickup())
    assert task.seq == 8 and task.element_id > 40
    assert count(migrated, "MATCH (c:Counter) WHERE c.value IS NOT NULL RETURN count(c)") == 0
    assert count(migrated, "MATCH (:Counter)-[e:COUNT]->() RETURN count(e)") == 2
    GraphStore(backend)  # a second start changes nothing
    assert count(migrated, "MATCH (:Counter)-[e:COUNT]->() RETURN count(e)") == 2
    assert migrated.insert_task(pickup()).seq == 9


def test_a_graph_of_an_unknown_schema_version_is_refused(store: GraphStore):
    store._backend.query("MATCH (m:Meta {name: 'schema'}) SET m.version = 99")
    with pytest.raises(GraphError, match="schema version 99"):
        GraphStore(store._backend)


def test_a_graph_copied_whole_is_a_graph_of_its_own_and_deleted_whole(store: GraphStore, graph_server):
    from instructo.kg.falkordb_backend import FalkorDBBackend

    store.add_object(brick("red", "red"))
    name = f"copy-{time.time_ns()}"
    store.copy_to(name)
    copy = GraphStore(FalkorDBBackend(name, unix_socket=str(graph_server.socket_path)))
    try:
        assert [o.name for o in copy.objects()] == ["red"]
        copy.add_object(brick("blue", "blue"))  # the copy changes alone
        assert [o.name for o in store.objects()] == ["red"]
        with pytest.raises(GraphError, match="could not copy"):
            store.copy_to(name)  # the name is taken
    finally:
        copy.delete()
        copy.close()
