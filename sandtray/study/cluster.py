"""Running a study's sessions as Ray tasks (``sandtray study ... --ray ADDRESS``; the ``[cluster]``
extra). The sessions are the same function the local processes run (:func:`runner.run_session`); a
task needs nothing but its arguments and returns everything it made, so the cluster needs no shared
disk. ``local`` starts a Ray instance in this process (what the tests use)."""

from __future__ import annotations

from collections.abc import Callable
from concurrent.futures import Future
from typing import Any


class RayBackend:
    """Ray tasks; ``capacity`` is the cluster's CPU count (sessions in flight at once)."""

    def __init__(self, address: str, *, num_cpus: int | None = None) -> None:
        try:
            import ray
        except ImportError:
            raise RuntimeError(
                'option --ray: Ray is not installed (pip install -e ".[cluster]")'
            ) from None
        self._ray = ray
        self._started = not ray.is_initialized()
        if self._started:
            kwargs: dict[str, Any] = {"include_dashboard": False, "log_to_driver": False}
            if address == "local":
                ray.init(num_cpus=num_cpus, **kwargs)
            else:
                try:
                    ray.init(address=address, runtime_env=_code_env(), **kwargs)
                except (ConnectionError, ValueError, RuntimeError) as e:
                    raise RuntimeError(f"option --ray {address}: cannot connect: {e}") from None
        self.capacity = max(int(ray.cluster_resources().get("CPU", 1)), 1)
        self._remote: dict[Callable[..., Any], Any] = {}

    def submit(self, fn: Callable[..., dict[str, Any]], *args: Any) -> Future[dict[str, Any]]:
        if fn not in self._remote:
            self._remote[fn] = self._ray.remote(num_cpus=1)(fn)
        future: Future[dict[str, Any]] = self._remote[fn].remote(*args).future()
        return future

    def close(self) -> None:
        if self._started:
            self._ray.shutdown()


def _code_env() -> dict[str, Any]:
    """Ship this checkout's packages to the cluster's workers (its Python needs the dependencies)."""
    import partial_state
    import sandtray
    import scenarios
    import supervisor_ui

    return {"py_modules": [sandtray, partial_state, scenarios, supervisor_ui]}
