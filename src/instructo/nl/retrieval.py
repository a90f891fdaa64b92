"""The default translator: nearest examples in sentence-embedding space, then the slot parser.

For each clause of a sentence:

1. the slot parser finds objects, skills, distances, directions, angles and counts, and
   anything it cannot place (an unknown color or skill: the clause is refused);
2. the clause, with skill names masked, is encoded (MiniLM) and compared with the example
   bank; each intent scores its best example's cosine similarity;
3. the best-scoring intent whose arguments the clause supplies becomes calls; if none
   scores well enough, if the best is chit-chat, or if two intents tie with different
   calls, the translator abstains, with a reason and the calls it considered.

The calls of all clauses then pass ``check_calls`` (the typed instructions' validation);
one refused call refuses the sentence, so nothing runs half-understood.
"""

from __future__ import annotations

import difflib
import hashlib
import importlib.resources
import logging
import os
import re
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from instructo.api.text import format_calls, parse
from instructo.errors import ValidationError
from instructo.nl import words as slot_words
from instructo.nl.clauses import COMMAND_VERBS, split_clauses
from instructo.nl.compose import INTENTS, Context, MissingError, compose
from instructo.nl.encoder import SentenceEncoder, load_encoder
from instructo.nl.goals import goal_call
from instructo.nl.slots import Slots, parse_slots, split_words
from instructo.nl.translation import Translation, Translator, check_calls
from instructo.nl.vocabulary import Vocabulary

log = logging.getLogger("instructo")

MAX_CHARS = 300  # a spoken instruction, not an essay
MAX_CLAUSES = 8
MIN_SCORE = 0.45  # below this the nearest example is not near
SLACK = 0.10  # a lower intent may stand in when the best lacks its arguments
TIE = 0.02  # two intents this close with different calls: ask
MIN_KNOWN_WORDS = 0.6  # share of a clause's words the bank or the graph knows
VERB_WEIGHT = 0.15  # how much the clause's leading verb counts, as P(intent | verb) in the bank
OBJECT_MASK = "red"  # every object word is encoded as this one, in the bank and in clauses
BANK_COLORS = ("red", "green", "blue", "yellow", "orange", "purple")  # the colors the bank is written with

_CODE = re.compile(r"[()\[\]{}=;`]|__|\bimport\b|\blambda\b|\bexec\b|\beval\b")
_ASCII_QUOTES = str.maketrans(
    {"\u2018": "'", "\u2019": "'", "\u201c": '"', "\u201d": '"', "\u2013": "-", "\u2014": "-"}
)
_FUNCTION_WORDS = frozenset(
    {
        *("i", "you", "we", "me", "my", "your", "our", "us", "he", "she", "they", "is", "are", "was", "were", "be"),
        *("am", "been", "do", "does", "did", "done", "have", "has", "had", "can", "could", "would", "should"),
        *("will", "shall", "may", "might", "must", "want", "need", "like", "please", "kindly", "just", "now"),
        *("then", "again", "also", "too", "very", "really", "so", "ok", "okay", "and", "or", "but", "with"),
        *("without", "in", "into", "at", "for", "from", "of", "off", "on", "onto", "to", "by", "as", "using"),
        *("use", "its", "it's", "there", "here", "where", "what", "which", "who", "how", "all", "some", "any"),
        *("no", "not", "yes", "if", "when", "while", "after", "before", "until", "until", "slowly", "gently"),
        *("carefully", "quickly", "robot", "arm", "hand", "gripper", "tool", "tip", "end", "effector", "let's"),
        *("that's", "don't", "i'm", "i'd", "you're", "position", "positions", "one", "ones", "thing", "same"),
    }
)


@dataclass(frozen=True)
class _Choice:
    intent: str
    score: float
    calls: tuple[str, ...]


