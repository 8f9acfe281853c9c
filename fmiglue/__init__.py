"""fmiglue: the FMI 2.0 glue shared by every FMU of this project (pythonfmu 0.7.0 underneath).

The model code of an FMU (its variable table and equations) stays apart; this
package does the FMI part once, as Reference-FMUs share their ``fmi2Functions.c``:
variable registration in table order, typed get/set with the checks the
standard asks for, the doStep guard, FMU state and its byte codec, and the
mapping of refusals onto the statuses pythonfmu can return (see
:mod:`fmiglue.slave` and docs/interoperability.md, "Status mapping").

It imports nothing but the standard library and pythonfmu, and it is bundled,
as a top-level package, into the ``resources/`` of every FMU that uses it.
"""
from .table import Refusal, Variable

__all__ = ["Refusal", "Variable"]
