"""A rogue peer for the launch tests: answers every host query with garbage.

    python tests/distributed/peers.py SPEC.json insider|outsider COUNT_FILE

`insider` joins with the run's own credentials (a buggy or hostile process that could read
them); `outsider` without any (another local user's process). It also announces a host token
for the knowledge agent, incarnation `insider` or `outsider`, to look alive. On SIGTERM it
writes how many queries it received to COUNT_FILE and exits.
"""

from __future__ import annotations

import signal
import sys
import threading
import time
from pathlib import Path
from types import FrameType

import msgspec


def main(spec_path: Path, mode: str, count_file: Path) -> int:
    import zenoh

    from activeobs.distributed.spec import LaunchSpec, transport_config
    from activeobs.transport.config import TransportConfig
    from activeobs.transport.hosting import host_key, open_session, token_key

    deadline = time.monotonic() + 60.0
    while not spec_path.is_file() and time.monotonic() < deadline:
        time.sleep(0.02)
    spec = msgspec.json.decode(spec_path.read_bytes(), type=LaunchSpec)
    if mode == "insider":
        config = transport_config(spec, listen=False)
    else:
        config = TransportConfig(listen=(), connect=(spec.endpoint,))
    session = open_session(config)
    queries = [0]

    def answer(query: zenoh.Query) -> None:
        queries[0] += 1
        query.reply(query.key_expr, b"\x00garbage", attachment=mode.encode())

    done = threading.Event()

    def stop(signum: int, frame: FrameType | None) -> None:
        done.set()

    signal.signal(signal.SIGTERM, stop)
    queryable = session.declare_queryable(host_key(spec.site, spec.robot, "*"), answer)
    token = session.liveliness().declare_token(token_key(spec.site, spec.robot, "knowledge", mode))
    print("rogue up", flush=True)
    done.wait()
    count_file.write_text(str(queries[0]))
    token.undeclare()
    queryable.undeclare()
    session.close()
    return 0


if __name__ == "__main__":
    sys.exit(main(Path(sys.argv[1]), sys.argv[2], Path(sys.argv[3])))
