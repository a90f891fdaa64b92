"""A second process for the graph tests: writes tasks and prints each acknowledged id.

python writer_process.py DATA_DIR GRAPH COUNT [DELAY_S [FSYNC]]
"""

from __future__ import annotations

import sys
import time

from instructo.kg import AgentRecord, SkillKind, SkillRecord, TaskRequest
from instructo.kg.embedded import EmbeddedServer
from instructo.kg.falkordb_backend import FalkorDBBackend
from instructo.kg.store import GraphStore


def main() -> None:
    data_dir, graph, count = sys.argv[1], sys.argv[2], int(sys.argv[3])
    delay = float(sys.argv[4]) if len(sys.argv) > 4 else 0.0
    fsync = sys.argv[5] if len(sys.argv) > 5 else "everysec"
    server = EmbeddedServer(data_dir, fsync=fsync).start()  # reuses the server if one runs
    store = GraphStore(FalkorDBBackend(graph, unix_socket=str(server.socket_path)))
    if not store.agents():
        store.add_agent(AgentRecord("panda"))
        store.add_skill(SkillRecord("Gripper", SkillKind.BASE, "Gripper(on)"))
    print("ready", flush=True)
    for i in range(count):
        task = store.insert_task(TaskRequest("Gripper", f"gripper({i})", "panda", {"i": i}))
        print(task.element_id, flush=True)  # printed only once the server acknowledged it
        if delay:
            time.sleep(delay)
    print("done", flush=True)


if __name__ == "__main__":
    main()
