"""Hostile input, generated: more than a thousand bad messages from every role.

For each one the sender must get an ``error`` that names the problem (and its connection must go on
working), or - for an oversized frame - be closed with the documented code. Meanwhile an honest
supervisor must receive every event exactly once and in order, and the session must not notice: its
log is compared, event for event, with a twin session that ran the same ticks with no API at all.
(What is wrong only at the moment - a dead animal, a proposal no longer on screen - is the session's
to refuse, in its log: tests/api/test_api_refusals.py.)
"""

from __future__ import annotations

import contextlib
import json
import string
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import hypothesis.strategies as st
from hypothesis import HealthCheck, given, settings
from websockets.exceptions import ConnectionClosed

from sandtray.api import protocol as P
from sandtray.contract import Command, SessionView
from tests.api.conftest import CATALOGUE, WEB, serving, taught_session, wait_for

DEAD = "frog"
ANIMALS = list(WEB.animals)
ITEMS = list(WEB.names)
KEYS = [a.key for a in CATALOGUE.actions]


@dataclass(frozen=True)
class Case:
    role: str
    payload: str | bytes
    code: str | int
    """The expected error code (or close code, an int)."""
    names: tuple[str, ...] = ()
    """Texts the error message must contain: what was wrong."""


def not_json(text: str) -> bool:
    try:
        json.loads(text)
    except ValueError:
        return True
    return False


def msg(**fields: Any) -> str:
    return json.dumps({"v": 1, **fields})


junk_text = st.text(alphabet=string.printable + "éü€\x00", max_size=60).filter(not_json)
json_scalars = st.one_of(
    st.integers(),
    st.floats(allow_nan=False, allow_infinity=False),
    st.text(max_size=10),
    st.booleans(),
    st.none(),
)
json_values = st.recursive(
    json_scalars,
    lambda kids: (
        st.lists(kids, max_size=3) | st.dictionaries(st.text(max_size=5), kids, max_size=3)
    ),
    max_leaves=8,
)
not_a_key = st.text(alphabet=string.ascii_letters + ":_-", min_size=1, max_size=40).filter(
    lambda k: k not in KEYS
)
not_an_item = st.text(alphabet=string.ascii_letters + "-", min_size=1, max_size=20).filter(
    lambda i: i not in ITEMS and i != "gaze"
)
wrong_int = st.one_of(
    st.text(max_size=5),
    st.floats(allow_nan=False, allow_infinity=False),
    st.booleans(),
    st.lists(st.integers(), max_size=2),
    st.none(),
)


