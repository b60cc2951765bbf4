#!/usr/bin/env python3
"""Generates the seed corpus of every fuzz target into fuzz/corpus/<target>/.

Each seed is written from a structured description (a dict per case below) by an
encoder that mirrors the target's input encoding, documented at the top of
fuzz/fuzz_targets/<target>.rs: change one, change the other. Seeds are named by the
SHA-1 of their bytes, like libFuzzer's own corpus entries, so re-running the script is
idempotent and never duplicates an entry the fuzzer already saved.

Usage:  python3 fuzz/seeds.py [--out DIR] [--list]
"""

import argparse
import hashlib
import math
import struct
import sys
from pathlib import Path

# ---------------------------------------------------------------- primitives


def u8(v):
    return struct.pack("<B", v & 0xFF)


def u16(v):
    return struct.pack("<H", v & 0xFFFF)


def u24(v):
    return struct.pack("<I", v & 0xFFFFFF)[:3]


def f32(v):
    return struct.pack("<f", v)


def f32_bits(bits):
    return struct.pack("<I", bits & 0xFFFFFFFF)


def small(v):
    """The targets' `small` float: i16 / 256. Exact for multiples of 1/256 in ±128."""
    q = int(round(v * 256))
    if not -32768 <= q <= 32767:
        raise ValueError(f"{v} does not fit the small encoding")
    return struct.pack("<h", q)


def flt(v, raw):
    return f32(v) if raw else small(v)


NAN, INF = float("nan"), float("inf")

# ---------------------------------------------------------------- skin

SKIN_FLAGS = {
    "sum_checked": 1 << 0,
    "custom_tolerance": 1 << 1,
    "normals_in": 1 << 2,
    "normals_out": 1 << 3,
    "tangents_in": 1 << 4,
    "tangents_out": 1 << 5,
    "renormalize": 1 << 6,
    "perturb": 1 << 7,
    "raw_joints": 1 << 8,
    "raw_weights": 1 << 9,
    "raw_palette": 1 << 10,
    "raw_vertices": 1 << 11,
    "huge_joint_count": 1 << 12,
    "big_palette": 1 << 13,
    "dqs": 1 << 14,
}
JOINT_TYPES = {"u8": 0, "u16": 1}
WEIGHT_TYPES = {"f32": 0, "unorm8": 1, "unorm16": 2}


def flags_of(table, names):
    out = 0
    for name in names:
        out |= table[name]
    return out


def rotation_z(angle, t=(0.0, 0.0, 0.0)):
    """Rows of [K | t] for a rotation about z, rounded to the small encoding."""
    c, s = math.cos(angle), math.sin(angle)
    q = lambda v: round(v * 256) / 256
    return [[q(c), q(-s), 0.0, t[0]], [q(s), q(c), 0.0, t[1]], [0.0, 0.0, 1.0, t[2]]]


IDENTITY = [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0]]


def even_weights(n, k, wtype):
    """Weights of k slots summing to one per vertex, in the target's weight encoding:
    for f32 without raw_weights a byte b stands for b / 255."""
    full = {"f32": 255, "unorm8": 255, "unorm16": 65535}[wtype]
    planes = []
    for slot in range(k):
        plane = []
        for v in range(n):
            share = full // k + (1 if slot < full % k else 0)
            # Vary per vertex: move one unit between slot 0 and the last slot.
            if k > 1 and v % 3 == 1:
                share += 1 if slot == 0 else (-1 if slot == k - 1 else 0)
            plane.append(share)
        planes.append(plane)
    return planes


