"""A language model behind an OpenAI-compatible endpoint as translator (Ollama, vLLM, llama.cpp server).

    export INSTRUCTO_LLM_URL=http://localhost:11434/v1     # the endpoint's base URL
    export INSTRUCTO_LLM_MODEL=qwen2.5:7b-instruct          # the model name it serves
    export INSTRUCTO_LLM_FORMAT=json_schema                 # or json_object (llama-cpp-python's server)

The model is asked for structured output whose JSON schema allows only the instruction
commands, with this graph's object and skill names as enumerations; what it answers is
turned into calls that pass ``check_calls`` like every other translator's, and then
``grounding.ungrounded``: objects, skills and numbers must come from the sentence, so a model
that makes things up is refused. Needs the ``openai`` client (``pip install 'instructo[llm]'``).
"""

from __future__ import annotations

import json
import os
from typing import Any

from instructo.api.commands import COMMANDS, MAX_ANGLE_DEG, MAX_TRANSLATION_CM
from instructo.api.spec import CommandTable, ObjectRef, Param, RoleMapping, SavedSkillName
from instructo.errors import ValidationError
from instructo.nl.encoder import ModelUnavailableError
from instructo.nl.grounding import ungrounded
from instructo.nl.retrieval import MAX_CHARS
from instructo.nl.translation import Translation, Translator, check_calls
from instructo.nl.vocabulary import Vocabulary

MAX_CALLS = 8
FORMATS = ("json_schema", "json_object")

INTRODUCTION = """You turn a robot programmer's sentence into instruction calls for a Panda arm with a \
vacuum gripper over a table of bricks. Units: cm and degrees. World frame: x forward (away from the \
robot), y left, z up; "right" is -y, "back"/"towards the robot" is -x, "down" is -z."""
STACKING = "To stack the held brick (height h cm) on another: move_by_object(other, [0, 0, h + 3]) then drop_brick."
CLOSING = """Answer only with the calls the sentence asks for, in order. If it is unclear, names something \
unknown, is not an instruction for the robot, or asks for anything else, answer no calls and say why \
in "reason"."""


def system_prompt(commands: CommandTable = COMMANDS) -> str:
    """The prompt's fixed part: the frame and units, then every command of the table as its spec says."""
    lines = [f"- {spec.shown_signature()}: {spec.summary}" for spec in commands.values()]
    return "\n".join([INTRODUCTION, "Commands:", *lines, STACKING, CLOSING])


class EndpointTranslator(Translator):
    """Structured output from an OpenAI-compatible chat endpoint, limited to the command signatures."""

    name = "llm"

    def __init__(
        self,
        url: str | None = None,
        model: str | None = None,
        *,
        api_key: str | None = None,
        response_format: str | None = None,
        timeout: float = 60.0,
        client: Any = None,
    ) -> None:
        self.url = url or os.environ.get("INSTRUCTO_LLM_URL")
        if not self.url and client is None:
            raise ModelUnavailableError(
                "no language model endpoint: set INSTRUCTO_LLM_URL (e.g. http://localhost:11434/v1)"
            )
        self.format = response_format or os.environ.get("INSTRUCTO_LLM_FORMAT", "json_schema")
        if self.format not in FORMATS:
            raise ValidationError(f"INSTRUCTO_LLM_FORMAT must be one of {', '.join(FORMATS)}, got {self.format!r}")
        if client is None:
            try:
                from openai import OpenAI
            except ImportError as exc:
                raise ModelUnavailableError(
                    "the llm translator needs the openai client: pip install 'instructo[llm]'"
                ) from exc
            key = api_key or os.environ.get("INSTRUCTO_LLM_API_KEY", "not-needed")
            client = OpenAI(base_url=self.url, api_key=key, timeout=timeout, max_retries=0)
        self.client = client
        self.model = model or os.environ.get("INSTRUCTO_LLM_MODEL") or self._first_model()

    def _first_model(self) -> str:
        try:
            models: list[str] = [m.id for m in self.client.models.list()]
        except Exception as exc:  # the client's own connection and HTTP errors
            raise ModelUnavailableError(f"the language model endpoint {self.url} did not answer: {exc}") from exc
        if not models:
            raise ModelUnavailableError(f"the endpoint {self.url} serves no model; set INSTRUCTO_LLM_MODEL")
        return models[0]

    def translate(self, text: str, vocabulary: Vocabulary) -> Translation:
        if not isinstance(text, str) or not text.strip():
            return self.abstain(str(text), "an empty instruction")
        if len(text) > MAX_CHARS:
            return self.abstain(
                text, f"that is too long for one instruction ({len(text)} characters; at most {MAX_CHARS})"
            )
        try:
            reply = self._ask(text, vocabulary)
        except Exception as exc:  # connection, HTTP or protocol errors of the client
            return self.abstain(text, f"the language model did not answer: {type(exc).__name__}: {exc}")
        try:
            answer = json.loads(reply)
            calls = calls_from_answer(answer, vocabulary.commands)
        except (ValueError, TypeError, KeyError) as exc:
            return self.abstain(text, f"the language model's answer was not usable ({exc}): {reply[:200]!r}")
        reason = str(answer.get("reason", "")) if isinstance(answer, dict) else ""
        if not calls:
            return self.abstain(text, reason or "the language model found no instruction")
        try:
            checked = check_calls(calls, vocabulary)
        except ValidationError as exc:
            return self.abstain(text, f"the language model proposed {'; '.join(calls)}, which is not allowed: {exc}")
        why = ungrounded(text, checked, vocabulary)
        if why is not None:
            return self.abstain(text, f"the language model proposed {'; '.join(checked)}, but {why}", why="refused")
        return Translation(text, checked, "", (), self.name, 0.5, {"model": self.model, "reply": reply})

    def _ask(self, text: str, vocabulary: Vocabulary) -> str:
        schema = answer_schema(vocabulary)
        if self.format == "json_schema":
            response_format: dict[str, Any] = {
                "type": "json_schema",
                "json_schema": {"name": "instructions", "schema": schema, "strict": True},
            }
        else:
            response_format = {"type": "json_object", "schema": schema}
        response = self.client.chat.completions.create(
            model=self.model,
            messages=[
                {"role": "system", "content": system_prompt(vocabulary.commands) + "\n" + describe(vocabulary)},
                {"role": "user", "content": text},
            ],
            response_format=response_format,
            temperature=0,
            max_tokens=400,
        )
        return response.choices[0].message.content or ""


