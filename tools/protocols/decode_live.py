#!/usr/bin/env python3
"""Decode robosoc's live UDP output with Google's protobuf package and the public definitions.

Runs `robosoc match --ssl-out` and `robosoc sim serve --fira --vssref` (built-in teams, unpaced)
against sockets of this script, and parses every datagram with classes protoc generated from
proto/ssl, proto/fira and proto/vssref (the same definitions SSL-Vision, FIRASim and VSSReferee
publish): SSL_WrapperPacket, fira_message.sim_to_ref.Environment and VSSRef_Command. Exits 1
if anything fails to parse or looks wrong.

    python3 tools/protocols/decode_live.py --robosoc target/release/robosoc
"""
import argparse
import os
import socket
import subprocess
import sys

sys.path.insert(0, os.path.dirname(__file__))
import golden  # noqa: E402  (compiles the protos with grpcio-tools)


def listen():
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    s.settimeout(10.0)
    return s, "127.0.0.1:%d" % s.getsockname()[1]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--robosoc", default="target/release/robosoc")
    a = ap.parse_args()
    pb = golden.compile_protos()
    ok = True

    # SSL-Vision: 2 s of match = 120 detection frames, geometry at frames 0 and 60.
    s, addr = listen()
    p = subprocess.Popen([a.robosoc, "match", "--duration", "2", "--seed", "3", "--ssl-out", addr,
                          "--json"], stdout=subprocess.DEVNULL)
    frames, geometry = [], 0
    while len(frames) < 120:
        data, _ = s.recvfrom(65536)
        w = pb["messages_robocup_ssl_wrapper"].SSL_WrapperPacket()
        w.ParseFromString(data)
        if w.HasField("geometry"):
            geometry += 1
            assert w.geometry.field.field_length == 1500, w.geometry.field
        frames.append(w.detection)
    p.wait()
    nums = [f.frame_number for f in frames]
    blue = sum(len(f.robots_blue) for f in frames) / len(frames)
    yellow = sum(len(f.robots_yellow) for f in frames) / len(frames)
    print("SSL-Vision: %d detection frames (%d..%d), %d geometry packets, %.2f blue and %.2f yellow robots, "
          "%.2f balls per frame" % (len(frames), nums[0], nums[-1], geometry, blue, yellow,
                                    sum(len(f.balls) for f in frames) / len(frames)))
    ok &= nums == list(range(nums[0], nums[0] + 120)) and geometry == 2 and blue == 3 and yellow == 3

    # FIRASim Environment and VSSRef commands from the simulator server.
    s, vaddr = listen()
    r, raddr = listen()
    r.settimeout(0.2)
    p = subprocess.Popen([a.robosoc, "sim", "serve", "--fira", "--fast", "--blue", "chaser", "--yellow",
                          "chaser", "--duration", "5", "--vision-addr", vaddr, "--command-addr",
                          "127.0.0.1:0", "--vssref", raddr, "--placement-addr", "127.0.0.1:0", "--json"],
                         stdout=subprocess.DEVNULL)
    # Environment.step is FIRASim's simulated time in milliseconds, +16 per packet at 62.5 Hz.
    steps, last, stamps = 0, None, []
    s.settimeout(5.0)
    try:
        while True:
            data, _ = s.recvfrom(65536)
            e = pb["packet"].Environment()
            e.ParseFromString(data)
            steps += 1
            last = e
            stamps.append(e.step)
            if steps >= 300:
                break
    except socket.timeout:
        pass
    p.wait()
    fouls = []
    try:
        while True:
            data, _ = r.recvfrom(65536)
            c = pb["vssref_command"].VSSRef_Command()
            c.ParseFromString(data)
            fouls.append(pb["vssref_common"].Foul.Name(c.foul))
    except socket.timeout:
        pass
    print("FIRASim: %d Environment packets up to step %d ms, field %.2f x %.2f m, %d + %d robots; "
          "VSSRef: %s" % (steps, last.step if last else -1, last.field.length if last else 0,
                          last.field.width if last else 0, len(last.frame.robots_blue) if last else 0,
                          len(last.frame.robots_yellow) if last else 0, ", ".join(fouls)))
    ok &= last is not None and steps == 300 and abs(last.field.length - 1.5) < 1e-9
    # --fast outruns this reader, so the kernel drops datagrams: steps rise by multiples of 16.
    ok &= all(b > a and (b - a) % 16 == 0 for a, b in zip(stamps, stamps[1:]))
    ok &= "KICKOFF" in fouls and "GAME_ON" in fouls
    if not ok:
        print("decode_live: FAILED")
        return 1
    print("decode_live: every datagram parsed with the public definitions")
    return 0


if __name__ == "__main__":
    sys.exit(main())
