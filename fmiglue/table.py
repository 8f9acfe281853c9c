"""The variable-table row and the refusal codes (no pythonfmu here: the build reads them too)."""
from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum


@dataclass(frozen=True)
class Variable:
    """One FMI variable: name, causality, variability, type, unit, start, description.

    A table of these is the interface contract of an FMU; pythonfmu numbers the
    variables in registration order, so a table's order is its value-reference
    map and rows are only ever appended.
    """

    name: str
    causality: str
    variability: str
    type: str
    unit: str
    start: object
    description: str


class Refusal(IntEnum):
    """Why an FMU refused a call: the value of an FMU's ``refusal`` output after the call.

    ``DIVERGED`` is the only code that says the state itself went wrong (a
    non-finite state or a free-mode runaway); every other code is a bad
    request that a master can correct.
    """

    NONE = 0
    PARAMETER = 1
    """A parameter (or data set) the model cannot be built from."""
    INPUT = 2
    """An input outside its range."""
    CALL = 3
    """A call the FMU cannot serve: unknown value reference, wrong type, a set of an output or of a
    fixed parameter after initialization, a wrong communication point or step size, a bad state."""
    BUDGET = 4
    """The communication step needs more internal steps than one doStep may take."""
    DIVERGED = 5
    """The state turned non-finite or ran away: nothing was integrated."""
