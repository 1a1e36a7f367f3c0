"""A babbling node: random CAN FD frames (any ID but the controller's own two, any FD length) on the
udp_multicast bus at a steady rate, from its own process so the plant stand-in's timing is not its timing,
and at a lower priority (nice 10), as a babbling node is another ECU: on this 2-core VM it would otherwise
take the controller's CPU, and the test would measure the scheduler, not the controller.
Prints {"sent": n, "wall_s": s} when done.

usage: flood.py GROUP PORT RATE_PER_S SECONDS SEED EXCLUDED_ID..."""

import json
import os
import random
import sys
import time

import can

LENGTHS = [0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64]


def main(group, port, rate_per_s, seconds, seed, *excluded):
    os.nice(10)
    rng = random.Random(int(seed))
    ids = [i for i in range(0x800) if i not in {int(x) for x in excluded}]
    rate_per_s, seconds = float(rate_per_s), float(seconds)
    bus = can.Bus(interface="udp_multicast", channel=group, port=int(port), fd=True, receive_own_messages=False)
    sent, t0 = 0, time.monotonic()
    try:
        while True:
            now = time.monotonic() - t0
            while sent < rate_per_s * min(now, seconds):  # catch up after a pause: the rate holds over the run
                n = rng.choice(LENGTHS)
                bus.send(
                    can.Message(
                        arbitration_id=rng.choice(ids),
                        data=bytes(rng.getrandbits(8) for _ in range(n)),
                        is_fd=True,
                        bitrate_switch=True,
                        is_extended_id=False,
                    )
                )
                sent += 1
            if now >= seconds:
                break
            time.sleep(2e-4)
        wall_s = time.monotonic() - t0
    finally:
        bus.shutdown()
    print(json.dumps({"sent": sent, "wall_s": wall_s}))


if __name__ == "__main__":
    main(*sys.argv[1:])
