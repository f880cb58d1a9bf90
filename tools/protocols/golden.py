#!/usr/bin/env python3
"""Golden bytes for robosoc's ecosystem protocols, made with Google's protobuf package.

Compiles our .proto files (proto/ssl, proto/fira, proto/vssref) with grpcio-tools' bundled
protoc, builds one message of each kind we encode with fixed values, and writes the serialised
bytes to crates/league/tests/golden/NAME.bin. The Rust tests (crates/league/tests/golden.rs) build
the same messages with robosoc's encoders and compare byte for byte, and decode these files.

    pip install grpcio-tools protobuf
    python3 tools/protocols/golden.py           # rewrite the golden files
    python3 tools/protocols/golden.py --check   # exit 1 if a file differs (CI)
    python3 tools/protocols/golden.py --decode ssl FILE   # print a datagram with the public definitions

Values are chosen so that robosoc's SI → wire conversions (m → mm in f32, rim m/s → wheel
rad/s, rad → degrees) give exactly what is written here.
"""
import argparse
import importlib
import math
import os
import sys
import tempfile

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
GOLDEN = os.path.join(ROOT, "crates", "league", "tests", "golden")


def compile_protos():
    from grpc_tools import protoc

    out = tempfile.mkdtemp(prefix="robosoc-protos-")
    files = [
        "ssl/messages_robocup_ssl_detection.proto",
        "ssl/messages_robocup_ssl_geometry.proto",
        "ssl/messages_robocup_ssl_wrapper.proto",
        "fira/common.proto",
        "fira/command.proto",
        "fira/replacement.proto",
        "fira/packet.proto",
        "vssref/vssref_common.proto",
        "vssref/vssref_command.proto",
        "vssref/vssref_placement.proto",
    ]
    args = ["protoc"]
    for d in ("ssl", "fira", "vssref"):
        args.append("-I" + os.path.join(ROOT, "proto", d))
    args.append("--python_out=" + out)
    args += [os.path.join(ROOT, "proto", f) for f in files]
    if protoc.main(args) != 0:
        sys.exit("protoc failed")
    sys.path.insert(0, out)
    return {
        m: importlib.import_module(m + "_pb2")
        for m in [
            "messages_robocup_ssl_wrapper",
            "messages_robocup_ssl_detection",
            "messages_robocup_ssl_geometry",
            "common",
            "command",
            "replacement",
            "packet",
            "vssref_common",
            "vssref_command",
            "vssref_placement",
        ]
    }


