"""English in: ``POST /api/translate`` turns a sentence into checked instruction calls; nothing runs.

The page shows the calls and sends them to ``/api/execute``, where they are parsed and checked
again like anything typed.
"""

from __future__ import annotations

from fastapi import APIRouter
from starlette.concurrency import run_in_threadpool

from instructo.errors import ValidationError
from instructo.server import schemas
from instructo.server.instructions import ERRORS, Service

router = APIRouter(prefix="/api")


@router.post("/translate", response_model=schemas.TranslationOut, responses=ERRORS)
async def translate(body: schemas.Sentence, state: Service) -> schemas.TranslationOut:
    """The instruction calls a plain-English sentence means, from the graph's objects and skills;
    or none, with the reason and the closest candidates, when it is unclear, unknown or unsafe."""
    from instructo.nl import translate_for

    if not isinstance(body.text, str):
        raise ValidationError(f"text must be a sentence as a string, got {type(body.text).__name__}")
    translation = await run_in_threadpool(translate_for, state.session, body.text)
    return schemas.TranslationOut(**translation.to_dict())
