#!/usr/bin/env python3
"""Replays the hostile-input corpus of issue 16 against the release binary.

Usage: python3 scripts/hostile_corpus.py [--binary target/release/inhand] [--mutations N]

Every case runs the binary with a time limit and is judged on what a user would see:
  - no crash (a signal, an abort, a panic message) and no hang (the time limit);
  - exit 0 with no NaN/inf in stdout, or exit 2 with exactly one error line on stderr that
    names the file or flag it is about;
  - the input files are byte-for-byte unchanged afterwards.
The cases are the reproductions of the issue (deep XML, huge particle counts under a memory
limit, concave and folded meshes, a huge joint axis, bad configs, absurd flags, a huge
crosscheck count, unwritable outputs, special files, ...) and N seeded byte-level mutations
(flips, truncations, insertions) of the bundled and third-party models through `inspect`.
Ends with 'N passed, N failed'; exit status 1 when any case failed.
"""

import argparse
import hashlib
import math
import os
import random
import re
import resource
import shutil
import struct
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
HAND = os.path.join(ROOT, "assets/hands/inhand_hand/inhand_hand.urdf")
BOTTLE = os.path.join(ROOT, "assets/objects/bottle.obj")
BOX = os.path.join(ROOT, "assets/objects/box.obj")
NON_FINITE = re.compile(r"\b(NaN|nan|inf|-inf|null)\b")


class Case:
    def __init__(self, name, args, expect, needles=(), timeout=60, memory=None, inputs=()):
        self.name = name
        self.args = args
        self.expect = expect  # 0, 2, or "any" (0 or 2)
        self.needles = needles
        self.timeout = timeout
        self.memory = memory
        self.inputs = inputs


def digest(paths):
    out = {}
    for p in paths:
        if os.path.isfile(p):
            with open(p, "rb") as f:
                out[p] = hashlib.sha256(f.read()).hexdigest()
    return out


def run(binary, case):
    def limit():
        if case.memory:
            resource.setrlimit(resource.RLIMIT_AS, (case.memory, case.memory))

    before = digest(case.inputs)
    start = time.time()
    try:
        p = subprocess.run(
            [binary] + case.args,
            capture_output=True,
            text=True,
            timeout=case.timeout,
            preexec_fn=limit,
            cwd=ROOT,
        )
    except subprocess.TimeoutExpired:
        return False, f"hang: no answer in {case.timeout} s"
    seconds = time.time() - start
    problems = []
    if p.returncode < 0 or p.returncode not in (0, 1, 2):
        problems.append(f"crash: exit {p.returncode}")
    if "panicked" in p.stderr or "memory allocation" in p.stderr:
        problems.append("panic or abort message")
    if case.expect != "any" and p.returncode != case.expect:
        problems.append(f"exit {p.returncode}, expected {case.expect}")
    if p.returncode == 0 and NON_FINITE.search(p.stdout) and "--json" not in case.args:
        problems.append("NaN/inf in the output of a successful run")
    if p.returncode == 0 and "--json" in case.args and re.search(r"\b(NaN|inf)\b", p.stdout):
        problems.append("NaN/inf in the JSON of a successful run")
    if p.returncode == 2:
        lines = [l for l in p.stderr.strip().splitlines() if l.strip()]
        if len(lines) != 1:
            problems.append(f"{len(lines)} error lines")
    text = p.stderr if p.returncode else p.stdout
    for needle in case.needles:
        if needle not in text:
            problems.append(f"'{needle}' not in: {text.strip()[:300]}")
    if digest(case.inputs) != before:
        problems.append("an input file was altered")
    detail = f"exit {p.returncode} in {seconds:.1f} s: {(p.stderr or p.stdout).strip()[:160]}"
    return not problems, "; ".join(problems) if problems else detail


def write(path, data):
    with open(path, "wb" if isinstance(data, bytes) else "w") as f:
        f.write(data)
    return path


