"""How the graph's records are checked and encoded as node properties, and decoded from them.

Every part of the store (``store.py``, ``observations.py``, ``request_keys.py``, ``frames.py``)
checks what it writes with these before the query runs, so that a refused write changes nothing;
``cypher.py`` says how the properties are stored (JSON strings for maps, flat point lists).
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Mapping, Sequence
from datetime import UTC, datetime
from typing import Any

from instructo.errors import GraphError, ValidationError
from instructo.kg import cypher
from instructo.kg.records import (
    AgentRecord,
    ObjectRecord,
    ObservationRecord,
    SkillKind,
    SkillNode,
    SkillRecord,
    TaskRecord,
    TaskStatus,
)

SESSION_ID = re.compile(r"[A-Za-z0-9_.:-]{1,64}")
SKILL_NODE_KINDS = ("step", "condition", "sequence")


def iso_time(epoch_seconds: float) -> str:
    return datetime.fromtimestamp(epoch_seconds, tz=UTC).isoformat(timespec="milliseconds")


def name(value: Any, what: str) -> str:
    if not isinstance(value, str) or not value.strip():
        raise ValidationError(f"{what} must be a non-empty string, got {value!r}")
    return value


def session(value: Any) -> str:
    """A session id: 1 to 64 letters, digits, '-', '_', '.' or ':' (a uuid, a client's name)."""
    if not isinstance(value, str) or not SESSION_ID.fullmatch(value):
        raise ValidationError(
            f"a session id is 1 to 64 letters, digits, '-', '_', '.' or ':' (e.g. a uuid), got {value!r}"
        )
    return value


def text(value: Any, what: str) -> str:
    if not isinstance(value, str):
        raise ValidationError(f"{what} must be a string, got {value!r}")
    return value


def whole(value: Any, what: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise ValidationError(f"{what} must be a whole number, got {value!r}")
    return value


def vector(values: Any, n: int, what: str) -> list[float]:
    try:
        floats = [float(v) for v in values]
    except (TypeError, ValueError):
        raise ValidationError(f"{what} must be {n} numbers, got {values!r}") from None
    if len(floats) != n or not all(math.isfinite(v) for v in floats):
        raise ValidationError(f"{what} must be {n} finite numbers, got {values!r}")
    return floats


def finite(value: Any, what: str) -> float:
    return vector([value], 1, what)[0]


def flat_points(points: Any, what: str) -> list[float]:
    flat: list[float] = []
    for point in points:
        flat.extend(vector(point, 3, f"each point of {what}"))
    return flat


def points(flat: Sequence[float]) -> tuple[tuple[float, float, float], ...]:
    return tuple((flat[i], flat[i + 1], flat[i + 2]) for i in range(0, len(flat), 3))


def to_json(value: Any, what: str) -> str:
    if not isinstance(value, Mapping):
        raise ValidationError(f"{what} must be a mapping, got {type(value).__name__}")
    try:
        return json.dumps(value, sort_keys=True, allow_nan=False)
    except (TypeError, ValueError) as exc:
        raise ValidationError(f"{what} must hold plain JSON values (finite numbers): {exc}") from None


def check_keys(props: Mapping[str, Any], known: tuple[str, ...]) -> None:
    """The queries create nodes with the properties they name; a property they do not name would be lost."""
    unknown = set(props) - set(known)
    if unknown:
        raise GraphError(f"the graph's queries do not write the properties {sorted(unknown)} (cypher.py)")


def flatten_tree(children: Sequence[SkillNode]) -> list[dict[str, Any]]:
    """Tree nodes in pre-order (parents before children); parent 0 is the skill itself."""
    out: list[dict[str, Any]] = []

    def visit(nodes: Sequence[SkillNode], parent: int) -> None:
        for order, node in enumerate(nodes):
            if node.kind not in SKILL_NODE_KINDS:
                raise ValidationError(f"skill node kind must be one of {SKILL_NODE_KINDS}, got {node.kind!r}")
            index = len(out) + 1
            props = {
                "kind": node.kind,
                "name": name(node.name, "skill node name"),
                "data_json": to_json(node.data, f"data of skill node {node.name!r}"),
            }
            if node.base_skill is not None:
                props["base_skill"] = name(node.base_skill, "base skill name")
            out.append(
                {
                    "index": index,
                    "parent": parent,
                    "order": order,
                    "base_skill": node.base_skill or "",
                    "props": props,
                }
            )
            visit(node.children, index)

    visit(children, 0)
    return out


def agent_record(p: Mapping[str, Any]) -> AgentRecord:
    return AgentRecord(
        name=p["name"],
        joint_names=tuple(p.get("joint_names", ())),
        tip_translation=tuple(p["tip_translation"]),
        tip_orientation=tuple(p["tip_orientation"]),
        element_id=p["element_id"],
    )


def object_record(p: Mapping[str, Any]) -> ObjectRecord:
    return ObjectRecord(
        name=p["name"],
        color=p["color"],
        size=tuple(p["size"]),
        centroid=tuple(p["centroid"]),
        affordances=points(p.get("affordances", [])),
        mesh=points(p.get("mesh", [])),
        mass=p["mass"],
        element_id=p["element_id"],
        shape=p.get("shape", "box"),
        rgba=tuple(p.get("rgba", ())),
        fixed=bool(p.get("fixed", False)),
        places=tuple(zip(p.get("place_names", ()), points(p.get("places", [])), strict=True)),
    )


def skill_record(p: Mapping[str, Any], node_rows: Sequence[Sequence[Any]]) -> SkillRecord:
    children: dict[int, list[tuple[int, int, Mapping[str, Any]]]] = {}
    for parent_id, order, props in node_rows:
        if props:
            children.setdefault(parent_id, []).append((order, props["element_id"], props))

    def build(parent_id: int) -> tuple[SkillNode, ...]:
        return tuple(
            SkillNode(
                kind=props["kind"],
                name=props["name"],
                base_skill=props.get("base_skill"),
                data=json.loads(props["data_json"]),
                children=build(node_id),
            )
            for _, node_id, props in sorted(children.get(parent_id, []), key=lambda c: c[0])
        )

    return SkillRecord(
        name=p["name"],
        kind=SkillKind(p["kind"]),
        signature=p["signature"],
        description=p.get("description", ""),
        params=json.loads(p.get("params_json", "{}")),
        roles=tuple(p.get("roles", ())),
        children=build(p["element_id"]),
        learned_from=tuple(p.get("learned_from", ())),
        element_id=p["element_id"],
        timestamp=p.get("timestamp"),
        evaluation=json.loads(p["evaluation_json"]) if p.get("evaluation_json") else None,
        model=json.loads(p["model_json"]) if p.get("model_json") else None,
    )


def task_record(p: Mapping[str, Any]) -> TaskRecord:
    return TaskRecord(
        element_id=p["element_id"],
        seq=p["seq"],
        skill=p["skill"],
        signature=p["signature"],
        agent=p["agent"],
        params=json.loads(p["params_json"]),
        objects=tuple(zip(p.get("roles", ()), p.get("objects", ()), strict=True)),
        status=TaskStatus(p["status"]),
        reason=p.get("reason", ""),
        timestamp=p["timestamp"],
        time_iso=p["time_iso"],
        source=p.get("source", "python"),
        started=p.get("started"),
        finished=p.get("finished"),
        result=json.loads(p.get("result_json", "{}")),
        updated=p.get("updated", p["timestamp"]),
        frame_pruned=p.get("frame_pruned"),
        session=p.get("session") or "",
        undone_by=p.get("undone_by"),
        warnings=tuple(p.get("warnings") or ()),
    )


def observation_props(r: ObservationRecord) -> dict[str, Any]:
    props: dict[str, Any] = {
        "entity": r.entity,
        "timestamp": float(r.timestamp),
        "time_iso": iso_time(r.timestamp),
        "robot_time": float(r.robot_time),
        "translation": vector(r.translation, 3, "observed translation"),
        "orientation": vector(r.orientation, 4, "observed orientation"),
    }
    if r.joint_positions:
        props["joint_positions"] = vector(r.joint_positions, len(r.joint_positions), "joints")
    if r.suction is not None:
        props["suction"] = bool(r.suction)
    if r.held is not None:
        props["held"] = bool(r.held)
    if r.held_object is not None:
        props["held_object"] = r.held_object
    if r.source is not None:
        props["source"] = name(r.source, "observation source")
    if r.residual is not None:
        props["residual"] = finite(r.residual, "observation residual")
    check_keys(props, cypher.OBSERVATION_PROPERTIES)
    return props


def observation_record(p: Mapping[str, Any]) -> ObservationRecord:
    return ObservationRecord(
        entity=p["entity"],
        timestamp=p["timestamp"],
        robot_time=p["robot_time"],
        translation=tuple(p["translation"]),
        orientation=tuple(p["orientation"]),
        joint_positions=tuple(p.get("joint_positions", ())),
        suction=p.get("suction"),
        held=p.get("held"),
        held_object=p.get("held_object"),
        element_id=p["element_id"],
        source=p.get("source"),
        residual=p.get("residual"),
    )
