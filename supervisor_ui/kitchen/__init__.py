"""The kitchen page: a person teaches Sophie in the browser (``sandtray kitchen serve``)."""

from supervisor_ui.kitchen.app import BrowserTeacher, KitchenApp

__all__ = ["BrowserTeacher", "KitchenApp"]
