"""The protocol's models, its exported schema and the protocol page agree with each other."""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

import pytest

from sandtray.api import protocol as P
from sandtray.contract import Board, ProposalView, SessionView

DOCS = Path(__file__).resolve().parents[2] / "docs"
SERVER_TYPES = ("snapshot", "event", "view", "tick", "perform", "result", "error")


def is_event(obj: dict[str, Any]) -> bool:
    """A log event (it has a round and a time) rather than a protocol message."""
    return "round" in obj and "t" in obj


def doc_examples() -> list[dict[str, Any]]:
    """Every JSON object in the ```json blocks of docs/protocol.md (a block: one object, or one a line)."""
    out = []
    for block in re.findall(r"```json\n(.*?)```", (DOCS / "protocol.md").read_text(), re.S):
        try:
            out.append(json.loads(block))
        except json.JSONDecodeError:
            out += [json.loads(line) for line in block.splitlines() if line.strip()]
    return out


def test_the_schema_file_is_up_to_date() -> None:
    assert (DOCS / "protocol.schema.json").read_text() == P.schema_text(), (
        "regenerate it: python -m sandtray.api.protocol > docs/protocol.schema.json"
    )


def test_every_message_type_has_a_valid_example_on_the_protocol_page() -> None:
    examples = doc_examples()
    messages = [e for e in examples if not is_event(e)]
    for m in messages:
        if m["type"] in P.CLIENT_TYPES:
            P.parse_client(json.dumps(m))
        else:
            P.check_server(m)
    assert {m["type"] for m in messages} == set(P.CLIENT_TYPES) | set(SERVER_TYPES)
    events = [e for e in examples if is_event(e)]
    assert events and all({"v", "seq", "type", "round", "t"} <= e.keys() for e in events)
    for e in events:  # each as its type's model, made from the contract, says it is
        P.EVENT_ADAPTER.validate_python(e)


def test_the_examples_also_validate_against_the_exported_schema() -> None:
    jsonschema = pytest.importorskip("jsonschema")
    schema = json.loads((DOCS / "protocol.schema.json").read_text())
    validator = jsonschema.Draft202012Validator(schema)
    for m in doc_examples():
        if not is_event(m):
            validator.validate(m)
    with pytest.raises(jsonschema.ValidationError):
        validator.validate({"v": 1, "type": "respond", "proposal": "3", "response": "cancel"})


@pytest.mark.parametrize(
    ("text", "code", "needle"),
    [
        ("{", "invalid_json", "not valid JSON"),
        ('{"v": 1, "type": "heartbeat", "n": NaN}', "invalid_json", "NaN"),
        ('{"v": 1, "type": "heartbeat", "n": ' + "9" * 5000 + "}", "invalid_json", "not valid JSON"),
        ("[" * 100_000, "invalid_json", "not valid JSON"),
        ("[1, 2]", "not_an_object", "list"),
        ('{"type": "heartbeat"}', "version", "None"),
        ('{"v": 2, "type": "heartbeat"}', "version", "2"),
        ('{"v": true, "type": "heartbeat"}', "version", "True"),
        ('{"v": 1, "type": "jump"}', "unknown_type", "'jump'"),
        ('{"v": 1, "type": "respond", "proposal": "3", "response": "cancel"}', "invalid_message", "proposal"),
        ('{"v": 1, "type": "respond", "proposal": 3, "response": "nope"}', "invalid_message", "'do_it'"),
        ('{"v": 1, "type": "respond", "proposal": 0, "response": "skip"}', "invalid_message", "or equal to 1"),
        ('{"v": 1, "type": "selecting", "active": 1}', "invalid_message", "active"),
        ('{"v": 1, "type": "heartbeat", "extra": 1}', "invalid_message", "extra"),
        ('{"v": 1, "type": "select"}', "invalid_message", "action: Field required"),
        ('{"v": 1, "type": "child_move", "animal": "eagle", "x": -1, "y": 0}', "invalid_message", "x"),
        ('{"v": 1, "type": "control", "name": "load_memory", "value": "/etc/passwd"}', "invalid_message", "name"),
        ('{"v": 1, "type": "hello", "role": "admin"}', "invalid_message", "role"),
        ('{"v": 1, "type": "ack", "tick": 1, "commands": [{"v": 1, "type": "hello", "role": "robot"}]}',
         "invalid_message", "commands.0"),
    ],
)  # fmt: skip
def test_bad_messages_are_named(text: str, code: str, needle: str) -> None:
    with pytest.raises(P.ProtocolError) as e:
        P.parse_client(text)
    assert e.value.code == code
    assert needle in e.value.message
    P.check_server(e.value.to_message())


def test_the_message_id_is_echoed_even_when_the_rest_is_bad() -> None:
    with pytest.raises(P.ProtocolError) as e:
        P.parse_client(
            '{"v": 1, "type": "respond", "id": "r-1", "proposal": "x", "response": "skip"}'
        )
    assert e.value.re == "r-1"


def test_views_cross_the_wire_exactly() -> None:
    view = SessionView(
        t=12.3, round=2, rounds=4, condition="supervised", window_s=None, paused=False, over=False,
        points=101.25, board=Board(positions={"eagle": (0.1 + 0.2, 1 / 3)},
        energies={"eagle": 0.7000000000000001}, alive=frozenset({"eagle"})), animals=("eagle",),
        proposal=ProposalView(
            id=3, action="move_close:eagle:mouse", sentence="Move the eagle close to the mouse",
            subject="eagle", target="mouse", destination=(0.25, 0.125), highlights=("eagle", "mouse"),
            similarity=0.91, expected_reward=0.91, offered_at=11.0, deadline=13.0,
        ),
        robot_action=None, robot_busy_until=-1.0, child_gaze="away", last_child_touch=("eagle", 10.5),
    )  # fmt: skip
    wire = json.loads(json.dumps(P.view_to_wire(view)))
    P.ViewModel.model_validate(wire)
    assert P.view_from_wire(wire) == view