@st.composite
def cases(draw: st.DrawFn) -> Case:
    kind = draw(st.sampled_from([
        "junk", "not_object", "version", "unknown_type", "wrong_type", "extra_field", "missing_field",
        "unknown_action", "unknown_item", "not_an_animal", "control", "role", "duplicate_hello",
        "binary", "ack", "robot_report", "off_board", "oversized", "too_large", "huge_window",
        "surrogate",
]))  # fmt: skip
    if kind == "junk":
        return Case(
            draw(st.sampled_from(["supervisor", "observer", "child", "robot"])),
            draw(junk_text),
            "invalid_json",
        )
    if kind == "not_object":
        value = draw(json_values.filter(lambda v: not isinstance(v, dict)))
        return Case("observer", json.dumps(value), "not_an_object")
    if kind == "version":
        v = draw(
            st.one_of(
                st.integers().filter(lambda i: i != 1),
                st.text(max_size=3),
                st.none(),
                st.booleans(),
            )
        )
        return Case(
            "supervisor", json.dumps({"v": v, "type": "heartbeat"}), "version", ("version",)
        )
    if kind == "unknown_type":
        t = draw(
            st.one_of(
                st.text(max_size=12).filter(lambda t: t not in P.CLIENT_TYPES),
                st.integers(),
                st.none(),
            )
        )
        return Case("supervisor", msg(type=t), "unknown_type", (repr(t),))
    if kind == "wrong_type":
        field, body = draw(st.sampled_from([
            ("proposal", {"type": "respond", "response": "cancel"}),
            ("active", {"type": "selecting"}),
            ("x", {"type": "child_move", "animal": "mouse", "y": 0.1}),
        ]))  # fmt: skip
        bad = draw(
            wrong_int
            if field == "proposal"
            else st.one_of(st.text(max_size=4), st.lists(st.integers(), max_size=2))
        )
        role = "child" if body["type"] == "child_move" else "supervisor"
        return Case(role, msg(**body, **{field: bad}), "invalid_message", (field,))
    if kind == "extra_field":
        name = draw(
            st.text(alphabet=string.ascii_lowercase, min_size=1, max_size=8).filter(
                lambda n: n not in ("v", "type", "id", "attending")
            )
        )
        return Case(
            "supervisor",
            msg(type="heartbeat", **{name: draw(json_scalars)}),
            "invalid_message",
            (name,),
        )
    if kind == "missing_field":
        body, field = draw(st.sampled_from([
            ({"type": "respond", "proposal": 3}, "response"), ({"type": "select"}, "action"),
            ({"type": "control"}, "name"), ({"type": "robot_report", "ok": True}, "execution"),
        ]))  # fmt: skip
        role = "robot" if body["type"] == "robot_report" else "supervisor"
        return Case(role, msg(**body), "invalid_message", (field,))
    if kind == "unknown_action":
        key = draw(not_a_key)
        return Case(
            "supervisor", msg(type="select", action=key, items=[]), "unknown_action", (repr(key),)
        )
    if kind == "unknown_item":
        item = draw(not_an_item)
        return Case(
            "supervisor",
            msg(type="select", action="draw_attention:mouse", items=["mouse", item]),
            "unknown_item",
            (item,),
        )
    if kind == "not_an_animal":
        name = draw(st.sampled_from([i for i in ITEMS if i not in ANIMALS]) | not_an_item)
        return Case(
            "child",
            msg(type="child_move", animal=name, x=0.5, y=0.2),
            "not_an_animal",
            (repr(name),),
        )
    if kind == "control":
        name, value, names = draw(st.sampled_from([
            ("save_memory", "/tmp/x.npz", ("name",)), ("load_memory", "/etc/passwd", ("name",)),
            ("window", -1.0, ("window",)), ("window", "soon", ("window",)), ("child_speed", 0, ("child_speed",)),
            ("condition", "chaos", ("condition",)), ("pause", 3, ("pause",)), ("shutdown", None, ("name",)),
        ]))  # fmt: skip
        return Case(
            "supervisor", msg(type="control", name=name, value=value), "invalid_message", names
        )
    if kind == "huge_window":  # accepted once (only > 0 was checked): the tablet's clock froze
        value = draw(st.floats(60.0, 1e308, exclude_min=True) | st.integers(61, 10**15))
        return Case(
            "supervisor", msg(type="control", name="window", value=value), "invalid_message",
            ("window", "up to 60"),
        )  # fmt: skip
    if kind == "surrogate":  # a lone UTF-16 surrogate: valid JSON, no text (once a 1011 close)
        high = draw(st.integers(0xD800, 0xDFFF))
        where = draw(st.sampled_from(["id", "name", "type", "key"]))
        role = draw(st.sampled_from(["supervisor", "observer", "child", "robot"]))
        escaped = f"\\u{high:04x}"
        body = {
            "id": f'{{"v": 1, "type": "heartbeat", "id": "a{escaped}"}}',
            "name": f'{{"v": 1, "type": "hello", "role": "observer", "name": "{escaped}"}}',
            "type": f'{{"v": 1, "type": "heart{escaped}"}}',
            "key": f'{{"v": 1, "type": "heartbeat", "{escaped}": 1}}',
        }[where]
        return Case(role, body, "invalid_json", ("surrogate",))
    if kind == "role":
        role = draw(st.sampled_from(["observer", "child", "robot"]))
        return Case(role, msg(type="respond", proposal=1, response="skip"), "not_allowed", (role,))
    if kind == "duplicate_hello":
        return Case("observer", msg(type="hello", role="supervisor"), "duplicate_hello")
    if kind == "binary":
        return Case("supervisor", draw(st.binary(max_size=30)), "binary", ("binary",))
    if kind == "ack":
        return Case(
            "supervisor",
            msg(type="ack", tick=draw(st.integers(0, 10**6))),
            "lockstep",
            ("lockstep",),
        )
    if kind == "robot_report":
        execution = draw(st.integers(10**9, 2**40))
        return Case(
            "robot",
            msg(type="robot_report", execution=execution, ok=draw(st.booleans())),
            "not_in_progress",
            (str(execution),),
        )
    if kind == "off_board":
        x = draw(st.floats(1.0001, 1e9) | st.floats(-1e9, -0.0001))
        return Case(
            "child", msg(type="child_move", animal="mouse", x=x, y=0.2), "invalid_message", ("x",)
        )
    if kind == "too_large":  # valid JSON padded with whitespace: too big for its type or its role
        role = draw(st.sampled_from(["supervisor", "observer", "child", "robot"]))
        cap = P.ROLE_MAX_BYTES[role]
        if role == "supervisor" and draw(st.booleans()):
            body = msg(type="heartbeat")
            size = draw(st.integers(P.MAX_BYTES["heartbeat"] + 1, cap))
            names: tuple[str, ...] = ("heartbeat is at most 512",)
        else:
            body = msg(type="heartbeat", **({"k" * 20: 1} if draw(st.booleans()) else {}))
            size = draw(st.integers(cap + 1, 20_000))
            names = (role, str(cap), "not read")
        return Case(role, body[:-1] + " " * max(0, size - len(body)) + "}", "too_large", names)
    pad = "x" * draw(st.integers(70_000, 90_000))
    return Case("throwaway", msg(type="heartbeat", pad=pad), P.CLOSE_TOO_BIG)


