"""A controller in a process of its own, to be killed by the restart test.

python controller_process.py DATA_DIR
"""

from __future__ import annotations

import sys
import time

from instructo import Session


def main() -> None:
    with Session(data_dir=sys.argv[1], robot="twin"):
        print("ready", flush=True)
        while True:
            time.sleep(1)


if __name__ == "__main__":
    main()
