"""Agent messages over Zenoh on loopback, between two processes (peer mode, plain TCP).

An echo process connects to this one. Figures, for an Envelope carrying a typical payload (a
six-step task sequence):
- pub/sub round trip: publish on one topic, the echo process republishes on another;
- request/reply round trip: one query to the echo process's server, one reply;
- one way: messages/s for a burst published back to back (reliable, BLOCK congestion
  control), counted by the echo process, which must receive every one. Python's encode,
  decode and handler call per message bound this, not zenoh (printed for comparison).

    python benchmarks/bench_zenoh.py [--round-trips 2000] [--burst 50000]
"""

from __future__ import annotations

import argparse
import multiprocessing
import socket
import statistics
import threading
import time

from msgspec.structs import replace

from activeobs.domain.behaviors import TaskStep
from activeobs.domain.facts import Fact
from activeobs.runtime.messages import Envelope, RunFinished, TaskSequence, decode, encode
from activeobs.transport import InboxQueue, TransportConfig, ZenohTransport

SITE, ROBOT = "bench", "r1"


def on(book: str, place: str) -> Fact:
    """The library domain's location fact."""
    return Fact("on", (book, place))


PING, PONG, ECHO, BURST, DONE, STOP = (
    "bench/ping",
    "bench/pong",
    "bench/echo",
    "bench/burst",
    "bench/done",
    "bench/stop",
)
SETUP_TIMEOUT_S = 10.0
WARMUP = 200


def typical_envelope(seq: int) -> Envelope:
    """A planned sequence, as the task decision agent publishes it: six steps."""
    steps = []
    for i, (behavior, args) in enumerate(
        [
            ("goto_shelf", ("shelf_1",)),
            ("fetch", ("book_1", "shelf_1")),
            ("goto_table", ("table_4",)),
            ("place", ("book_1", "table_4")),
            ("goto_shelf", ("shelf_3",)),
            ("fetch", ("book_2", "shelf_3")),
        ]
    ):
        preconditions = (on(args[0], args[1]),) if behavior == "fetch" else ()
        steps.append(TaskStep(f"s{i}", behavior, args, preconditions, (), 12.5, 40.0, args[-1]))
    payload = TaskSequence(f"plan_{seq}", 12.0, tuple(steps), "knowledge changed: on(book_2, ?)")
    return Envelope(PING, "task_decision", seq, 12.0, payload)


def free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port: int = probe.getsockname()[1]
    return port


def echo_process(port: int, burst: int) -> None:
    """The other side: echoes pings, serves echo requests, counts the burst."""
    config = TransportConfig(listen=(), connect=(f"tcp/127.0.0.1:{port}",))
    stop = threading.Event()
    received = 0
    with ZenohTransport(config, SITE, ROBOT, name="echo") as bus:

        def pong(envelope: Envelope) -> None:
            bus.publish(PONG, Envelope(PONG, "echo", envelope.seq, envelope.t_s, envelope.payload))

        def count(envelope: Envelope) -> None:
            nonlocal received
            received += 1  # one publisher, one link: zenoh calls this on one thread at a time
            if received == burst:
                done = RunFinished(0.0, True, (), f"received {received}")
                bus.publish(DONE, Envelope(DONE, "echo", received, 0.0, done))

        bus.subscribe(PING, pong)
        bus.subscribe(BURST, count)
        bus.subscribe(STOP, lambda _: stop.set())
        bus.serve(ECHO, lambda e: Envelope(ECHO, "echo", e.seq, e.t_s, e.payload))
        bus.wait_for_peers(timeout_s=SETUP_TIMEOUT_S)
        bus.wait_for_subscribers(PONG, timeout_s=SETUP_TIMEOUT_S)
        bus.wait_for_subscribers(DONE, timeout_s=SETUP_TIMEOUT_S)
        bus.announce("echo")
        stop.wait(timeout=600.0)
        bus.check()


