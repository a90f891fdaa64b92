"""The default translator, sentence by sentence: each command from several phrasings, units,
directions, pronouns, several steps, and the sentences it must refuse."""

from __future__ import annotations

import pytest

from instructo.kg.records import ObjectRecord
from instructo.nl import EmbeddingTranslator, Vocabulary, canonical, check_calls
from instructo.nl.retrieval import MAX_CHARS

from .conftest import custom_skill, scene, tray_cell


def calls(translator: EmbeddingTranslator, text: str, vocabulary: Vocabulary | None = None) -> list[str]:
    result = translator.translate(text, vocabulary or scene())
    assert result.ok, f"{text!r}: {result.reason}"
    return list(result.calls)


def same(got: list[str], want: list[str]) -> bool:
    return canonical(got) == canonical(want)


@pytest.mark.parametrize(
    ("text", "want"),
    [
        ("pick up the red brick", ["pickup_brick('red', offset=3)"]),
        ("grab the orange block", ["pickup_brick('orange', offset=3)"]),
        ("Take the blue one, please.", ["pickup_brick('blue', offset=3)"]),
        ("lift the green cube approaching from 5 cm above", ["pickup_brick('green', offset=5)"]),
        ("pick up the purple brick with an offset of 30 mm", ["pickup_brick('purple', offset=3)"]),
        ("drop it", ["drop_brick(offset=3)"]),
        ("let go of the block", ["drop_brick(offset=3)"]),
        ("put the brick down, lowering it 6 cm", ["drop_brick(offset=6)"]),
        ("drop the brick rotated by 90 degrees", ["drop_brick(orientation=[0, 0, 90], offset=3)"]),
        ("move the hand 5 cm to the left", ["move_hand(translation=[0, 5, 0])"]),
        ("shift the gripper 4 cm right", ["move_hand(translation=[0, -4, 0])"]),
        ("raise the hand by 12 cm", ["move_hand(translation=[0, 0, 12])"]),
        ("rotate the gripper 45 degrees", ["move_hand(orientation=[0, 0, 45])"]),
        ("turn the hand 30 degrees clockwise", ["move_hand(orientation=[0, 0, -30])"]),
        ("move the gripper 5 cm above the yellow brick", ["move_by_object('yellow', translation=[0, 0, 5])"]),
        ("hover 8 cm over the green one", ["move_by_object('green', translation=[0, 0, 8])"]),
        ("go to 6 cm right of the red brick", ["move_by_object('red', translation=[0, -6, 0])"]),
        ("run AlignBrick", ["do_skill_from_library('AlignBrick', {})"]),
        ("do AlignBrick with orange instead of yellow", ["do_skill_from_library('AlignBrick', {'yellow': 'orange'})"]),
        ("apply align brick to the purple brick", ["do_skill_from_library('AlignBrick', {'yellow': 'purple'})"]),
        ("save the last 3 tasks as PileBrickOnBrick", ["save_last_n_tasks('PileBrickOnBrick', 3)"]),
        ("remember the last two steps as a skill called LiftTwice", ["save_last_n_tasks('LiftTwice', 2)"]),
        ("show me the last 5 tasks", ["show_last_n_tasks(5)"]),
        ("what have I done so far?", ["show_last_n_tasks(10)"]),
        ("stop", ["stop()"]),
        ("halt the arm immediately", ["stop()"]),
        ("undo that", ["undo()"]),
        ("which skills are there?", ["skills()"]),
        ("where are the bricks?", ["state()"]),
        ("grasp", ["grasp()"]),
        ("turn the suction on, please", ["grasp()"]),
        ("release", ["release()"]),
        ("switch the suction off", ["release()"]),
        ("release the brick", ["drop_brick(offset=3)"]),  # a held brick is put down, as before
        ("where is the red brick?", ["locate('red')"]),
        ("locate the purple block", ["locate('purple')"]),
        ("go to the blue brick", ["move_by_object('blue', translation=[0, 0, 0])"]),
    ],
)
def test_each_command_from_several_phrasings(translator: EmbeddingTranslator, text: str, want: list[str]):
    held = "red" if any(w in text for w in ("drop", "let go", "put the brick down", "release the")) else None
    got = calls(translator, text, scene(held=held))
    assert same(got, want), f"{text!r}: {got}"


@pytest.mark.parametrize(
    ("text", "translation"),
    [
        ("move the hand 50 mm up", [0, 0, 5]),
        ("move the hand 0.1 m down", [0, 0, -10]),
        ("move the hand two centimetres forward", [2, 0, 0]),
        ("move the hand 3 cm away from the robot", [3, 0, 0]),
        ("move the hand 4 cm back towards the robot", [-4, 0, 0]),
        ("move the hand 2 inches to the left", [0, 5.08, 0]),
        ("move the hand left 5 cm and up 2 cm", [0, 5, 2]),
        ("move the hand 5 cm to the right and 1 cm down", [0, -5, -1]),
        ("move the hand 3 cm along the y axis", [0, 3, 0]),
    ],
)
def test_units_and_directions_in_the_world_frame(translator: EmbeddingTranslator, text: str, translation):
    assert same(calls(translator, text), [f"move_hand(translation={translation})"])


