"""Safe log lines about requests, and a limit on refused requests per client address.

Whatever a request carries (its path, its Host) is written to the log only through
``printable``: control characters are escaped (a ``%0a`` in a path cannot start a forged log
line) and the length is capped (a 60 kB path cannot fill the disk).

``RefusalLimiter`` is a token bucket per client address for requests the service refuses before
they reach an endpoint (no token, a wrong one, a foreign Host): ``burst`` at once, then ``rate``
per second. Beyond that they get 429 and are not logged one by one; the next line logged for that
address says how many were left out.
"""

from __future__ import annotations

import threading
import time
from collections import OrderedDict
from dataclasses import dataclass

from instructo.server.asgi import Scope

MAX_LOGGED = 200  # characters of one request-given value in a log line


def printable(text: str, limit: int = MAX_LOGGED) -> str:
    """``text`` with every non-printable character escaped (``\\n``, ``\\x1b``, ``\\u2028``), cut to ``limit``."""
    out: list[str] = []
    length = 0
    for index, char in enumerate(text):
        piece = char if char.isprintable() and char != "\\" else _escape(char)
        if length + len(piece) > limit:
            out.append(f"...(+{len(text) - index} chars)")
            break
        out.append(piece)
        length += len(piece)
    return "".join(out)


def _escape(char: str) -> str:
    if char == "\\":
        return "\\\\"
    special = {"\n": "\\n", "\r": "\\r", "\t": "\\t"}
    if char in special:
        return special[char]
    code = ord(char)
    return f"\\x{code:02x}" if code < 0x100 else f"\\u{code:04x}" if code < 0x10000 else f"\\U{code:08x}"


def client_address(scope: Scope) -> str:
    """The client's address without its port: what the limit counts by."""
    client = scope.get("client")
    return str(client[0]) if client else "unknown"


@dataclass
class _Bucket:
    tokens: float
    stamp: float
    suppressed: int = 0


class RefusalLimiter:
    """``burst`` refused requests per client address at once, then ``rate`` per second; thread-safe."""

    def __init__(self, burst: int = 30, rate: float = 1.0, max_addresses: int = 10_000) -> None:
        self.burst, self.rate, self.max_addresses = burst, rate, max_addresses
        self._buckets: OrderedDict[str, _Bucket] = OrderedDict()
        self._lock = threading.Lock()

    def allow(self, address: str) -> bool:
        """Whether one more refused request from ``address`` is answered normally (and logged)."""
        now = time.monotonic()
        with self._lock:
            bucket = self._buckets.pop(address, None) or _Bucket(float(self.burst), now)
            self._buckets[address] = bucket  # most recently seen last
            while len(self._buckets) > self.max_addresses:
                self._buckets.popitem(last=False)
            bucket.tokens = min(float(self.burst), bucket.tokens + (now - bucket.stamp) * self.rate)
            bucket.stamp = now
            if bucket.tokens >= 1.0:
                bucket.tokens -= 1.0
                return True
            bucket.suppressed += 1
            return False

    def suppressed_note(self, address: str) -> str:
        """``" (and N more refused unlogged)"`` once after requests were left out of the log; else ""."""
        with self._lock:
            bucket = self._buckets.get(address)
            if bucket is None or not bucket.suppressed:
                return ""
            count, bucket.suppressed = bucket.suppressed, 0
        return f" (and {count} more refused, unlogged, by the rate limit)"

    def retry_after(self, address: str) -> int:
        """Seconds until ``address`` may be refused normally again."""
        with self._lock:
            bucket = self._buckets.get(address)
            missing = 1.0 - bucket.tokens if bucket is not None else 0.0
        return max(1, int(missing / self.rate + 0.999))