def messages(pb):
    w = pb["messages_robocup_ssl_wrapper"]
    out = {}

    # Detection: robosoc's DetectionFrame converted by ssl::detection_to_ssl.
    p = w.SSL_WrapperPacket()
    d = p.detection
    d.frame_number = 42
    d.t_capture = 1.5
    d.t_sent = 1.5125
    d.camera_id = 1
    b = d.balls.add()
    b.confidence = 0.875
    b.area = 37
    b.x = 123.5
    b.y = -456.25
    b.z = 21.5
    b.pixel_x = 320.5
    b.pixel_y = 240.25
    r = d.robots_yellow.add()
    r.confidence = 1.0
    r.robot_id = 0
    r.x = -300.0
    r.y = 200.0
    r.orientation = 1.25
    r.pixel_x = 100.0
    r.pixel_y = 120.0
    r.height = 75.0
    r = d.robots_blue.add()
    r.confidence = 0.75
    r.robot_id = 2
    r.x = 10.0
    r.y = 20.0
    r.orientation = -3.0
    r.pixel_x = 1.0
    r.pixel_y = 2.0
    r.height = 75.0
    r = d.robots_blue.add()  # an unidentified robot without heading
    r.confidence = 0.5
    r.x = 5.0
    r.y = 6.0
    r.pixel_x = 7.0
    r.pixel_y = 8.0
    r.height = 0.0
    out["ssl_detection"] = p

    # Geometry: field size, one line, one arc, one camera.
    p = w.SSL_WrapperPacket()
    f = p.geometry.field
    f.field_length = 1500
    f.field_width = 1300
    f.goal_width = 400
    f.goal_depth = 100
    f.boundary_width = 25
    ln = f.field_lines.add()
    ln.name = "HalfwayLine"
    ln.p1.x = 0.0
    ln.p1.y = -650.0
    ln.p2.x = 0.0
    ln.p2.y = 650.0
    ln.thickness = 5.0
    a = f.field_arcs.add()
    a.name = "CenterCircle"
    a.center.x = 0.0
    a.center.y = 0.0
    a.radius = 200.0
    a.a1 = 0.0
    a.a2 = 6.25
    a.thickness = 5.0
    c = p.geometry.calib.add()
    c.camera_id = 1
    c.focal_length = 500.0
    c.principal_point_x = 319.5
    c.principal_point_y = 239.5
    c.distortion = 0.0
    c.q0 = 1.0
    c.q1 = 0.0
    c.q2 = 0.0
    c.q3 = 0.0
    c.tx = -375.0
    c.ty = 0.0
    c.tz = 2000.0
    c.derived_camera_world_tx = 375.0
    c.derived_camera_world_ty = 0.0
    c.derived_camera_world_tz = 2000.0
    out["ssl_geometry"] = p

    # FIRASim Environment from robosoc's world (home = blue).
    pk = pb["packet"]
    e = pk.Environment()
    # step is FIRASim's simulated time in ms: 7 steps of 16 ms; z the resting ball's height.
    e.step = 112
    e.frame.ball.x = 0.25
    e.frame.ball.y = -0.125
    e.frame.ball.z = 0.0215
    e.frame.ball.vx = 1.5
    e.frame.ball.vy = -0.5
    r = e.frame.robots_blue.add()
    r.robot_id = 0
    r.x = -0.5
    r.y = 0.0625
    r.orientation = 1.5
    r.vx = 0.25
    r.vy = 0.0
    r.vorientation = -2.0
    r = e.frame.robots_yellow.add()
    r.robot_id = 1
    r.x = 0.375
    r.y = -0.25
    r.orientation = -0.75
    e.field.width = 1.3
    e.field.length = 1.5
    e.field.goal_width = 0.4
    e.field.goal_depth = 0.1
    e.field.center_radius = 0.2
    e.field.penalty_width = 0.7
    e.field.penalty_depth = 0.15
    e.field.penalty_point = 0.375
    e.goals_blue = 2
    e.goals_yellow = 1
    out["fira_environment"] = e

    # FIRASim commands: rim speeds 0.26 and -0.13 m/s, FIRASim's wheel radius 0.02 m.
    p = pk.Packet()
    c = p.cmd.robot_commands.add()
    c.id = 0
    c.yellowteam = True
    c.wheel_left = 0.26 / 0.02
    c.wheel_right = -0.13 / 0.02
    c = p.cmd.robot_commands.add()
    c.id = 2
    c.yellowteam = True
    c.wheel_left = 0.5 / 0.02
    c.wheel_right = 0.5 / 0.02
    out["fira_commands"] = p

    # FIRASim replacement: orientations in degrees.
    p = pk.Packet()
    p.replace.ball.x = 0.1
    p.replace.ball.y = -0.2
    p.replace.ball.vx = 0.0
    p.replace.ball.vy = 0.0
    rr = p.replace.robots.add()
    rr.position.robot_id = 1
    rr.position.x = -0.3
    rr.position.y = 0.2
    rr.position.orientation = 0.5 * (180.0 / math.pi)
    rr.yellowteam = False
    rr.turnon = True
    rr = p.replace.robots.add()
    rr.position.robot_id = 0
    rr.position.x = 0.7
    rr.position.y = 0.0
    rr.position.orientation = -1.0 * (180.0 / math.pi)
    rr.yellowteam = True
    rr.turnon = True
    out["fira_replacement"] = p

    # VSSRef: a free ball for blue in quadrant 3 of the second half, and yellow's placement.
    cm = pb["vssref_command"]
    co = pb["vssref_common"]
    c = cm.VSSRef_Command()
    c.foul = co.FREE_BALL
    c.teamcolor = co.BLUE
    c.foulQuadrant = co.QUADRANT_3
    c.timestamp = 12.5
    c.gameHalf = co.SECOND_HALF
    out["vssref_command"] = c

    pl = pb["vssref_placement"].VSSRef_Placement()
    pl.world.teamColor = co.YELLOW
    for rid, x, y, o in [(0, 0.7, 0.0, 1.5), (1, 0.2, 0.1, -3.0), (2, 0.3, -0.35, 0.0)]:
        r = pl.world.robots.add()
        r.robot_id = rid
        r.x = x
        r.y = y
        # VSSRef placements carry degrees (VSSReferee's convention, passed on to FIRASim).
        r.orientation = o * (180.0 / math.pi)
    out["vssref_placement"] = pl
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--check", action="store_true", help="compare with the committed files")
    ap.add_argument("--decode", nargs=2, metavar=("KIND", "FILE"),
                    help="print FILE decoded as ssl | fira-env | fira-packet | vssref-cmd | vssref-placement")
    a = ap.parse_args()
    pb = compile_protos()
    if a.decode:
        kind, path = a.decode
        cls = {
            "ssl": pb["messages_robocup_ssl_wrapper"].SSL_WrapperPacket,
            "fira-env": pb["packet"].Environment,
            "fira-packet": pb["packet"].Packet,
            "vssref-cmd": pb["vssref_command"].VSSRef_Command,
            "vssref-placement": pb["vssref_placement"].VSSRef_Placement,
        }[kind]
        m = cls()
        m.ParseFromString(open(path, "rb").read())
        print(m)
        return 0
    bad = 0
    for name, msg in messages(pb).items():
        data = msg.SerializeToString()
        path = os.path.join(GOLDEN, name + ".bin")
        if a.check:
            old = open(path, "rb").read() if os.path.exists(path) else None
            if old != data:
                print(f"{name}: differs from {path}")
                bad += 1
            else:
                print(f"{name}: {len(data)} bytes, identical")
        else:
            os.makedirs(GOLDEN, exist_ok=True)
            open(path, "wb").write(data)
            print(f"{name}: {len(data)} bytes written")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
