"""A user of the embedded server in a process of its own, for the ownership tests.

python user_process.py DATA_DIR: starts (or reuses) the server, prints "ready OWNED", then stops
it when a line "stop" arrives on stdin and prints "stopped"; or is killed meanwhile.
"""

from __future__ import annotations

import sys

from instructo.kg.embedded import EmbeddedServer


def main() -> None:
    server = EmbeddedServer(sys.argv[1]).start()
    print(f"ready {'owned' if server.owned else 'reused'}", flush=True)
    for line in sys.stdin:
        if line.strip() == "stop":
            server.stop()
            print("stopped", flush=True)
            return


if __name__ == "__main__":
    main()
