#!/usr/bin/python3
"""tests/hal/python_can_peer.py: the python-can side of the software-bus interop tests and of
the benchmark. Uses only python-can 4.1's own udp_multicast interface (hop_limit 0), so what
our C++ bus exchanges with it is what python-can tools would see.

  pack FRAME...              print python-can's datagram (hex) for each frame, with the
                             timestamp 1700000000.25: the byte-exact reference
  recv GROUP PORT N          print "ready", then print each of N received frames as
                             "ID EXT RTR DLC DATAHEX" (timeout 10 s: prints "timeout")
  send GROUP PORT FRAME...   print "ready", then send the frames
  echo GROUP PORT N          print "ready", send back N frames with an even id as id + 1
                             (python-can hears its own datagrams: odd ids are its echoes)
  rtt GROUP PORT N           python-can to python-can round trip: start an echo peer thread
                             on a second bus and print median/p99 in microseconds
Frames are written "ID#DATA" / "ID#R[n]" with 3 (standard) or 8 (extended) hex id digits.
"""
import statistics
import sys
import threading
import time

import can
from can.interfaces.udp_multicast.utils import pack_message


def parse(text):
    ident, _, rest = text.partition("#")
    ext = len(ident) == 8
    if rest.startswith("R"):
        dlc = int(rest[1:] or "0")
        return can.Message(arbitration_id=int(ident, 16), is_extended_id=ext,
                           is_remote_frame=True, dlc=dlc, timestamp=1700000000.25)
    data = bytes.fromhex(rest.replace(".", ""))
    return can.Message(arbitration_id=int(ident, 16), is_extended_id=ext, data=data,
                       timestamp=1700000000.25)


def describe(m):
    return "%X %d %d %d %s" % (m.arbitration_id, m.is_extended_id, m.is_remote_frame, m.dlc,
                               bytes(m.data).hex().upper() or "-")


def bus(group, port):
    return can.Bus(interface="udp_multicast", channel=group, port=int(port), hop_limit=0)


def main(argv):
    mode = argv[1]
    if mode == "pack":
        for text in argv[2:]:
            print(pack_message(parse(text)).hex())
        return 0
    group, port = argv[2], argv[3]
    b = bus(group, port)
    try:
        if mode == "recv":
            n = int(argv[4])
            print("ready", flush=True)
            for _ in range(n):
                m = b.recv(10.0)
                if m is None:
                    print("timeout", flush=True)
                    return 1
                print(describe(m), flush=True)
        elif mode == "send":
            print("ready", flush=True)
            time.sleep(0.05)
            for text in argv[4:]:
                b.send(parse(text))
        elif mode == "echo":
            n = int(argv[4])
            print("ready", flush=True)
            echoed = 0
            while echoed < n:
                m = b.recv(10.0)
                if m is None:
                    return 1
                if m.arbitration_id & 1:
                    continue
                m.arbitration_id += 1
                b.send(m)
                echoed += 1
        elif mode == "rtt":
            n = int(argv[4])
            peer = bus(group, port)
            done = threading.Event()
            def echo():
                while not done.is_set():
                    m = peer.recv(0.1)
                    if m is not None and m.arbitration_id == 0x100:
                        m.arbitration_id = 0x101
                        peer.send(m)
            t = threading.Thread(target=echo)
            t.start()
            samples = []
            msg = can.Message(arbitration_id=0x100, data=bytes(8), is_extended_id=False)
            try:
                for _ in range(n):
                    t0 = time.perf_counter()
                    b.send(msg)
                    while True:  # python-can also hears its own datagrams: skip them
                        m = b.recv(2.0)
                        if m is None:
                            print("no echo within 2 s", flush=True)
                            return 1
                        if m.arbitration_id == 0x101:
                            break
                    samples.append((time.perf_counter() - t0) * 1e6)
            finally:
                done.set()
                t.join()
                peer.shutdown()
            samples.sort()
            print("median_us %.1f p99_us %.1f n %d" % (statistics.median(samples),
                                                    samples[int(0.99 * (len(samples) - 1))], len(samples)))
    finally:
        b.shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
