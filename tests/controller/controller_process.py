"""A controller in a process of its own, to be killed by the restart test.

python controller_process.py DATA_DIR [REALTIME]   (REALTIME: pace the twin, 1.0 is real time)
"""

from __future__ import annotations

import sys
import time

from instructo import Session


def main() -> None:
    realtime = float(sys.argv[2]) if len(sys.argv) > 2 else None
    with Session(data_dir=sys.argv[1], robot="twin", realtime=realtime):
        print("ready", flush=True)
        while True:
            time.sleep(1)


if __name__ == "__main__":
    main()