class EmbeddingTranslator(Translator):
    """Offline, deterministic: MiniLM nearest examples plus the slot parser (see the module docstring).

    ``examples``: extra phrasings per intent, added to the bank (``{"pickup": ["snatch the red brick"]}``).
    ``tie_breaker(clause, candidates)``: asked when two intents tie with different calls; returns the
    index of the candidate meant, or None to abstain (the default). ``cache_dir``: where to keep
    the bank's vectors between runs (encoding the bank takes about 2 s on one core; reading them
    back, milliseconds); None computes them every time.
    """

    name = "minilm"

    def __init__(
        self,
        encoder: SentenceEncoder | None = None,
        examples: Mapping[str, Sequence[str]] | None = None,
        cache_dir: str | Path | None = None,
        tie_breaker: Callable[[str, list[str]], int | None] | None = None,
    ) -> None:
        start = time.perf_counter()
        self.tie_breaker = tie_breaker
        self.encoder = encoder if encoder is not None else load_encoder()
        bank = load_bank()
        for intent, phrasings in (examples or {}).items():
            if intent not in INTENTS:
                raise ValidationError(f"unknown intent {intent!r}; intents: {', '.join(INTENTS)}")
            bank.setdefault(intent, []).extend(phrasings)
        self.labels = [intent for intent, phrasings in bank.items() for _ in phrasings]
        self.examples = [p for phrasings in bank.values() for p in phrasings]
        self.vectors = _bank_vectors(
            self.encoder, [_mask_words(p, BANK_COLORS) for p in self.examples], Path(cache_dir) if cache_dir else None
        )
        self.known_words = {w.lower() for p in self.examples for w in split_words(p)} | _slot_words()
        self.verbs = _verb_table(self.examples, self.labels)
        self.load_seconds = time.perf_counter() - start

    # --- the Translator interface --------------------------------------------------------

    def translate(self, text: str, vocabulary: Vocabulary) -> Translation:
        start = time.perf_counter()
        result = self._translate(text, vocabulary)
        details = dict(result.details, seconds=time.perf_counter() - start)
        return Translation(
            result.text, result.calls, result.reason, result.candidates, result.translator, result.confidence, details
        )

    def _translate(self, text: str, vocabulary: Vocabulary, *, suggest: bool = True) -> Translation:
        if not isinstance(text, str):
            return self.abstain(str(text)[:80], f"an instruction is text, got {type(text).__name__}", why="refused")
        cleaned = text.translate(_ASCII_QUOTES).strip()
        refused = _guard(cleaned)
        if refused is not None:
            return self.abstain(text, refused, why="refused")
        if _CODE.search(cleaned):
            return self._python(text, cleaned, vocabulary)
        clauses = split_clauses(cleaned)
        if not clauses:
            return self.abstain(text, "there is no instruction in that text", why="chat")
        if len(clauses) > MAX_CLAUSES:
            return self.abstain(
                text, f"at most {MAX_CLAUSES} instructions in one go, please; that was {len(clauses)}", why="refused"
            )
        context = Context(held=vocabulary.held, last=vocabulary.last_objects[0] if vocabulary.last_objects else None)
        calls: list[str] = []
        chosen: list[_Choice] = []
        for clause in clauses:
            outcome = self._clause(clause, vocabulary, context, suggest=suggest)
            if isinstance(outcome, Translation):
                prefix = f"in {clause!r}: " if len(clauses) > 1 else ""
                return Translation(
                    text, (), prefix + outcome.reason, outcome.candidates, self.name, 0.0, outcome.details
                )
            chosen.append(outcome)
            calls.extend(outcome.calls)
        details = {"clauses": [{"intent": c.intent, "score": round(c.score, 3)} for c in chosen]}
        try:
            checked = check_calls(calls, vocabulary)
        except ValidationError as exc:
            shown = "; ".join(calls)
            reason = f"I read this as {shown}, which is not allowed: {exc}"
            return Translation(text, (), reason, (), self.name, 0.0, {"why": "refused"})
        confidence = min(1.0, min(c.score for c in chosen))  # the verb's vote may lift a score past 1
        return Translation(text, checked, "", (), self.name, round(confidence, 3), details)

    # --- steps -----------------------------------------------------------------------------

    def _python(self, original: str, text: str, vocabulary: Vocabulary) -> Translation:
        """Text that looks like code is taken only if it is valid instruction syntax."""
        try:
            calls = check_calls(format_calls(parse(text, vocabulary.commands)), vocabulary)
        except ValidationError as exc:
            return self.abstain(
                original, f"this looks like code but is not an allowed instruction: {exc}", why="refused"
            )
        return Translation(original, calls, "", (), "python", 1.0)

    def _clause(self, clause: str, vocabulary: Vocabulary, context: Context, *, suggest: bool) -> _Choice | Translation:
        slots = parse_slots(clause, vocabulary)
        goal = goal_call(slots, vocabulary)
        if goal is not None:  # how the world should end up: the planner finds the steps
            return _Choice("achieve", 1.0, (goal,))
        unknown = [w for w in _alpha(slots.words) if w not in self.known_words and not _graph_word(w, vocabulary)]
        alpha = _alpha(slots.words)
        if alpha and (len(alpha) - len(unknown)) / len(alpha) < MIN_KNOWN_WORDS:
            return self.abstain(clause, f"I don't know the words {', '.join(map(repr, unknown[:5]))}", why="unknown")
        if slots.unknown_objects:
            word = slots.unknown_objects[0]
            return self._unknown(clause, word, _object_words(vocabulary), "object", vocabulary, context, suggest)
        if slots.unknown_skills:
            word = slots.unknown_skills[0]
            names = [s.name for s in vocabulary.custom_skills]
            return self._unknown(clause, word, names, "saved skill", vocabulary, context, suggest)
        if slots.ambiguous_objects:  # asked back, with the calls each of them would make
            fits = slots.ambiguous_objects[0]
            candidates = self._suggest(clause, fits.said, list(fits.names), vocabulary, context) if suggest else []
            reason = f"{len(fits.names)} objects are {fits.described}: {', '.join(fits.names)}; which one?"
            return self.abstain(clause, reason, candidates, why="ambiguous")
        scores = self.scores(clause, slots)
        return self._choose(clause, slots, scores, vocabulary, context, suggest)

    def scores(self, clause: str, slots: Slots) -> dict[str, float]:
        """Intent -> best example similarity plus the leading verb's vote, highest first."""
        similarity = self.vectors @ self.encoder.encode([_masked(clause, slots)])[0]
        best: dict[str, float] = {}
        for label, value in zip(self.labels, similarity, strict=True):
            best[label] = max(best.get(label, -1.0), float(value))
        votes = self.verbs.get(_lead_verb(slots.words, self.verbs) or "", {})
        for intent in best:
            best[intent] += VERB_WEIGHT * votes.get(intent, 0.0)
        return dict(sorted(best.items(), key=lambda kv: -kv[1]))

    def _choose(
        self,
        clause: str,
        slots: Slots,
        scores: dict[str, float],
        vocabulary: Vocabulary,
        context: Context,
        suggest: bool,
    ) -> _Choice | Translation:
        ranked = list(scores.items())
        top_intent, top = ranked[0]
        if top < MIN_SCORE:
            return self.abstain(clause, what_can_be_said(vocabulary), why="unclear")
        options: list[_Choice] = []
        first_reason = ""
        verb = _lead_verb(slots.words, self.verbs)
        for rank, (intent, score) in enumerate(ranked):
            if score < top - SLACK:
                break
            if rank and verb is not None and intent not in self.verbs[verb]:
                continue  # a stand-in must fit the verb: "pick up the brick" never becomes drop_brick()
            trial = Context(context.held, context.last)
            try:
                calls = compose(intent, slots, trial, vocabulary)
            except MissingError as missing:
                first_reason = first_reason or missing.reason
                if intent == "chat":
                    break
                continue
            options.append(_Choice(intent, score, tuple(calls)))
        if not options:
            why = "chat" if top_intent == "chat" else "missing"
            return self.abstain(clause, first_reason or what_can_be_said(vocabulary), why=why)
        best = options[0]
        rivals = [o for o in options[1:] if o.score >= best.score - TIE and o.calls != best.calls]
        if rivals:
            candidates = ["; ".join(o.calls) for o in (best, *rivals)]
            picked = self.tie_breaker(clause, candidates) if self.tie_breaker is not None else None
            if picked is None:
                reason = f"that could mean {best.intent} or {rivals[0].intent}; which?"
                return self.abstain(clause, reason, candidates, vocabulary, why="ambiguous")
            best = (best, *rivals)[picked]
        compose(best.intent, slots, context, vocabulary)  # advance the context
        return best

    def _unknown(
        self,
        clause: str,
        word: str,
        known: list[str],
        what: str,
        vocabulary: Vocabulary,
        context: Context,
        suggest: bool,
    ) -> Translation:
        closest = difflib.get_close_matches(word, known, n=3, cutoff=0.0) if known else []
        candidates = self._suggest(clause, word, closest, vocabulary, context) if suggest else []
        listed = ", ".join(sorted(known)) or "none"
        return self.abstain(clause, f"there is no {what} called {word!r}; known: {listed}", candidates, why="unknown")

    def _suggest(
        self, clause: str, word: str, replacements: list[str], vocabulary: Vocabulary, context: Context
    ) -> list[str]:
        """The clause with ``word`` replaced by each of ``replacements``, where that translates."""
        pattern = re.compile(rf"\b{re.escape(word)}\b", re.IGNORECASE)
        candidates: list[str] = []
        saved = Vocabulary(vocabulary.objects, vocabulary.skills, (context.last,) if context.last else (), context.held)
        for replacement in replacements[:6]:
            result = self._translate(pattern.sub(replacement, clause), saved, suggest=False)
            if result.ok:
                candidates.append("; ".join(result.calls))
        return candidates


