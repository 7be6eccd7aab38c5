"""The child's screen: the Sandtray game a child plays on a touchscreen, in a browser.

A small page of its own (HTML, CSS and a script, no WebGL: a finger must feel the animal follow
it) over the project's JSON websocket API, as a ``child`` (``/``) or an ``observer`` (``/watch``),
served on a port of its own behind the tablet's door (:mod:`supervisor_ui.child_screen.server`).
The pictures are the tablet's (:mod:`supervisor_ui.child_screen.pictures`), the items, the food
web and the test's questions the game's own (:mod:`supervisor_ui.child_screen.page`).
"""

from supervisor_ui.child_screen.server import ChildScreen

__all__ = ["ChildScreen"]
