"""Small builders of graph records shared by the graph tests."""

from __future__ import annotations

from instructo.kg import ObjectRecord, SkillKind, SkillNode, SkillRecord

BRICK_CORNERS = tuple((sx * 0.02, sy * 0.02, sz * 0.025) for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1))


def brick(name: str, color: str) -> ObjectRecord:
    return ObjectRecord(
        name=name,
        color=color,
        size=(0.04, 0.04, 0.05),
        affordances=((0.0, 0.0, 0.025), (0.02, 0.0, 0.0)),
        mesh=BRICK_CORNERS,
    )


PICKUP = SkillRecord(
    name="pickup_brick",
    kind=SkillKind.COMPOSITE,
    signature="pickup_brick(obj, offset=cm)",
    params={"velocity": 0.1, "style": "normal"},
    children=(
        SkillNode("step", "Locate", "Perception", {"object": "target"}),
        SkillNode("step", "Approach", "Cartesian", {"above": 0.03}),
        SkillNode(
            "sequence",
            "Move up",
            children=(SkillNode("condition", "Holding?"), SkillNode("step", "Up", "Cartesian", {"dz": 0.03})),
        ),
    ),
)