def load_bank() -> dict[str, list[str]]:
    """The packaged example bank: intent -> phrasings."""
    text = importlib.resources.files("instructo.nl").joinpath("bank.yaml").read_text(encoding="utf-8")
    bank = yaml.safe_load(text)
    unknown = set(bank) - set(INTENTS)
    if unknown:
        raise ValidationError(f"the example bank has unknown intents {sorted(unknown)}; intents: {', '.join(INTENTS)}")
    return {intent: [str(p) for p in bank[intent]] for intent in INTENTS if intent in bank}


def _masked(clause: str, slots: Slots) -> str:
    """The clause as the bank is encoded: skill names (saved or new) become SKILL, object words one color."""
    masked = _mask_words(clause, [m.words for m in slots.objects])
    for name in (*slots.skills, *([slots.skill_name] if slots.skill_name else [])):
        spaced = re.sub(r"(?<=[a-z0-9])(?=[A-Z])", " ", name)
        for form in sorted({name, spaced}, key=len, reverse=True):
            masked = re.sub(rf"\b{re.escape(form)}\b", "SKILL", masked, flags=re.IGNORECASE)
    return masked


def _bank_vectors(encoder: SentenceEncoder, sentences: list[str], cache_dir: Path | None) -> np.ndarray:
    """The sentences' vectors, from ``cache_dir`` when an earlier run left them for the same model and bank."""
    if cache_dir is None:
        return encoder.encode(sentences)
    key = hashlib.sha256("\n".join([encoder.fingerprint, *sentences]).encode()).hexdigest()[:24]
    path = cache_dir / f"nl-bank-{key}.npy"
    try:
        cached: np.ndarray = np.load(path, allow_pickle=False)
        if cached.shape == (len(sentences), encoder.dimension) and cached.dtype == np.float32:
            return cached
    except (OSError, ValueError):
        pass
    vectors = encoder.encode(sentences)
    try:
        cache_dir.mkdir(parents=True, exist_ok=True)
        partial = path.with_suffix(f".{os.getpid()}.tmp")
        with partial.open("wb") as handle:
            np.save(handle, vectors, allow_pickle=False)
        os.replace(partial, path)
    except OSError as exc:  # a read-only folder only costs the time to encode again
        log.info("cannot cache the example bank's vectors in %s: %s", cache_dir, exc)
    return vectors