def skin_seed(
    *,
    joints="u8",
    weights="f32",
    n=8,
    slots=4,
    flags=(),
    joint_count=16,
    palette_len=16,
    mats=(),
    tolerance=None,
    perturb=None,
    joint_planes=None,
    weight_planes=None,
    raw_weight_values=None,
    planes=None,
):
    fl = flags_of(SKIN_FLAGS, flags)
    if tolerance is not None:
        fl |= SKIN_FLAGS["custom_tolerance"] | SKIN_FLAGS["sum_checked"]
    if perturb is not None:
        fl |= SKIN_FLAGS["perturb"]
    raw_pal = bool(fl & SKIN_FLAGS["raw_palette"])
    raw_vtx = bool(fl & SKIN_FLAGS["raw_vertices"])
    out = bytearray()
    out += u8(JOINT_TYPES[joints] | WEIGHT_TYPES[weights] << 1)
    out += u8(n) + u8(slots) + u16(fl) + u16(joint_count) + u16(palette_len)
    out += u8(len(mats))
    for rows in mats:
        for row in rows:
            for v in row:
                out += flt(v, raw_pal)
    if tolerance is not None:
        out += f32(tolerance)
    if perturb is not None:
        which, longer = perturb
        out += u8(which) + u8(0 if longer else 1)
    # Plane lengths as the target computes them (`Perturb` in skin.rs).
    which, longer = perturb if perturb is not None else (None, False)

    def plen(target, length):
        if which != target:
            return length
        return length + 1 if longer or length == 0 else length - 1

    stream_of = [0, 0, 0, 1, 1, 1, 2, 2, 2, 2]
    jwidth = 2 if joints == "u16" else 1
    jp = joint_planes or [[(v + 3 * k) % max(joint_count, 1) for v in range(n + 1)] for k in range(slots)]
    for k, plane in enumerate(jp):
        for j in plane[: plen(k, n)]:
            out += u16(j) if jwidth == 2 else u8(j)
    weight_slots = slots
    if which == 42:
        weight_slots = slots + 1 if longer or slots == 0 else slots - 1
    if raw_weight_values is not None:
        for k, plane in enumerate(raw_weight_values[:weight_slots]):
            for w in plane[: plen(8 + k, n)]:
                out += f32(w)
    else:
        wp = weight_planes or even_weights(n + 1, weight_slots, weights)
        for k, plane in enumerate(wp[:weight_slots]):
            for w in plane[: plen(8 + k, n)]:
                out += u16(w) if weights == "unorm16" else u8(w)
    vals = planes or [
        [((v * 7 + i * 13) % 41 - 20) / 8 for v in range(n + 1)] for i in range(10)
    ]
    for i, plane in enumerate(vals):
        for v in plane[: plen(36 + stream_of[i], plen(16 + i, n))]:
            out += flt(v, raw_vtx)
    return bytes(out)