def stats_us(samples: list[float]) -> str:
    ordered = sorted(samples)
    p99 = ordered[min(len(ordered) - 1, int(0.99 * len(ordered)))]
    return f"median {statistics.median(ordered) * 1e6:8.1f} us   p99 {p99 * 1e6:8.1f} us"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--round-trips", type=int, default=2000)
    parser.add_argument("--burst", type=int, default=50_000)
    options = parser.parse_args()

    port = free_port()
    config = TransportConfig(listen=(f"tcp/127.0.0.1:{port}",))
    with ZenohTransport(config, SITE, ROBOT, name="bench") as bus:
        pongs, done = InboxQueue(), InboxQueue()
        bus.subscribe(PONG, pongs)
        bus.subscribe(DONE, done)
        alive = threading.Event()
        bus.watch_liveliness(lambda agent, up: alive.set() if agent == "echo" and up else None)
        echo = multiprocessing.get_context("spawn").Process(
            target=echo_process, args=(port, options.burst), daemon=True
        )
        echo.start()
        try:
            if not alive.wait(SETUP_TIMEOUT_S):
                raise SystemExit("the echo process did not come up")
            for topic in (PING, BURST, STOP):
                bus.wait_for_subscribers(topic, timeout_s=SETUP_TIMEOUT_S)
            bus.wait_for_server(ECHO, timeout_s=SETUP_TIMEOUT_S)
            run(bus, pongs, done, options.round_trips, options.burst)
            bus.publish(STOP, replace(typical_envelope(0), topic=STOP))
        finally:
            echo.join(timeout=SETUP_TIMEOUT_S)
            if echo.is_alive():
                echo.terminate()
        bus.check()
        print(f"rejected messages: {bus.rejected}; handler failures: {bus.handler_failures}")


def run(bus: ZenohTransport, pongs: InboxQueue, done: InboxQueue, trips: int, burst: int) -> None:
    size = len(encode(typical_envelope(0)))
    print(f"zenoh loopback, two processes, peer mode, tcp; envelope {size} bytes encoded")
    envelope = typical_envelope(0)
    start = time.perf_counter()
    for _ in range(trips):
        decode(encode(envelope))
    codec_s = (time.perf_counter() - start) / trips
    print(f"encode + decode alone    {codec_s * 1e6:8.1f} us per message (no transport)")

    samples = []
    for seq in range(WARMUP + trips):
        envelope = typical_envelope(seq)
        start = time.perf_counter()
        bus.publish(PING, envelope)
        reply = pongs.get(timeout_s=SETUP_TIMEOUT_S)
        elapsed = time.perf_counter() - start
        if reply.seq != seq:
            raise SystemExit(f"pong {reply.seq} for ping {seq}")
        if seq >= WARMUP:
            samples.append(elapsed)
    print(f"pub/sub round trip       {stats_us(samples)}   ({trips} trips)")

    samples = []
    for seq in range(WARMUP + trips):
        envelope = replace(typical_envelope(seq), topic=ECHO)
        start = time.perf_counter()
        reply = bus.request(ECHO, envelope, timeout_s=SETUP_TIMEOUT_S)
        elapsed = time.perf_counter() - start
        if reply.seq != seq:
            raise SystemExit(f"reply {reply.seq} for request {seq}")
        if seq >= WARMUP:
            samples.append(elapsed)
    print(f"request/reply round trip {stats_us(samples)}   ({trips} trips)")

    envelopes = [replace(typical_envelope(seq), topic=BURST) for seq in range(burst)]
    start = time.perf_counter()
    for envelope in envelopes:
        bus.publish(BURST, envelope)
    published_s = time.perf_counter() - start
    finished = done.get(timeout_s=max(SETUP_TIMEOUT_S, 0.01 * burst))
    received_s = time.perf_counter() - start
    print(
        f"one way                  {burst / received_s:10,.0f} messages/s received "
        f"({burst / published_s:,.0f}/s published; {finished.seq} of {burst} arrived)"
    )


if __name__ == "__main__":
    main()