def _mask_words(text: str, words: Sequence[str]) -> str:
    for word in sorted(set(words), key=len, reverse=True):
        text = re.sub(rf"\b{re.escape(word)}\b", OBJECT_MASK, text, flags=re.IGNORECASE)
    return text


def _verb_table(examples: Sequence[str], labels: Sequence[str]) -> dict[str, dict[str, float]]:
    """Leading verb -> intent -> share of the bank's examples with that verb."""
    counts: dict[str, dict[str, int]] = {}
    for example, label in zip(examples, labels, strict=True):
        words = [w.lower() for w in split_words(example)]
        verb = next((w for w in words if w in COMMAND_VERBS), None)
        if verb is not None:
            counts.setdefault(verb, {}).setdefault(label, 0)
            counts[verb][label] += 1
    return {v: {i: n / sum(c.values()) for i, n in c.items()} for v, c in counts.items()}


def _lead_verb(words: Sequence[str], verbs: Mapping[str, object]) -> str | None:
    return next((w for w in words if w in COMMAND_VERBS and w in verbs), None)


def _guard(text: str) -> str | None:
    """Why ``text`` is refused before any parsing, if it is."""
    if len(text) > MAX_CHARS:
        return f"that is too long for one instruction ({len(text)} characters; at most {MAX_CHARS})"
    if not text:
        return "an empty instruction"
    foreign = sorted({c for c in text if ord(c) > 127 and c != "°"})
    if foreign:
        return f"I understand English instructions only (found {''.join(foreign[:8])!r})"
    return None