def skin_cases():
    all_streams = ["normals_in", "normals_out", "tangents_in", "tangents_out"]
    bend = [IDENTITY, rotation_z(0.5, (1, 0, 0)), rotation_z(-1.25, (0, 2, -1))]
    cases = {}
    # Every joint type × weight type × K = 1…8, with every stream and renormalisation.
    for jt in JOINT_TYPES:
        for wt in WEIGHT_TYPES:
            for k in range(1, 9):
                cases[f"{jt}-{wt}-k{k}"] = dict(
                    joints=jt, weights=wt, slots=k, n=17 + k,
                    flags=["sum_checked", *all_streams] + (["renormalize"] if k % 2 else []),
                    mats=bend,
                )
    # Dual quaternion skinning: every slot count, both joint types, every stream.
    for jt in JOINT_TYPES:
        for k in range(1, 9):
            cases[f"dqs-{jt}-k{k}"] = dict(
                joints=jt, slots=k, n=17 + k,
                flags=["dqs", "sum_checked", *all_streams] + (["renormalize"] if k % 2 else []),
                mats=bend,
            )
    # Vertex counts around the lane widths (1, 4, 8, 16) and their tails.
    for n in [0, 1, 3, 4, 5, 7, 8, 9, 15, 16, 17, 31, 32, 33, 47, 63, 64, 65, 100]:
        cases[f"n{n}"] = dict(n=n, slots=2, flags=["normals_in", "normals_out"], mats=bend)
    # Invalid slot counts (0 and 9), and a slot count mismatch.
    cases["k0"] = dict(slots=0)
    cases["k9"] = dict(slots=9, weights="unorm16")
    cases["slot-mismatch"] = dict(perturb=(42, True))
    # Each length perturbation once.
    for which in range(42):
        cases[f"perturb{which}"] = dict(
            n=9, slots=3, perturb=(which, which % 2 == 0), flags=all_streams, mats=bend
        )
    # Missing inputs for requested outputs.
    cases["missing-normals"] = dict(flags=["normals_out"])
    cases["missing-tangents"] = dict(flags=["normals_in", "normals_out", "tangents_out"])
    # Palette: too short, empty, a big one for u16 joints near the top.
    cases["palette-short"] = dict(joint_count=16, palette_len=15, n=20)
    cases["palette-empty"] = dict(palette_len=0, n=0)
    top = [[65534 - v for v in range(12)], [65000 + v for v in range(12)]]
    cases["u16-big-palette"] = dict(
        joints="u16", weights="unorm16", n=12, slots=2, joint_count=65535,
        palette_len=65535, flags=["big_palette", "raw_joints"], joint_planes=top,
    )
    cases["u16-palette-off-by-one"] = dict(
        joints="u16", n=12, slots=2, joint_count=65536 - 1, palette_len=65000,
        flags=["big_palette", "raw_joints"], joint_planes=top,
    )
    cases["huge-joint-count"] = dict(flags=["huge_joint_count", "raw_joints"], joint_planes=[[255] * 8] * 4, palette_len=256)
    cases["joint-out-of-range"] = dict(joint_count=4, flags=["raw_joints"], joint_planes=[[0, 1, 2, 3, 4, 0, 0, 0]] * 4)
    # Weight validation: sums off, all zero, NaN / inf / negative / subnormal f32.
    cases["sum-off"] = dict(flags=["sum_checked"], weight_planes=[[200] * 8, [0] * 8, [0] * 8, [0] * 8])
    cases["zero-weights"] = dict(flags=["sum_checked"], weight_planes=[[0] * 8] * 4)
    cases["zero-weights-unchecked"] = dict(weight_planes=[[0] * 8] * 4, flags=all_streams + ["renormalize"])
    cases["nan-tolerance"] = dict(tolerance=NAN)
    cases["inf-tolerance"] = dict(tolerance=INF, weights="unorm8")
    specials = [1.0, NAN, INF, -INF, -0.0, 1e-45, -1.0, 3.4e38]
    for i, w in enumerate(specials):
        cases[f"f32-weight-{i}"] = dict(
            n=8, slots=2, flags=["raw_weights", "normals_in", "normals_out"],
            raw_weight_values=[[w] * 8, [0.0] * 8],
        )
    cases["f32-weights-exact"] = dict(
        n=4, slots=2, flags=["raw_weights", "sum_checked"],
        raw_weight_values=[[0.25, 0.5, 1.0, 0.0], [0.75, 0.5, 0.0, 1.0]],
    )
    # Non-finite and extreme palettes and vertices; renormalising zero and huge vectors.
    weird = [[NAN, 0.0, 0.0, INF], [0.0, -INF, 0.0, 1e-45], [0.0, 0.0, 3.4e38, -0.0]]
    cases["weird-palette"] = dict(flags=["raw_palette", *all_streams, "renormalize"], mats=[weird, IDENTITY])
    zero = [[0.0] * 4] * 3
    cases["zero-palette-renormalize"] = dict(flags=["raw_palette", *all_streams, "renormalize"], mats=[zero])
    n = 8
    extreme = [[[3.4e38, -3.4e38, 1e-45, -0.0, NAN, INF, 1e20, 1e-20][(v + i) % 8] for v in range(n)] for i in range(10)]
    cases["extreme-vertices"] = dict(
        n=n, flags=["raw_vertices", *all_streams, "renormalize"], planes=extreme, mats=bend
    )
    cases["nan-tangent-w"] = dict(
        n=4, slots=1, flags=["raw_vertices", "tangents_in", "tangents_out"],
        planes=[[1.0] * 4] * 9 + [[NAN, -NAN, -1.0, 1.0]],
    )
    return {name: skin_seed(**c) for name, c in cases.items()}


# ---------------------------------------------------------------- skeleton


def vec_small(v):
    return u8(0) + b"".join(small(c) for c in v)


def vec_raw(v):
    return u8(1) + b"".join(f32(c) for c in v)


SPECIAL = [0.0, -0.0, INF, -INF, NAN, 3.4028235e38, -3.4028235e38, 1.1754944e-38,
           1e-45, 1e-40, 2e19, 1e30, math.pi, 0.125, 1e7, 1.0]


def vec_special(idx):
    return u8(2) + bytes(idx)


def t_identity():
    return u8(0)


