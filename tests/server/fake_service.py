"""``instructo serve`` on the kinematic fake robot, for the fast tests of one piece (run as a script).

python fake_service.py DATA_DIR [TICKS]
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

from instructo.server import serve
from tests.fakes import FakeRobot

OBJECTS = {"red": (0.55, 0.2, 0.025), "blue": (0.55, -0.2, 0.025), "yellow": (0.38, 0.2, 0.05)}

if __name__ == "__main__":
    ticks = int(sys.argv[2]) if len(sys.argv) > 2 else 2
    serve(port=0, data_dir=sys.argv[1], robot=FakeRobot(OBJECTS, ticks=ticks))