def describe(vocabulary: Vocabulary) -> str:
    """The graph's objects, saved skills and context, for the prompt."""
    objects = ", ".join(f"{o.name} ({o.color}, {vocabulary.height_cm(o.name):g} cm tall)" for o in vocabulary.objects)
    skills = "; ".join(f"{s.name} (roles {', '.join(s.roles)})" for s in vocabulary.custom_skills) or "none"
    lines = [f"Objects: {objects or 'none'}.", f"Saved skills: {skills}."]
    lines.append(f"The robot holds: {vocabulary.held or 'nothing'}.")
    if vocabulary.last_objects:
        lines.append(f"'it' means: {vocabulary.last_objects[0]}.")
    return "\n".join(lines)


def answer_schema(vocabulary: Vocabulary) -> dict[str, Any]:
    """JSON schema of an answer: calls limited to the command table's, with the graph's names as enums."""
    objects = sorted({o.name for o in vocabulary.objects})
    skills = sorted(s.name for s in vocabulary.custom_skills)
    obj = {"type": "string", "enum": objects} if objects else {"type": "string"}

    def argument(param: Param) -> dict[str, Any]:
        if isinstance(param.kind, ObjectRef):
            return obj
        if isinstance(param.kind, SavedSkillName):
            return {"type": "string", "enum": skills}
        if isinstance(param.kind, RoleMapping):  # pairs: grammars handle arrays better than free keys
            return {"type": "array", "items": {"type": "array", "items": obj, "minItems": 2, "maxItems": 2}}
        return {k: v for k, v in param.kind.schema().items() if k != "description"}

    options = [
        {
            "type": "object",
            "properties": {"command": {"type": "string", "enum": [spec.name]}}
            | {p.name: argument(p) for p in spec.params},
            "required": ["command", *spec.param_names],
            "additionalProperties": False,
        }
        for spec in vocabulary.commands.values()
        if skills or not any(isinstance(p.kind, SavedSkillName) for p in spec.params)
    ]
    return {
        "type": "object",
        "properties": {
            "calls": {"type": "array", "items": {"anyOf": options}, "maxItems": MAX_CALLS},
            "reason": {"type": "string"},
        },
        "required": ["calls", "reason"],
        "additionalProperties": False,
        "description": f"limits: translations +-{MAX_TRANSLATION_CM:g} cm, angles +-{MAX_ANGLE_DEG:g} degrees",
    }


def calls_from_answer(answer: Any, commands: CommandTable = COMMANDS) -> list[str]:
    """The call strings an answer (parsed JSON) stands for; raises ValueError/TypeError/KeyError if malformed."""
    if not isinstance(answer, dict) or not isinstance(answer.get("calls"), list):
        raise ValueError('the answer must be an object with a list "calls"')
    if len(answer["calls"]) > MAX_CALLS:
        raise ValueError(f"at most {MAX_CALLS} calls")
    calls = []
    for item in answer["calls"]:
        if not isinstance(item, dict):
            raise TypeError("each call must be an object")
        name = item["command"]
        spec = commands.get(name) if isinstance(name, str) else None
        if spec is None:
            raise ValueError(f"unknown command {name!r}")
        arguments = {k: v for k, v in item.items() if k != "command"}
        for param in spec.params:
            if param.required and param.name not in arguments:
                raise KeyError(param.name)
            if isinstance(param.kind, RoleMapping):
                mapping = arguments.get(param.name) or []
                pairs = mapping.items() if isinstance(mapping, dict) else mapping
                arguments[param.name] = {str(a): str(b) for a, b in pairs}
        calls.append(spec.signature(spec.complete(spec.bind((), arguments))))
    return calls