def t_small(cols):
    return u8(1) + b"".join(small(v) for v in cols)


def t_raw(cols):
    return u8(2) + b"".join(f32(v) for v in cols)


def t_rigid(w, p):
    return u8(3) + b"".join(small(v) for v in (*w, *p))


PARENT_TAGS = {"none": 0, "some": 1, "prev": 2, "self": 3, "half": 4}


def skeleton_seed(
    *,
    n=4,
    big=False,
    codes=(),
    perturb=(0, True),
    locals_=(),
    binds=(),
    root=None,
    trs=(),
    bottoms=(),
    rotations=(),
    pivots=(),
):
    out = bytearray(u8(1 if big else 0))
    out += u24(n) if big else u8(n)
    out += u8(len(codes))
    for tag, value in codes:
        out += u8(PARENT_TAGS[tag]) + u16(value)
    out += u8(perturb[0]) + u8(0 if perturb[1] else 1)
    for items in (locals_, binds):
        out += u8(len(items)) + b"".join(items)
    out += root if root is not None else t_identity()
    out += u8(len(trs))
    for raw, t, r, s in trs:
        out += u8(1 if raw else 0) + b"".join(flt(v, raw) for v in (*t, *r, *s))
    out += u8(len(bottoms))
    for raw, row in bottoms:
        out += u8(1 if raw else 0) + b"".join(flt(v, raw) for v in row)
    for items in (rotations, pivots):
        out += u8(len(items)) + b"".join(items)
    return bytes(out)


def skeleton_cases():
    arm_rot = [vec_small((0, 0, 1.5703125)), vec_small((0.5, -0.25, 0.125)), vec_small((0, 0, 0))]
    arm_piv = [vec_small((0, 0, 0)), vec_small((1, 0, 0)), vec_small((2, 0.5, 0))]
    scaled = [2, 0, 0, 0, 0.5, 0, 0, 0, 1, 1, 2, 3]
    locals_ = [t_rigid((0, 0, 0.5), (1, 0, 0)), t_small(scaled), t_identity()]
    binds = [t_identity(), t_small([1, 0, 0, 0, 1, 0, 0, 0, 1, -1, 0, 0]), t_rigid((0.25, 0, 0), (0, 1, 0))]
    trs = [(False, (1, 2, 3), (0, 0, 0.3828125, 0.921875), (1, 1, 1)),
           (True, (0, 0, 0), (NAN, 0, 0, 1), (1, -1, 0))]
    bottoms = [(False, (0, 0, 0, 1)), (False, (0, 0, 0, 2)), (True, (-0.0, 0, 0, 1)), (True, (NAN, 0, 0, 1))]
    common = dict(locals_=locals_, binds=binds, trs=trs, bottoms=bottoms, rotations=arm_rot, pivots=arm_piv)
    cases = {
        "chain": dict(n=3, **common),
        "chain-rooted": dict(n=3, root=t_small(scaled), **common),
        "empty": dict(n=0),
        "one-root": dict(n=1, codes=[("none", 0)], **common),
        "forest": dict(n=12, codes=[("none", 0), ("prev", 0), ("prev", 0), ("none", 0)], **common),
        "binary-tree": dict(n=31, codes=[("half", 0)], **common),
        "self-reference": dict(n=5, codes=[("none", 0), ("self", 0)]),
        "forward-reference": dict(n=4, codes=[("none", 0), ("some", 3)]),
        "cycle": dict(n=2, codes=[("some", 1), ("some", 0)]),
        "out-of-range": dict(n=4, codes=[("none", 0), ("some", 9)]),
        "root-prev": dict(n=4, codes=[("prev", 0)]),
        "max-joints-chain": dict(n=65536, big=True, **common),
        "max-joints-plus-one": dict(n=65537, big=True),
        "70000-joints": dict(n=70000, big=True),
        "big-forest": dict(n=40000, big=True, codes=[("none", 0), ("prev", 0), ("half", 0)], **common),
        "singular-bind": dict(common, n=3, binds=[t_identity(), t_small([0] * 12)]),
        "nan-bind": dict(n=3, binds=[t_raw([NAN] + [0] * 11)]),
        "inf-translation-bind": dict(n=2, binds=[t_raw([1, 0, 0, 0, 1, 0, 0, 0, 1, INF, 0, 0])]),
        "near-singular-bind": dict(n=2, binds=[t_raw([1e-30, 0, 0, 0, 1e-30, 0, 0, 0, 1e-30, 0, 0, 0])]),
        "huge-bind": dict(n=2, binds=[t_raw([3e38, 0, 0, 0, 3e38, 0, 0, 0, 3e38, 1, 1, 1])]),
        "nan-locals": dict(n=4, locals_=[t_raw([NAN] * 12), t_identity()], rotations=[vec_raw((NAN, 0, 0))]),
    }
    for which in range(1, 13):
        cases[f"perturb{which}"] = dict(n=5, perturb=(which, which % 2 == 1), **common)
    cases["perturb-empty"] = dict(n=0, perturb=(3, True))
    # axis_angle edge cases: zeros, tiny, the series threshold, π, huge, non-finite.
    vectors = {
        "zero": vec_raw((0.0, -0.0, 0.0)),
        "subnormal": vec_raw((1e-40, -2e-40, 3e-40)),
        "threshold": vec_raw((0.125, 0, 0)),
        "below-threshold": vec_raw((0.07216878, 0.07216878, 0.07216878)),
        "pi": vec_raw((0, math.pi, 0)),
        "huge": vec_raw((1e30, -3e29, 7e25)),
        "max": vec_raw((3.4028235e38, -3.4028235e38, 0)),
        "theta2-overflow": vec_raw((2e19, 2e19, 2e19)),
        "inf": vec_raw((INF, 0, 0)),
        "nan": vec_raw((NAN, 1, 0)),
        "special-mix": vec_special([5, 8, 10]),
        "special-inf": vec_special([2, 0, 1]),
    }
    for name, v in vectors.items():
        cases[f"omega-{name}"] = dict(n=2, rotations=[v, vec_small((0.5, 0.5, -0.25))], pivots=[vec_small((1, 2, 3)), vec_raw((1e30, 0, 0))])
    return {name: skeleton_seed(**c) for name, c in cases.items()}


