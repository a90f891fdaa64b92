"""Fast Downward's translator, kept imported in a process of its own: PDDL text in, SAS task text out.

``instructo.plan.fast_downward`` starts it as a script (no instructo import, so it is ready once the
translator is) the first time it plans, and keeps it for the life of the process:

    python translator.py      one JSON request per line on stdin: {"domain": ..., "problem": ...}
                              one JSON answer per line on the original stdout: {"sas": ...} or {"error": ...}

The translator prints its progress with ``print``; that goes to /dev/null here, so the answers' pipe
carries answers only. It runs the steps of the translator's ``main()`` on text instead of files.
"""

from __future__ import annotations

import io
import json
import os
import sys


def main() -> None:
    answers = os.fdopen(os.dup(sys.stdout.fileno()), "w")
    sys.stdout = open(os.devnull, "w")  # noqa: SIM115 - for the life of the worker

    from fast_downward.translate import main as translator
    from fast_downward.translate import normalize
    from fast_downward.translate.options import set_options
    from fast_downward.translate.pddl_parser import lisp_parser, parsing_functions

    set_options(["domain.pddl", "problem.pddl"])
    answers.write(json.dumps({"ready": True}) + "\n")
    answers.flush()
    for line in sys.stdin:
        request = json.loads(line)
        try:
            task = parsing_functions.parse_task(
                lisp_parser.parse_nested_list(request["domain"].splitlines()),
                lisp_parser.parse_nested_list(request["problem"].splitlines()),
            )
            normalize.normalize(task)
            sas = io.StringIO()
            translator.pddl_to_sas(task).output(sas)
            answer = {"sas": sas.getvalue()}
        except Exception as exc:  # the caller turns it into a PlanningError that names it
            answer = {"error": f"{type(exc).__name__}: {exc}"}
        answers.write(json.dumps(answer) + "\n")
        answers.flush()


if __name__ == "__main__":
    main()
