"""Exit statuses of every gearmod command (the CLI, ``gearmod report`` included): the one table.

=====  =====================  ==============================================================
code   name                   meaning
=====  =====================  ==============================================================
0      ``OK``                 done; the result is inside the model's validity range
1      ``INTERNAL``           a bug in gearmod (one line on stderr asks for a report)
2      ``INPUT``              bad input: a flag, a spec/DESIGN file field, a run folder;
                              one line ``gearmod: error: <field>: <reason>``
3      ``OS``                 an operating-system / installation / output error (unwritable or
                              full folder, --out is a file, stdout closed, the compiled kernel
                              not built); one line ``gearmod: error: ...``
4      ``INFEASIBLE``         the run finished but no design satisfied the constraints;
                              the reasons are counted in the summary and the run record
5      ``OUTSIDE_VALIDITY``   results were written but lie outside the model's validity (e.g. a
                              load beyond the contact model's range, a gear outside the
                              calibration); flagged in the summary and the JSON
130    ``INTERRUPTED``        interrupted (SIGINT/SIGTERM); a resumable run keeps its checkpoint
=====  =====================  ==============================================================
"""

from __future__ import annotations

OK = 0
INTERNAL = 1
INPUT = 2
OS = 3
INFEASIBLE = 4
OUTSIDE_VALIDITY = 5
INTERRUPTED = 130

TABLE = (
    (OK, "OK", "done; the result is inside the model's validity range"),
    (INTERNAL, "INTERNAL", "a bug in gearmod (one line on stderr asks for a report)"),
    (INPUT, "INPUT", "bad input: a flag, a spec/DESIGN file field, a run folder"),
    (OS, "OS", "an operating-system, installation or output error (unwritable or full folder, --out is a file, "
           "stdout closed, the compiled kernel not built)"),
    (INFEASIBLE, "INFEASIBLE", "the run finished but no design satisfied the constraints"),
    (OUTSIDE_VALIDITY, "OUTSIDE_VALIDITY", "results lie outside the model's validity range (flagged)"),
    (INTERRUPTED, "INTERRUPTED", "interrupted (SIGINT/SIGTERM); a resumable run keeps its checkpoint"),
)


class GearmodExit(Exception):
    """Raised by a command to end with a given status after its output is written.

    ``status`` one of the codes above; ``message`` one line for stderr (may be empty).
    """

    def __init__(self, status: int, message: str = ""):
        self.status = int(status)
        self.message = message
        super().__init__(message)

    def __reduce__(self):
        return (type(self), (self.status, self.message))
