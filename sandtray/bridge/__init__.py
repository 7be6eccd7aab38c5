"""The robot bridge: a robot (or a stand-in) joins a session over the websocket API, performs each
action the session gives it and reports when it is done (``sandtray robot``, docs/robot.md).

:class:`RobotBody` is what a physical robot implements; :class:`TimedBody` with an
:class:`EspeakVoice` is the shipped stand-in (espeak-ng to the speakers or into files, each
gesture for the action's duration); :class:`RobotBridge` is the client.
"""

from sandtray.bridge.body import Order, Outcome, RobotBody, TimedBody
from sandtray.bridge.client import BridgeRun, RobotBridge
from sandtray.bridge.voice import EspeakVoice, SilentVoice, Voice

__all__ = [
    "BridgeRun",
    "EspeakVoice",
    "Order",
    "Outcome",
    "RobotBody",
    "RobotBridge",
    "SilentVoice",
    "TimedBody",
    "Voice",
]
