"""The slot parser's word tables: numbers, units, directions, axes, rotations, nouns, pronouns.

Plain data, in the API's units and the world frame (cm and degrees; left +y, right -y,
forward/away +x, back/towards the robot -x, up +z, down -z). ``instructo.nl.slots`` parses
with them; the retrieval translator counts them among the words it knows.
"""

from __future__ import annotations

import math

Vector = tuple[float, float, float]

NUMBER_WORDS = {
    "zero": 0,
    "one": 1,
    "two": 2,
    "three": 3,
    "four": 4,
    "five": 5,
    "six": 6,
    "seven": 7,
    "eight": 8,
    "nine": 9,
    "ten": 10,
    "eleven": 11,
    "twelve": 12,
    "thirteen": 13,
    "fourteen": 14,
    "fifteen": 15,
    "sixteen": 16,
    "seventeen": 17,
    "eighteen": 18,
    "nineteen": 19,
    "twenty": 20,
    "thirty": 30,
    "forty": 40,
    "fifty": 50,
    "sixty": 60,
    "seventy": 70,
    "eighty": 80,
    "ninety": 90,
    "hundred": 100,
}
#: Unit word -> (kind, factor to cm or degrees).
UNITS = {
    **dict.fromkeys(("mm", "millimeter", "millimeters", "millimetre", "millimetres"), ("length", 0.1)),
    **dict.fromkeys(("cm", "centimeter", "centimeters", "centimetre", "centimetres", "cms"), ("length", 1.0)),
    **dict.fromkeys(("m", "meter", "meters", "metre", "metres"), ("length", 100.0)),
    **dict.fromkeys(("inch", "inches"), ("length", 2.54)),
    **dict.fromkeys(("deg", "degs", "degree", "degrees", "°"), ("angle", 1.0)),
    **dict.fromkeys(("rad", "rads", "radian", "radians"), ("angle", 180.0 / math.pi)),
}
_LEFT, _RIGHT = (0.0, 1.0, 0.0), (0.0, -1.0, 0.0)
_FORWARD, _BACK = (1.0, 0.0, 0.0), (-1.0, 0.0, 0.0)
_UP, _DOWN = (0.0, 0.0, 1.0), (0.0, 0.0, -1.0)
#: Direction phrases (longest first when matching) -> unit vector in the world frame.
DIRECTIONS: dict[tuple[str, ...], Vector] = {
    ("away", "from", "the", "robot"): _FORWARD,
    ("away", "from", "robot"): _FORWARD,
    ("towards", "the", "robot"): _BACK,
    ("toward", "the", "robot"): _BACK,
    ("towards", "robot"): _BACK,
    ("toward", "robot"): _BACK,
    ("closer", "to", "the", "robot"): _BACK,
    ("on", "top"): _UP,
    ("left",): _LEFT,
    ("leftward",): _LEFT,
    ("leftwards",): _LEFT,
    ("right",): _RIGHT,
    ("rightward",): _RIGHT,
    ("rightwards",): _RIGHT,
    ("forward",): _FORWARD,
    ("forwards",): _FORWARD,
    ("ahead",): _FORWARD,
    ("away",): _FORWARD,
    ("farther",): _FORWARD,
    ("further",): _FORWARD,
    ("back",): _BACK,
    ("backward",): _BACK,
    ("backwards",): _BACK,
    ("closer",): _BACK,
    ("nearer",): _BACK,
    ("up",): _UP,
    ("upward",): _UP,
    ("upwards",): _UP,
    ("higher",): _UP,
    ("above",): _UP,
    ("over",): _UP,
    ("down",): _DOWN,
    ("downward",): _DOWN,
    ("downwards",): _DOWN,
    ("below",): _DOWN,
    ("under",): _DOWN,
    ("beneath",): _DOWN,
    ("underneath",): _DOWN,
}
#: Verbs that carry a direction of their own ("raise the hand 5 cm").
VERB_DIRECTIONS = {
    **dict.fromkeys(("raise", "raising", "lift", "lifting", "elevate"), _UP),
    **dict.fromkeys(("lower", "lowering", "descend", "sink"), _DOWN),
}
AXES = {"x": 0, "y": 1, "z": 2, "roll": 0, "pitch": 1, "yaw": 2}
CLOCKWISE = {"clockwise": -1.0, "counterclockwise": 1.0, "anticlockwise": 1.0, "counter": 1.0, "anti": 1.0}
ROTATION_VERBS = {"rotate", "rotated", "rotating", "turn", "turned", "turning", "spin", "twist", "twisted", "yaw"}
TURNS = {("quarter", "turn"): 90.0, ("half", "turn"): 180.0, ("half", "a", "turn"): 180.0}
NOUNS = {"brick", "bricks", "block", "blocks", "cube", "cubes", "one", "box", "object", "piece", "thing"}
PRONOUNS = {"it", "that", "this", "them"}
#: Words that may stand before a noun without naming an object.
NOT_A_NAME = {
    "the",
    "a",
    "an",
    "that",
    "this",
    "same",
    "other",
    "held",
    "tall",
    "short",
    "small",
    "big",
    "large",
    "little",
    "next",
    "last",
    "first",
    "second",
    "each",
    "every",
    "which",
    "your",
    "my",
    "its",
    "another",
    "any",
    "some",
    "new",
    "top",
    "bottom",
    "one",
    "of",
    "on",
    "to",
    "onto",
    "and",
    "then",
    "up",
    "down",
    "current",
    "grabbed",
    "picked",
    "lifted",
    "carried",
    "previous",
    "single",
    "whole",
    "what",
    "whatever",
    "nearest",
    "closest",
}
ON_WORDS = {"on", "onto", "upon", "atop", "top"}
REFERENCE_WORDS = {
    "of",
    "to",
    "near",
    "beside",
    "next",
    "by",
    "from",
    "at",
    "towards",
    "toward",
    "against",
    "around",
    "over",
    "above",
}
FILLER_WORDS = {"to", "the", "by", "of", "along", "in", "positive", "plus", "more", "further", "a", "an"}
FILLER_WORDS |= {"about", "roughly", "exactly", "another", "extra"}
HELD_PHRASES = (("you", "are", "holding"), ("you're", "holding"), ("you", "hold"), ("in", "the", "gripper"), ("held",))
SIZE_WORDS = {
    "tall": 1,
    "taller": 1,
    "big": 1,
    "large": 1,
    "high": 1,
    "short": -1,
    "small": -1,
    "little": -1,
    "low": -1,
}
#: Words for an object's shape (its Object node's ``shape``). Box words name a shape only in a cell of
#: several shapes (``slots._shape_of``): among boxes alone, "the brick" is the one named before.
SHAPE_WORDS = {
    **dict.fromkeys(("cylinder", "cylinders", "puck", "pucks", "disc", "discs", "disk", "disks"), "cylinder"),
    **dict.fromkeys(("box", "boxes", "cube", "cubes", "block", "blocks", "brick", "bricks"), "box"),
}
NAME_MARKERS = {"as", "called", "named", "name"}
COUNTED_NOUNS = {"task", "step", "instruction", "move", "action", "command", "thing"}