def _alpha(words: Sequence[str]) -> list[str]:
    return [w for w in words if w[:1].isalpha()]


def _graph_word(word: str, vocabulary: Vocabulary) -> bool:
    if any(word == o.name.lower() or word == o.color.lower() for o in vocabulary.objects):
        return True
    if slot_words.SHAPE_WORDS.get(word) in {o.shape for o in vocabulary.objects}:
        return True
    return any(word in re.sub(r"(?<=[a-z0-9])(?=[A-Z])", " ", s.name).lower().split() for s in vocabulary.skills) or (
        word in (s.name.lower() for s in vocabulary.skills)
    )


def _object_words(vocabulary: Vocabulary) -> list[str]:
    return sorted({o.color for o in vocabulary.objects} | {o.name for o in vocabulary.objects})


def _slot_words() -> set[str]:
    words: set[str] = set(_FUNCTION_WORDS)
    words |= set(slot_words.NUMBER_WORDS) | set(slot_words.UNITS) | set(slot_words.AXES) | set(slot_words.CLOCKWISE)
    words |= set(slot_words.ROTATION_VERBS) | set(slot_words.NOUNS) | set(slot_words.VERB_DIRECTIONS)
    words |= {w for phrase in slot_words.DIRECTIONS for w in phrase}
    return words


def what_can_be_said(vocabulary: Vocabulary) -> str:
    """Why nothing was understood, with sentences that would be, about the objects there are."""
    colors = [o.color for o in vocabulary.objects][:2] or ["red", "blue"]
    first, second = colors[0], colors[-1]
    examples = [
        f"pick up the {first} brick",
        f"put the {first} brick on the {second} one",
        "move the hand 5 cm up",
        "save the last 3 tasks as MySkill",
        "show the last 5 tasks",
    ]
    saved = [s.name for s in vocabulary.custom_skills][:1]
    if saved:
        examples.append(f"do {saved[0]} with the {second} brick")
    return "that is not an instruction I know; say, for example: " + "; ".join(f"'{e}'" for e in examples)