# ---------------------------------------------------------------- conversions

CONV_FLAGS = {
    "sum_checked": 1 << 0,
    "custom_tolerance": 1 << 1,
    "raw_weights": 1 << 2,
    "raw_joints": 1 << 3,
    "huge_joint_count": 1 << 4,
}


def conversions_seed(
    *,
    joints="u8",
    weights="unorm8",
    slots=4,
    n=6,
    flags=(),
    sets=1,
    joint_count=32,
    tolerance=None,
    perturb=(0, True),
    pool_joints=None,
    pool_weights=None,
    raw_weight_values=None,
    vectors=(),
):
    fl = flags_of(CONV_FLAGS, flags) | (sets & 3) << 5
    if tolerance is not None:
        fl |= CONV_FLAGS["custom_tolerance"] | CONV_FLAGS["sum_checked"]
    if raw_weight_values is not None:
        fl |= CONV_FLAGS["raw_weights"]
    out = bytearray()
    out += u8(JOINT_TYPES[joints] | WEIGHT_TYPES[weights] << 1)
    out += u8(slots) + u8(n) + u16(fl) + u16(joint_count)
    if tolerance is not None:
        out += f32(tolerance)
    out += u8(perturb[0]) + u8(0 if perturb[1] else 1)
    pj = pool_joints or [(v * 5 + k) % max(joint_count, 1) for v in range(n) for k in range(8)]
    for j in pj:
        out += u16(j) if joints == "u16" else u8(j)
    if raw_weight_values is not None:
        for w in raw_weight_values:
            out += f32(w)
    else:
        pw = pool_weights or [(v * 37 + k * 11) % 97 for v in range(n) for k in range(8)]
        for w in pw:
            out += u16(w) if weights == "unorm16" else u8(w)
    out += u8(len(vectors))
    for raw, v in vectors:
        out += u8(1 if raw else 0) + b"".join(flt(c, raw) for c in v)
    return bytes(out)


