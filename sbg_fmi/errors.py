"""``FmuError``: the one error type for an FMU that refused or failed a call, on the host side.

Like fmpy's ``FMICallException`` it carries the call and the FMI status, and
also whether the FMU's state diverged (its ``refusal`` output,
:class:`fmiglue.Refusal`), and the FMU's own last log messages. Callers decide
on the fields, never on the message text. It pickles with its fields (process
pools send worker errors back).
"""
from __future__ import annotations

STATUS = ("OK", "Warning", "Discard", "Error", "Fatal", "Pending")
"""FMI 2.0 status names by value."""


class FmuError(RuntimeError):
    """An FMI call was refused or failed.

    Attributes
    ----------
    call : str
        The call, e.g. ``"fmi2DoStep(t = 0.0, h = 1e-4)"`` or ``"fmi2SetReal(damping_ratio)"``.
    status : str or None
        Its FMI status name (``"Discard"``, ``"Error"``, ``"Fatal"``); None where the engine does not say.
    reason : str
        What the FMU said (its last error message), else the engine's message.
    diverged : bool
        The state turned non-finite or ran away (nothing a master can correct by changing an input).
    log : tuple of str
        The FMU's last log messages.
    """

    def __init__(self, call: str, status: str | None, reason: str, diverged: bool = False, log: tuple = ()):
        self.call, self.status, self.reason = call, status, reason
        self.diverged, self.log = bool(diverged), tuple(log)
        status_text = f" (status {status})" if status else ""
        super().__init__(f"{call} refused{status_text}: {reason}")

    def __reduce__(self):
        return type(self), (self.call, self.status, self.reason, self.diverged, self.log)
