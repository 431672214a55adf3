"""One way for Totter's resources (browsers, servers, evaluators) to be ``with``-blocks."""

from __future__ import annotations

from typing import Any


class Closing:
    """``with obj:`` opens the resource (:meth:`_open`) and always ends with ``close()``."""

    def _open(self) -> Any:
        """What ``with`` yields once the resource is ready (default: the object itself)."""
        return self

    def close(self) -> None:
        """Release the resource (idempotent)."""

    def __enter__(self) -> Any:
        return self._open()

    def __exit__(self, *exc_info: object) -> None:
        self.close()