def conversions_cases():
    vecs = [(False, (1, 2, 3, 1)), (True, (NAN, -0.0, INF, -1)), (False, (-0.5, 0.25, 0, -1))]
    cases = {}
    for jt in JOINT_TYPES:
        for wt in WEIGHT_TYPES:
            for k in range(0, 10):
                sets = 2 if k == 8 else 1 if k == 4 else k % 4
                cases[f"{jt}-{wt}-n{k}"] = dict(joints=jt, weights=wt, slots=k, sets=sets, vectors=vecs)
    # glTF: zero, one, two and three sets; checked sums after normalisation.
    for sets in range(4):
        cases[f"gltf-{sets}-sets"] = dict(slots=4 * min(sets, 2), sets=sets, flags=["sum_checked"])
    # Largest remainder: ties, sums one short, all zero, already exact.
    cases["ties-unorm8"] = dict(slots=3, n=1, pool_weights=[1, 1, 1, 0, 0, 0, 0, 0])
    cases["ties-unorm16"] = dict(weights="unorm16", slots=3, n=1, pool_weights=[1, 1, 1, 0, 0, 0, 0, 0])
    cases["one-short"] = dict(slots=4, n=1, pool_weights=[100, 100, 54, 0, 0, 0, 0, 0], flags=["sum_checked"])
    cases["all-zero"] = dict(slots=8, n=2, sets=2, pool_weights=[0] * 16)
    cases["exact"] = dict(slots=2, n=1, pool_weights=[128, 127, 0, 0, 0, 0, 0, 0])
    cases["max-u16"] = dict(weights="unorm16", slots=8, n=2, sets=2, pool_weights=[65535] * 16)
    # f32: zero, huge (overflowing sum), subnormal, NaN, negative, inf.
    for name, w in {
        "zero": [0.0] * 8,
        "huge": [3.4e38] * 8,
        "subnormal": [1e-45, 3e-45, 0, 0, 0, 0, 0, 0],
        "nan": [0.5, NAN, 0.5, 0, 0, 0, 0, 0],
        "negative": [0.5, -0.25, 0.75, 0, 0, 0, 0, 0],
        "inf": [INF, 0, 0, 0, 0, 0, 0, 0],
        "thirds": [1.0, 1.0, 1.0, 0, 0, 0, 0, 0],
        "mixed": [1e-30, 1e30, 1.0, 0.5, 0, 0, 0, 0],
    }.items():
        cases[f"f32-{name}"] = dict(weights="f32", slots=8, sets=2, n=1, raw_weight_values=w)
    cases["nan-tolerance"] = dict(tolerance=NAN)
    cases["joint-out-of-range"] = dict(joint_count=4, flags=["raw_joints"])
    cases["huge-joint-count"] = dict(joints="u16", flags=["huge_joint_count", "raw_joints"])
    for which in range(1, 10):
        cases[f"perturb{which}"] = dict(slots=4, sets=2, perturb=(which, which % 2 == 0), vectors=vecs)
    cases["many-vertices"] = dict(slots=8, sets=2, n=64, vectors=vecs * 3)
    cases["empty"] = dict(slots=4, n=0, perturb=(7, False))
    return {name: conversions_seed(**c) for name, c in cases.items()}


# ---------------------------------------------------------------- compact

COMPACT_WEIGHTS = {"f32": 0, "unorm8": 1, "unorm16": 2}


def compact_seed(
    *,
    joints="u8",
    weights="f32",
    slots=4,
    joint_count=16,
    normals=False,
    tangents=False,
    renormalize=False,
    kept=None,
    counts=None,
    perm=None,
    indices=(),
    n=None,
):
    """One input of the `compact` target. `kept[v]` lists the slots of vertex v whose
    weight is non-zero (the rest get a byte below 128, i.e. weight 0); `counts` are the
    caller counts (default: the true counts), `perm` the raw permutation (default: the
    identity), `indices` the u16 index buffer."""
    kept = kept if kept is not None else [[0]]
    n = len(kept) if n is None else n
    out = bytearray()
    out += u8(JOINT_TYPES[joints] | (COMPACT_WEIGHTS[weights] << 1))
    out += u8(n)
    out += u8(slots - 1)
    out += u8(joint_count - 1)
    out += u8((1 if normals else 0) | (2 if tangents else 0) | (4 if renormalize else 0))
    for m in range(3):
        rows = rotation_z(0.3 + m, (m, -m, 0.5 * m))
        for row in rows:
            for v in row:
                out += small(v)
    enc = u16 if joints == "u16" else u8
    for k in range(slots):
        for v in range(n):
            out += enc((v * 7 + k * 3) % joint_count)
    for k in range(slots):
        for v in range(n):
            on = k in kept[v % len(kept)]
            out += u8(128 + 1 + (v + k * 37) % 127 if on else (v + k) % 128)
    true_counts = [max(1, len(kept[v % len(kept)])) for v in range(n)]
    for c in counts if counts is not None else true_counts:
        out += u8(c)
    for p_ in perm if perm is not None else range(n):
        out += u8(p_)
    out += u8(len(indices))
    for i in indices:
        out += u16(i)
    for plane in range(7):
        for v in range(n):
            out += small(((v * 13 + plane * 5) % 61) / 8.0 - 3.0)
    return bytes(out)


