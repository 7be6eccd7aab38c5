"""The session's contract: every name a supervisor, a client, a bot or a reader of the log speaks,
defined once.

* :mod:`~sandtray.contract.vocab` -- the vocabularies (``Response``, ``Outcome``, ``Condition``,
  ``ControlName``, ``Role``, ``Seat``, the sources, the refusal and error codes), each a
  ``Literal`` with its values beside it;
* :mod:`~sandtray.contract.views` -- what a supervisor sees: :class:`Board`, :class:`ProposalView`,
  :class:`SessionView`;
* :mod:`~sandtray.contract.commands` -- what it sends, with the limits of every field and the rule
  of every value (:class:`Refusal`).

The websocket protocol (:mod:`sandtray.api.protocol`) is made from these classes, not written beside
them; tests drive every value of every vocabulary through the session, the API, the tablet and the
bots.
"""

from sandtray.contract.commands import (
    COMMANDS,
    MAX_CHILD_SPEED,
    MAX_PATH_CHARS,
    MAX_WINDOW_S,
    UNDO_WINDOW_S,
    WIRE_COMMANDS,
    Answers,
    ChildTouch,
    Command,
    Control,
    Refusal,
    Respond,
    RobotReport,
    Seen,
    Select,
    Selecting,
    Sent,
    Undo,
    check_condition,
    check_control,
    check_memory_name,
    describe,
)
from sandtray.contract.views import Board, ProposalView, SessionView
from sandtray.contract.vocab import (
    CONDITIONS,
    CONTROL_NAMES,
    ENDINGS,
    OUTCOMES,
    RESPONSES,
    ROLES,
    SEATS,
    Condition,
    ControlName,
    Ending,
    ErrorCode,
    Outcome,
    RefusalCode,
    Response,
    Role,
    Seat,
)

__all__ = [
    "COMMANDS",
    "CONDITIONS",
    "CONTROL_NAMES",
    "ENDINGS",
    "MAX_CHILD_SPEED",
    "MAX_PATH_CHARS",
    "MAX_WINDOW_S",
    "OUTCOMES",
    "RESPONSES",
    "ROLES",
    "SEATS",
    "UNDO_WINDOW_S",
    "WIRE_COMMANDS",
    "Answers",
    "Board",
    "ChildTouch",
    "Command",
    "Condition",
    "Control",
    "ControlName",
    "Ending",
    "ErrorCode",
    "Outcome",
    "ProposalView",
    "Refusal",
    "RefusalCode",
    "Respond",
    "Response",
    "RobotReport",
    "Role",
    "Seat",
    "Seen",
    "Select",
    "Selecting",
    "Sent",
    "SessionView",
    "Undo",
    "check_condition",
    "check_control",
    "check_memory_name",
    "describe",
]
