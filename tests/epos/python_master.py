#!/usr/bin/python3
"""tests/epos/python_master.py: a third-party CANopen master (python-can 4.1, Debian's) against
`epos-sim` on the software bus: boot-ups of nodes 1-3, expedited and segmented SDO uploads, an
SDO download read back, the identity (1018:01 maxon), 1010 "save" keeping a value across an NMT
reset node (a wrong signature refused with 0x08000020), PDO reconfiguration in pre-operational,
NMT start, SYNC -> one TPDO per drive, an enable over RPDO1 and the statusword it gives, a mapping
change refused in operational, and a clean stop on SIGINT.
Usage: python_master.py EPOS_SIM
"""
import signal
import struct
import subprocess
import sys
import time

import can

GROUP, PORT = "239.74.163.77", 43177
NODES = (1, 2, 3)


def fail(msg):
    print(f"python_master: {msg}")
    sys.exit(1)


class Master:
    def __init__(self):
        self.bus = can.Bus(interface="udp_multicast", channel=GROUP, port=PORT, hop_limit=0)

    def send(self, cob, data):
        self.bus.send(can.Message(arbitration_id=cob, data=bytes(data), is_extended_id=False))

    def wait(self, pred, what, timeout=5.0):
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            m = self.bus.recv(0.2)
            if m is not None and pred(m):
                return m
        fail(f"timeout waiting for {what}")

    def sdo(self, node, req):
        self.send(0x600 + node, req)
        return bytes(self.wait(lambda m: m.arbitration_id == 0x580 + node, f"SDO reply of {node}").data)

    def upload(self, node, index, sub):
        r = self.sdo(node, [0x40, index & 0xFF, index >> 8, sub, 0, 0, 0, 0])
        if r[0] == 0x80:
            fail(f"upload {index:04X}:{sub} of node {node} aborted {struct.unpack('<I', r[4:])[0]:08X}")
        if r[0] & 0x02:  # expedited
            n = 4 - ((r[0] >> 2) & 3)
            return r[4:4 + n]
        size, data, toggle = struct.unpack("<I", r[4:])[0], b"", 0
        while True:
            s = self.sdo(node, [0x60 | toggle, 0, 0, 0, 0, 0, 0, 0])
            data += s[1:8 - ((s[0] >> 1) & 7)]
            toggle ^= 0x10
            if s[0] & 1:
                break
        if len(data) != size:
            fail(f"segmented upload gave {len(data)} bytes, announced {size}")
        return data

    def download(self, node, index, sub, value, size):
        cmd = 0x23 | ((4 - size) << 2)
        r = self.sdo(node, [cmd, index & 0xFF, index >> 8, sub] + list(value.to_bytes(4, "little", signed=value < 0)))
        return 0 if r[0] == 0x60 else struct.unpack("<I", r[4:])[0]


def main():
    master = Master()
    sim = subprocess.Popen([sys.argv[1], "--bus", f"udp:{GROUP}:{PORT}", "--nodes", "1,2,3"],
                           stderr=subprocess.PIPE, text=True)
    try:
        booted = set()
        while booted != set(NODES):
            m = master.wait(lambda m: 0x701 <= m.arbitration_id <= 0x703 and bytes(m.data) == b"\0", "boot-up")
            booted.add(m.arbitration_id - 0x700)
        for n in NODES:
            if int.from_bytes(master.upload(n, 0x1000, 0), "little") != 0x00020192:
                fail("device type")
            if master.upload(n, 0x1008, 0) != b"EPOS4":
                fail("device name")
            if master.download(n, 0x6060, 0, 10, 1) != 0 or master.upload(n, 0x6061, 0) != b"\x0a":
                fail("modes of operation")
            if master.download(n, 0x1800, 2, 1, 1) != 0:
                fail("TPDO1 transmission type")
            if master.download(n, 0x1006, 0, 1000, 4) != 0x06020000:
                fail("1006 must be absent")
        if int.from_bytes(master.upload(1, 0x1018, 1), "little") != 0x000000FB:
            fail("vendor id")
        if master.download(1, 0x1010, 1, 0x12345678, 4) != 0x08000020:
            fail("1010:01 must refuse a value other than 'save' with 0x08000020")
        if master.download(1, 0x1010, 1, int.from_bytes(b"save", "little"), 4) != 0:
            fail("1010:01 'save'")
        master.send(0x000, [0x81, 0x01])  # reset node 1: defaults, then what was saved
        master.wait(lambda m: m.arbitration_id == 0x701 and bytes(m.data) == b"\0", "boot-up after reset")
        if master.upload(1, 0x6060, 0) != b"\x0a":
            fail("6060 = 10 not kept across the reset after 'save'")
        master.send(0x000, [0x01, 0x00])
        time.sleep(0.05)
        master.send(0x080, [])
        seen = {}
        while len(seen) < 3:
            m = master.wait(lambda m: 0x181 <= m.arbitration_id <= 0x183, "TPDO1 after SYNC")
            seen[m.arbitration_id] = struct.unpack("<H", bytes(m.data))[0]
        if any(sw != 0x0240 for sw in seen.values()):
            fail(f"statuswords after start {seen}")
        if master.download(1, 0x1600, 0, 0, 1) != 0x08000022:
            fail("mapping change in operational must abort 0x08000022")
        master.send(0x201, [0x06, 0x00])
        master.send(0x201, [0x0F, 0x00])
        time.sleep(0.05)
        sw = int.from_bytes(master.upload(1, 0x6041, 0), "little")
        if sw != 0x1237:
            fail(f"statusword after enable {sw:04X}, expected 1237")
        sim.send_signal(signal.SIGINT)
        _, err = sim.communicate(timeout=5)
        if sim.returncode != 0 or "stopped after" not in err:
            fail(f"epos-sim exit {sim.returncode}: {err.strip()}")
        print("python_master: 3 drives configured, started and enabled over python-can: OK")
    finally:
        if sim.poll() is None:
            sim.kill()


if __name__ == "__main__":
    main()