def compact_cases():
    cases = {}
    # A CesiumMan-like mix: 1 to 4 non-zero slots, spread so 16-vertex groups differ.
    mixed = [[0], [0, 1], [0, 2, 3], [1, 3], [0, 1, 2, 3], [2], [0, 1], [1, 2, 3]]
    for jt in ("u8", "u16"):
        for wt in ("f32", "unorm8", "unorm16"):
            cases[f"mixed-{jt}-{wt}"] = dict(joints=jt, weights=wt, kept=mixed * 5, normals=True)
    # Long runs of one count (what reordering produces) and group boundaries.
    cases["runs"] = dict(kept=[[0]] * 16 + [[0, 1]] * 16 + [[0, 1, 2]] * 16 + [[0, 1, 2, 3]] * 17)
    cases["eight-slots"] = dict(slots=8, kept=[[0, 7], [1, 2, 3, 4, 5], list(range(8)), [6]] * 9,
                                normals=True, tangents=True, renormalize=True)
    cases["all-zero"] = dict(kept=[[]] * 20)
    cases["tail"] = dict(slots=3, kept=[[0, 1, 2], [2]] * 9 + [[1]], tangents=True)
    cases["one-vertex"] = dict(slots=1, kept=[[0]])
    cases["empty"] = dict(kept=[[0]], n=0)
    # Bad input: counts out of range, a weight beyond its count, a non-permutation,
    # indices past the vertex count.
    cases["count-zero"] = dict(kept=mixed, counts=[1, 2, 0, 2, 4, 1, 2, 3])
    cases["count-too-big"] = dict(slots=2, kept=[[0], [1]] * 4, counts=[1, 3] * 4)
    cases["weight-beyond-count"] = dict(kept=mixed, counts=[1, 1, 3, 2, 4, 1, 2, 3])
    cases["not-a-permutation"] = dict(kept=mixed, perm=[0, 1, 2, 3, 4, 5, 6, 6])
    cases["perm-out-of-range"] = dict(kept=mixed, perm=[0, 1, 2, 3, 4, 5, 6, 200])
    cases["reversed"] = dict(kept=mixed * 2, perm=list(range(15, -1, -1)))
    cases["indices"] = dict(kept=mixed, indices=[0, 7, 3, 3, 1, 6])
    cases["index-out-of-range"] = dict(kept=mixed, indices=[0, 7, 8, 2])
    return {name: compact_seed(**c) for name, c in cases.items()}


# ---------------------------------------------------------------- main

TARGETS = {
    "skin": skin_cases,
    "skeleton": skeleton_cases,
    "conversions": conversions_cases,
    "compact": compact_cases,
}


def main():
    here = Path(__file__).resolve().parent
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, default=here / "corpus", help="corpus root (default: fuzz/corpus)")
    ap.add_argument("--list", action="store_true", help="print the cases instead of writing them")
    args = ap.parse_args()
    for target, cases in TARGETS.items():
        seeds = cases()
        if args.list:
            for name, data in seeds.items():
                print(f"{target}/{name}: {len(data)} bytes")
            continue
        d = args.out / target
        d.mkdir(parents=True, exist_ok=True)
        new = 0
        for data in seeds.values():
            path = d / hashlib.sha1(data).hexdigest()
            if not path.exists():
                path.write_bytes(data)
                new += 1
        print(f"seeds: {target}: {len(seeds)} cases, {new} new, in {d}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
