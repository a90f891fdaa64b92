"""English in: ``POST /api/translate`` turns a sentence into checked instruction calls; nothing runs.

The page shows the calls and sends them to ``/api/execute``, where they are parsed and checked
again like anything typed.
"""

from __future__ import annotations

from fastapi import APIRouter
from fastapi.responses import JSONResponse
from starlette.concurrency import run_in_threadpool

from instructo.errors import ValidationError
from instructo.server import schemas
from instructo.server.errors import error_response
from instructo.server.instructions import ERRORS, Service

router = APIRouter(prefix="/api")


@router.post(
    "/translate",
    response_model=schemas.TranslationOut,
    responses={**ERRORS, 503: {"model": schemas.ErrorOut, "description": "the graph or the language model is missing"}},
)
async def translate(body: schemas.Sentence, state: Service) -> schemas.TranslationOut | JSONResponse:
    """The instruction calls a plain-English sentence means, from the graph's objects and skills;
    or none, with the reason and the closest candidates, when it is unclear, unknown or unsafe."""
    from instructo.nl import ModelUnavailableError, translate_for

    if not isinstance(body.text, str):
        raise ValidationError(f"text must be a sentence as a string, got {type(body.text).__name__}")
    try:
        translation = await run_in_threadpool(translate_for, state.session, body.text)
    except ModelUnavailableError as exc:  # the service works without it: typed instructions still run
        words = str(exc).split("; ")[0]  # the install command, not the folder it looked in
        return error_response(503, "ModelUnavailableError", f"{words}; typed instructions work without it")
    return schemas.TranslationOut(**translation.to_dict())