def star_prism(points=5, height=0.02):
    poly = []
    for k in range(2 * points):
        r = 0.04 if k % 2 == 0 else 0.015
        a = k * 2 * math.pi / (2 * points)
        poly.append((r * math.cos(a), r * math.sin(a)))
    n = len(poly)
    s = "".join(f"v {x:.6f} {y:.6f} 0\n" for x, y in poly)
    s += "".join(f"v {x:.6f} {y:.6f} {height}\n" for x, y in poly)
    s += "f " + " ".join(str(n + k + 1) for k in range(n)) + "\n"
    s += "f " + " ".join(str(k + 1) for k in reversed(range(n))) + "\n"
    for k in range(n):
        j = (k + 1) % n
        s += f"f {k + 1} {j + 1} {n + j + 1} {n + k + 1}\n"
    return s


def cases(tmp):
    c = []
    j = lambda name: os.path.join(tmp, name)
    inspect = lambda obj: ["inspect", "--hand", HAND, "--object", obj]

    # 1. deep XML
    deep = write(j("d.urdf"), '<robot name="r"><link name="a"/>' + "<x>" * 20000 + "</x>" * 20000 + "</robot>")
    c.append(Case("deep URDF (20,000 levels)", ["inspect", "--hand", deep], 2, ["d.urdf", "deep"], inputs=[deep]))
    # 2. particles vs memory (3 GiB address space)
    c.append(Case("10M particles under a 3 GiB limit", ["simulate", "--seconds", "1", "--particles", "10000000"], 2,
                  ["particles", "memory"], timeout=300, memory=3 << 30))
    # 3. concave, folded and overlapping meshes
    star = write(j("star.obj"), star_prism())
    c.append(Case("star prism crosscheck (0 mismatches)", ["crosscheck", "--hand", HAND, "--object", star, "--pairs", "20000"], 0,
                  ["PASS"], timeout=300, inputs=[star]))
    # A cube whose corner (0.02, 0.02, 0.02) is pushed through the opposite faces.
    folded = write(j("folded.obj"), "v 0 0 0\nv 0.02 0 0\nv 0.02 0.02 0\nv 0 0.02 0\nv 0 0 0.02\nv 0.02 0 0.02\nv -0.005 0.01 0.012\nv 0 0.02 0.02\n"
                   "f 1 3 2\nf 1 4 3\nf 5 6 7\nf 5 7 8\nf 1 2 6\nf 1 6 5\nf 2 3 7\nf 2 7 6\nf 3 4 8\nf 3 8 7\nf 4 1 5\nf 4 5 8\n")
    c.append(Case("folded cube", ["simulate", "--object", folded, "--seconds", "1"], 2, ["folded.obj", "intersects itself"], inputs=[folded]))
    c.append(Case("folded cube inspected", inspect(folded), 0, ["self-intersection triangles"], inputs=[folded]))
    two = "".join(f"v {x * 0.02 + o} {y * 0.02 + o} {z * 0.02 + o}\n" for o in (0.0, 0.01) for x, y, z in
                  [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)])
    for o in (0, 8):
        two += "".join(f"f {a + o} {b + o} {c_ + o}\n" for a, b, c_ in
                       [(1, 3, 2), (1, 4, 3), (5, 6, 7), (5, 7, 8), (1, 2, 6), (1, 6, 5), (2, 3, 7), (2, 7, 6), (3, 4, 8), (3, 8, 7), (4, 1, 5), (4, 5, 8)])
    overlap = write(j("two_cubes.obj"), two)
    c.append(Case("two overlapping cubes", ["crosscheck", "--hand", HAND, "--object", overlap, "--pairs", "1000"], 2, ["two_cubes.obj", "intersects itself"], inputs=[overlap]))
    nonplanar = write(j("bent.obj"), "v 0 0 0\nv 0.01 0 0\nv 0.01 0.01 0.003\nv 0 0.01 0\nf 1 2 3 4\n")
    c.append(Case("non-planar quad", inspect(nonplanar), 2, ["bent.obj:5"], inputs=[nonplanar]))
    # 4. huge axis
    axis = write(j("axis.urdf"), '<robot name="r"><link name="a"/><link name="b"/><joint name="j" type="revolute">'
                 '<parent link="a"/><child link="b"/><axis xyz="0 -1e20 0"/><limit lower="-1" upper="1"/></joint></robot>')
    c.append(Case("axis 0 -1e20 0", ["inspect", "--hand", axis, "--json"], 0, inputs=[axis]))
    # 5. configs
    for name, text, needle in [
        ("rotation_1e30.json", '{"process_noise": {"position_m": 0.0005, "rotation_rad": 1e30, "scaling": "PerStep"}}', "process_noise"),
        ("misspelt.json", '{"procss_noise": {}}', "procss_noise"),
        ("nested.json", '{"grasp": {"tangental_weight": 0.5}}', "tangental_weight"),
        ("refine.json", '{"grasp": {"refine_iterations": 4000000000}}', "refine_iterations"),
        ("inflation.json", '{"recovery_inflation": 1e30}', "recovery_inflation"),
    ]:
        path = write(j(name), text)
        c.append(Case(f"config {name}", ["simulate", "--tracker-config", path], 2, [name, needle], inputs=[path]))
    # 7. absurd flags
    for flag, value in [("--init-error-mm", "1e30"), ("--slide-mm", "1e30"), ("--lift-mm", "1e30"),
                        ("--tilt-deg", "1e30"), ("--joint-bias-deg", "1e30"), ("--rate", "1e30"),
                        ("--yaw-deg", "-1e30"), ("--tactile-threshold-mm", "1e30")]:
        c.append(Case(f"{flag} {value}", ["simulate", flag, value], 2, [flag]))
    mimic = write(j("mimic.urdf"), '<robot name="r"><link name="l0"/><link name="l1"/><link name="l2"/><link name="l3"/>'
                  '<joint name="j1" type="revolute"><parent link="l0"/><child link="l1"/><limit lower="-1" upper="1"/></joint>'
                  '<joint name="j2" type="continuous"><parent link="l1"/><child link="l2"/><mimic joint="j1" multiplier="90"/></joint>'
                  '<joint name="j3" type="continuous"><parent link="l2"/><child link="l3"/><mimic joint="j2" multiplier="90"/></joint></robot>')
    c.append(Case("chained mimic multipliers", ["inspect", "--hand", mimic], 2, ["mimic.urdf", "mimic chain"], inputs=[mimic]))
    # 8. crosscheck count
    c.append(Case("crosscheck --pairs u64::MAX", ["crosscheck", "--hand", HAND, "--object", BOX, "--pairs", "18446744073709551615"], 2, ["--pairs"]))
    # 9. outputs
    c.append(Case("--trajectory in a missing folder", ["simulate", "--trajectory", "/nonexistent/t.jsonl"], 2, ["/nonexistent/t.jsonl", "cannot write"], timeout=10))
    c.append(Case("--plot x.svg", ["simulate", "--plot", j("x.svg")], 2, ["--plot", ".png"], timeout=10))
    c.append(Case("--dump in a missing folder", ["crosscheck", "--hand", HAND, "--object", BOX, "--dump", "/nonexistent/d.jsonl"], 2, ["cannot write"], timeout=30))
    # 10. special files
    zero = j("zero.obj")
    os.symlink("/dev/zero", zero)
    c.append(Case("object -> /dev/zero", inspect(zero), 2, ["zero.obj", "not a regular file"], timeout=10))
    fifo = j("fifo.obj")
    os.mkfifo(fifo)
    c.append(Case("object is a FIFO", inspect(fifo), 2, ["fifo.obj", "FIFO"], timeout=10))
    folder = j("folder.obj")
    os.mkdir(folder)
    c.append(Case("object is a directory", inspect(folder), 2, ["folder.obj", "directory"], timeout=10))
    c.append(Case("hand is a directory", ["inspect", "--hand", tmp], 2, ["directory"], timeout=10))
    # Also: a 100k-vertex polygon, a truncated URDF, 0 triangles, 10 km away, bad faces
    big = "".join(f"v {math.cos(k * 2 * math.pi / 100000) * 0.05:.7f} {math.sin(k * 2 * math.pi / 100000) * 0.05:.7f} 0\n" for k in range(100000))
    big += "f " + " ".join(str(k + 1) for k in range(100000)) + "\n"
    cap = write(j("cap.obj"), big)
    c.append(Case("100k-vertex polygon", inspect(cap), 2, ["cap.obj:100001"], timeout=20, inputs=[cap]))
    trunc = write(j("trunc.urdf"), '<?xml version="1.0"?>\n<robot name="r">\n  <link name="a">\n    <visual>\n')
    c.append(Case("truncated URDF", ["inspect", "--hand", trunc], 2, ["trunc.urdf:4"], inputs=[trunc]))
    empty = write(j("collapsed.obj"), "v 0 0 0\nv 0 0 0\nv 0 0 0\nf 1 2 3\n")
    c.append(Case("0 triangles after welding", inspect(empty), 0, ["closed: NO"], inputs=[empty]))
    with open(BOTTLE) as f:
        far_text = "".join(
            (f"v {float(l.split()[1]) + 10000.0} {l.split()[2]} {l.split()[3]}\n" if l.startswith("v ") else l) for l in f)
    far = write(j("far.obj"), far_text)
    c.append(Case("bottle 10 km from its origin", inspect(far), 2, ["far.obj", "beyond"], inputs=[far]))
    badface = write(j("badface.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//x 3//1\n")
    c.append(Case("malformed face reference", inspect(badface), 2, ["badface.obj:5"], inputs=[badface]))
    stl = write(j("lies.stl"), b"\0" * 80 + struct.pack("<I", 0xFFFFFFFF) + b"\0" * 50)
    c.append(Case("binary STL whose count lies", inspect(stl), 2, ["lies.stl"], inputs=[stl]))
    return c


def mutations(tmp, count, seed):
    rng = random.Random(seed)
    sources = [BOTTLE, BOX, os.path.join(ROOT, "assets/third_party/ycb/mustard_bottle.obj"),
               os.path.join(ROOT, "assets/hands/inhand_hand/meshes/palm.obj")]
    stls = []
    for base, _, files in os.walk(os.path.join(ROOT, "assets/third_party/allegro_hand")):
        stls += [os.path.join(base, f) for f in files if f.lower().endswith(".stl")]
    sources += sorted(stls)[:2]
    out = []
    for k in range(count):
        src = rng.choice(sources)
        with open(src, "rb") as f:
            data = bytearray(f.read())
        kind = rng.choice(["flip", "truncate", "insert", "digits"])
        if kind == "flip":
            for _ in range(rng.randint(1, 20)):
                data[rng.randrange(len(data))] ^= 1 << rng.randrange(8)
        elif kind == "truncate":
            data = data[: rng.randrange(len(data))]
        elif kind == "insert":
            at = rng.randrange(len(data))
            data[at:at] = rng.choice([b"\nf 1 2 3 4 5\n", b"\nv 1e38 1e38 1e38\n", b"\x00\xff", b"\nf -1 -2 -999999\n"])
        else:
            text = data.decode("latin-1")
            text = re.sub(r"\d+\.\d+", lambda m: rng.choice([m.group(0), "1e30", "-0.0", "nan", "123456789.0"]), text, count=50)
            data = bytearray(text.encode("latin-1"))
        ext = os.path.splitext(src)[1]
        path = write(os.path.join(tmp, f"mutant_{k}{ext}"), bytes(data))
        out.append(Case(f"mutant {k} ({kind} of {os.path.basename(src)})",
                        ["inspect", "--hand", HAND, "--object", path], "any", [], timeout=60, inputs=[path]))
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--binary", default=os.path.join(ROOT, "target/release/inhand"))
    parser.add_argument("--mutations", type=int, default=40)
    parser.add_argument("--seed", type=int, default=16)
    args = parser.parse_args()
    tmp = tempfile.mkdtemp(prefix="inhand_corpus_")
    try:
        all_cases = cases(tmp) + mutations(tmp, args.mutations, args.seed)
        passed = failed = 0
        for case in all_cases:
            ok, detail = run(args.binary, case)
            passed += ok
            failed += not ok
            print(f"{'ok  ' if ok else 'FAIL'} {case.name}: {detail}", flush=True)
        print(f"{passed} passed, {failed} failed")
        return 1 if failed else 0
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