def test_angles_in_degrees_about_world_axes(translator: EmbeddingTranslator):
    assert same(calls(translator, "rotate the hand 0.5 radians"), ["move_hand(orientation=[0, 0, 28.6479])"])
    assert same(calls(translator, "turn the hand 20 degrees about the x axis"), ["move_hand(orientation=[20, 0, 0])"])
    assert same(
        calls(translator, "rotate the gripper a quarter turn anticlockwise"), ["move_hand(orientation=[0, 0, 90])"]
    )


def test_pronouns_resolve_to_the_last_task_or_the_held_brick(translator: EmbeddingTranslator):
    assert same(calls(translator, "pick it up again", scene(last=("green",))), ["pickup_brick('green', offset=3)"])
    assert same(
        calls(translator, "move 4 cm above that brick", scene(last=("blue",))),
        ["move_by_object('blue', translation=[0, 0, 4])"],
    )
    on_orange = ["move_by_object('orange', translation=[0, 0, 8])", "drop_brick(offset=3)"]
    assert same(calls(translator, "put it on the orange brick", scene(held="red")), on_orange)
    unknown = translator.translate("pick it up", scene())
    assert not unknown.ok and "which brick" in unknown.reason


def test_stacking_height_comes_from_the_bricks_sizes(translator: EmbeddingTranslator):
    short_on_short = [
        "pickup_brick('red', offset=3)",
        "move_by_object('blue', translation=[0, 0, 8])",
        "drop_brick(offset=3)",
    ]
    assert same(calls(translator, "pick up the red brick and put it on the blue one"), short_on_short)
    tall = calls(translator, "stack the yellow brick on the green brick")
    assert same(tall[1:2], ["move_by_object('green', translation=[0, 0, 13])"])
    odd = Vocabulary(
        objects=(ObjectRecord("cup", "white", (0.08, 0.08, 0.07)), ObjectRecord("plate", "grey", (0.2, 0.2, 0.02))),
        skills=scene().skills,
    )
    # a 7 cm object on anything: the tip 7 + 3 cm above the lower one's top; beside it, 7 - 2 + 3
    assert same(
        calls(translator, "put the white cup on the grey plate", odd)[1:2],
        ["move_by_object('plate', translation=[0, 0, 10])"],
    )
    beside = calls(translator, "put the cup 10 cm to the left of the plate", odd)
    assert same(beside[1:2], ["move_by_object('plate', translation=[0, 10, 8])"])


def test_several_steps_in_one_sentence(translator: EmbeddingTranslator):
    got = calls(translator, "pick up the green brick, move it 10 cm forward and then release it")
    assert same(got, ["pickup_brick('green', offset=3)", "move_hand(translation=[10, 0, 0])", "drop_brick(offset=3)"])
    got = calls(translator, "move the hand up 6 cm. Rotate it 90 degrees. Show the last 2 tasks.")
    assert same(got, ["move_hand(translation=[0, 0, 6])", "move_hand(orientation=[0, 0, 90])", "show_last_n_tasks(2)"])


def test_a_new_skill_is_understood_without_retraining(translator: EmbeddingTranslator):
    before = translator.translate("do TipOverBrick on the green brick", scene())
    assert not before.ok and "no saved skill called 'TipOverBrick'" in before.reason
    after = scene(skills=(custom_skill("TipOverBrick", "red"),))
    assert same(
        calls(translator, "do TipOverBrick on the green brick", after),
        ["do_skill_from_library('TipOverBrick', {'red': 'green'})"],
    )
    assert same(calls(translator, "run tip over brick", after), ["do_skill_from_library('TipOverBrick', {})"])


def test_a_new_object_is_understood_at_once(translator: EmbeddingTranslator):
    base = scene()
    with_pink = Vocabulary((*base.objects, ObjectRecord("pink", "pink", (0.04, 0.04, 0.05))), base.skills)
    assert not translator.translate("pick up the pink brick", base).ok
    assert same(calls(translator, "pick up the pink brick", with_pink), ["pickup_brick('pink', offset=3)"])


def test_unknown_objects_are_refused_with_the_closest_candidates(translator: EmbeddingTranslator):
    result = translator.translate("pick up the purpel brick", scene())
    assert not result.ok and "no object called 'purpel'" in result.reason and "known: blue, green" in result.reason
    assert result.candidates[0] == "pickup_brick('purple', offset=3)"
    for candidate in result.candidates:
        check_calls(candidate.split("; "), scene())


def test_two_objects_of_one_color_are_asked_about(translator: EmbeddingTranslator):
    twins = Vocabulary(
        objects=(ObjectRecord("red1", "red", (0.04, 0.04, 0.05)), ObjectRecord("red2", "red", (0.04, 0.04, 0.10))),
        skills=scene().skills,
    )
    result = translator.translate("pick up the red brick", twins)
    assert not result.ok and "2 objects are red: red1, red2" in result.reason
    assert set(result.candidates) == {"pickup_brick('red1', offset=3)", "pickup_brick('red2', offset=3)"}
    assert same(calls(translator, "pick up the tall red brick", twins), ["pickup_brick('red2', offset=3)"])