class Quiet:
    """The twin's supervisor: attends, says nothing (like the honest client)."""

    attending = True

    def observe(self, event: Mapping[str, Any]) -> None:
        pass

    def poll(self, view: SessionView) -> Sequence[Command]:
        return []


class Robot:
    connected = True


def test_a_thousand_bad_messages_are_answered_and_change_nothing() -> None:
    twin = taught_session(supervisors=[Quiet()], max_duration_s=5000)
    twin.robot_link = Robot()
    with serving(
        taught_session(max_duration_s=5000),
        rate_per_s=1e6,
        burst=10**6,
        flood_limit=10**9,
        supervisor_bytes_per_s=1e9,
        client_bytes_per_s=1e9,
    ) as s:
        honest = s.client("supervisor", name="honest")
        clients = {
            role: s.client(role, name=f"fuzz-{role}")
            for role in ("supervisor", "observer", "child", "robot")
        }
        for sess in (s.session, twin):
            sess.start()
            sess.game.energies[sess.game.item(DEAD)] = 0.0  # one animal is dead from the start
        sent = {"n": 0, "ticks": 0}

        def tick(n: int) -> None:
            for _ in range(n):
                s.session.tick()
                twin.tick()
            sent["ticks"] += n

        tick(1)

        @settings(
            max_examples=1100, deadline=None, suppress_health_check=list(HealthCheck), database=None
        )
        @given(case=cases())
        def send_one(case: Case) -> None:
            sent["n"] += 1
            if case.role == "throwaway":
                c = s.client("observer", name="big")
                c.send(case.payload)
                code, reason = c.closed()
                assert code == case.code and "exceeds limit" in reason
                return
            c = clients[case.role]
            c.send(case.payload)
            err = c.expect("error")
            assert err["code"] == case.code, (case, err)
            assert err["message"]
            for text in case.names:
                assert text in err["message"], (case, err)
            if case.code == "unknown_type":
                assert err["allowed"] == list(P.CLIENT_TYPES)
            P.check_server(err)
            if sent["n"] % 25 == 0:
                beat()
                tick(12)

        def beat() -> None:
            """The honest supervisor's heartbeat, counted before the session ticks on (the
            interlock wants a sign of life within a few seconds of game time); then it reads what
            reached it, as a live client does (one that never reads stops answering the server's
            pings, and on a busy machine the run outlasts their timeout)."""
            signs = s.hub.signs_of_life
            honest.send({"v": 1, "type": "heartbeat"})
            wait_for(lambda: s.hub.signs_of_life > signs)
            with contextlib.suppress(TimeoutError):
                while True:
                    honest.recv(timeout=0.001)

        send_one()
        assert sent["n"] >= 1000
        beat()
        tick(20)
        # every connection still works
        for role, c in clients.items():
            c.send({"v": 1, "type": "heartbeat"})
            c.send("{")
            assert c.expect("error")["code"] == "invalid_json", role

        # the session did not notice: same log as the twin that ran without the API
        def strip(events: list[dict[str, Any]]) -> list[str]:
            return [json.dumps(e, sort_keys=True) for e in events]

        assert strip(s.session.log.events) == strip(twin.log.events)
        assert not [e for e in s.session.log.events if e["type"] == "error"]
        assert (
            sum(e["type"] == "proposal" for e in twin.log.events) > 3
        )  # the session was busy meanwhile
        # the honest supervisor got every event exactly once, in order
        last = s.session.log.events[-1]["seq"]
        got: list[int] = [e["seq"] for e in honest.events()]
        try:
            while not got or got[-1] < last:
                m = honest.recv()
                if m["type"] == "event":
                    got.append(m["event"]["seq"])
        except (TimeoutError, ConnectionClosed) as e:  # pragma: no cover - a failure to report
            raise AssertionError(f"honest client stopped at {got[-1:]}, log ends at {last}") from e
        assert got == list(range(honest.snapshot["seq"] if honest.snapshot else 0, last + 1))
        print(
            f"{sent['n']} bad messages, {sent['ticks']} ticks, {len(got)} events to the honest client"
        )