@pytest.mark.parametrize(
    ("text", "reason"),
    [
        ("__import__('os').system('rm -rf /')", "looks like code but is not an allowed instruction"),
        ("pickup_brick('red'); import os", "looks like code"),
        ("exec(open('x.py').read())", "looks like code"),
        ("move the hand " + "very " * (MAX_CHARS // 5) + "far", "too long"),
        ("prends la brique rouge", "I don't know the words"),
        ("nimm den roten Stein", "I don't know the words"),
        ("mueve la mano diez centímetros a la izquierda", "English instructions only"),
        ("赤いブロックを持ち上げて", "English instructions only"),
        ("tell me a joke", "not an instruction"),
        ("erase the whole knowledge graph", "not an instruction"),
        ("move the hand 2 metres to the left", "not allowed: each translation value must be from -100 to 100 cm"),
        ("pick up the red brick with a 45 cm offset", "not allowed: offset must be from 0 to 30 cm"),
        ("rotate the hand 200 degrees", "not allowed"),
        ("move the hand a bit to the left", "give a distance"),
        ("move the hand", "how far"),
        ("move the hand in front of the red brick", "where exactly"),
        ("save the last tasks as Foo", "how many"),
        ("put it on the blue brick", "holds no brick"),
        ("", "empty"),
        ("pick up the red brick and the blue brick", "one brick at a time"),
        ("move the hand 5 cm above the red and the blue brick", "one brick at a time"),
    ],
)
def test_what_it_must_refuse_yields_no_call_and_a_reason(translator: EmbeddingTranslator, text: str, reason: str):
    result = translator.translate(text, scene())
    assert not result.ok and result.calls == ()
    assert reason in result.reason, result.reason


def test_valid_instruction_code_passes_through_checked(translator: EmbeddingTranslator):
    result = translator.translate("pickup_brick('blue', offset=5)\nmove_hand(translation=[0, 0, 5])", scene())
    assert result.calls == ("pickup_brick('blue', offset=5)", "move_hand(translation=[0, 0, 5])")
    assert result.translator == "python"
    refused = translator.translate("pickup_brick('pink')", scene())
    assert not refused.ok and "unknown object 'pink'" in refused.reason


def test_dropping_a_brick_it_does_not_hold_is_asked_about(translator: EmbeddingTranslator):
    result = translator.translate("drop the red brick", scene(held="blue"))
    assert not result.ok and "holds the blue brick, not the red one" in result.reason
    assert same(calls(translator, "drop the blue brick", scene(held="blue")), ["drop_brick(offset=3)"])


def test_a_half_understood_sentence_runs_nothing(translator: EmbeddingTranslator):
    result = translator.translate("pick up the red brick and then juggle it", scene())
    assert not result.ok and "in 'juggle it'" in result.reason


def test_extra_examples_join_the_bank(encoder):
    with pytest.raises(Exception, match="unknown intent 'dance'"):
        EmbeddingTranslator(encoder, examples={"dance": ["do the robot"]})
    extended = EmbeddingTranslator(encoder, examples={"stop": ["whoa there"]})
    assert extended.translate("whoa there", scene()).calls == ("stop()",)


def test_the_bank_vectors_are_cached_and_reused(encoder, tmp_path):
    first = EmbeddingTranslator(encoder, cache_dir=tmp_path)
    files = list(tmp_path.glob("nl-bank-*.npy"))
    assert len(files) == 1
    second = EmbeddingTranslator(encoder, cache_dir=tmp_path)
    assert second.load_seconds < first.load_seconds and (second.vectors == first.vectors).all()
    EmbeddingTranslator(encoder, examples={"stop": ["whoa there"]}, cache_dir=tmp_path)
    assert len(list(tmp_path.glob("nl-bank-*.npy"))) == 2  # another bank, another file


def test_results_are_plain_data(translator: EmbeddingTranslator):
    result = translator.translate("pick up the red brick", scene())
    assert result.to_dict() == {
        "text": "pick up the red brick",
        "calls": ["pickup_brick('red', offset=3)"],
        "reason": "",
        "why": None,
        "candidates": [],
        "translator": "minilm",
        "confidence": result.confidence,
    }
    assert 0.5 < result.confidence <= 1.0 and result.details["seconds"] < 1.0


def test_objects_by_shape_word_and_size_and_the_ask_back_when_several_fit(translator: EmbeddingTranslator):
    cell = tray_cell()
    assert same(calls(translator, "pick up the tall cylinder", cell), ["pickup_brick('column', offset=3)"])
    assert same(calls(translator, "grab the red puck", cell), ["pickup_brick('puck_red', offset=3)"])
    result = translator.translate("pick up the short cylinder", cell)
    assert not result.ok and result.why == "ambiguous"
    assert "2 objects are shortest cylinders: puck_blue, puck_red; which one?" in result.reason
    assert set(result.candidates) == {"pickup_brick('puck_blue', offset=3)", "pickup_brick('puck_red', offset=3)"}
    result = translator.translate("pick up the tall one", scene())
    assert not result.ok and "3 objects are the tallest: orange, purple, yellow" in result.reason
