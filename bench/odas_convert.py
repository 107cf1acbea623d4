#!/usr/bin/env python3
"""Conversions around ODAS for bench/compare_localisation.sh (Debian's python3-numpy).

  odas_convert.py wav2raw ARRAY.wav OUT.raw
      float32 (or 16-bit PCM) WAV -> s16le, channels interleaved as in the WAV; samples beyond
      full scale are clipped and counted (printed).
  odas_convert.py directions ODAS.json OUT.csv [--kind sst|ssl] [--block S]
      ODAS's JSON messages -> the CSV of `skyear localize` (t,x,y,z,weight; array frame).
      sst (tracked sources, ODAS's final output): each active track (id > 0), averaged over
      blocks of S seconds (default 0.5, the Sentinel's hop: the toolkit's own cadence of
      observations), weight its mean activity. ssl (potential sources): per block the
      energy-weighted mean of each frame's strongest potential source, weight its mean energy.
      t is the mean time of the block's frames (the pose there makes the ray); frame k of ODAS (its timeStamp, hops of 128 samples at 16 kHz)
      is centred on (k x 128 - 256 / 2) / 16000 s.
"""
import json
import math
import sys

HOP_S = 128 / 16000.0
FRAME_S = 256 / 16000.0


def read_wav(src):
    import numpy as np
    data = open(src, "rb").read()
    if data[:4] != b"RIFF" or data[8:12] != b"WAVE":
        sys.exit(f"{src}: not a RIFF WAVE file")
    pos, fmt, frames = 12, None, None
    while pos + 8 <= len(data):
        cid, size = data[pos:pos + 4], int.from_bytes(data[pos + 4:pos + 8], "little")
        body = data[pos + 8:pos + 8 + size]
        if cid == b"fmt ":
            tag, channels, rate = int.from_bytes(body[0:2], "little"), int.from_bytes(body[2:4], "little"), int.from_bytes(body[4:8], "little")
            bits = int.from_bytes(body[14:16], "little")
            if tag == 0xFFFE and len(body) >= 26:
                tag = int.from_bytes(body[24:26], "little")
            fmt = (tag, channels, rate, bits)
        elif cid == b"data":
            frames = body
        pos += 8 + size + (size & 1)
    if fmt is None or frames is None:
        sys.exit(f"{src}: no fmt or data chunk")
    tag, channels, rate, bits = fmt
    if tag == 3 and bits == 32:
        x = np.frombuffer(frames, dtype="<f4")
    elif tag == 1 and bits == 16:
        x = np.frombuffer(frames, dtype="<i2").astype(np.float32) / 32768.0
    else:
        sys.exit(f"{src}: format tag {tag}, {bits} bits: expected 32-bit float or 16-bit PCM")
    return x.reshape(-1, channels), rate


def cmd_wav2raw(src, dst):
    import numpy as np
    x, rate = read_wav(src)
    clipped = int(np.count_nonzero(np.abs(x) > 32767 / 32768))
    y = np.clip(np.round(x * 32768.0), -32768, 32767).astype("<i2")
    y.tofile(dst)
    print(f"wav2raw: {src}: {x.shape[0]} frames x {x.shape[1]} channels at {rate} Hz -> {dst} (s16le), {clipped} samples clipped")


def messages(path):
    text = open(path).read()
    dec, i, n = json.JSONDecoder(), 0, len(text)
    while True:
        while i < n and text[i].isspace():
            i += 1
        if i >= n:
            return
        obj, i = dec.raw_decode(text, i)
        yield obj


def cmd_directions(src, dst, kind, block):
    blocks = {}  # (block index, key) -> [sum vector, sum weight, count]
    frames = 0
    for m in messages(src):
        frames += 1
        t = m["timeStamp"] * HOP_S - FRAME_S / 2
        b = int(math.floor(t / block))
        if kind == "sst":
            for s in m["src"]:
                if s["id"] == 0:
                    continue
                key, w, u = s["id"], s["activity"], (s["x"], s["y"], s["z"])
                acc = blocks.setdefault((b, key), [[0.0, 0.0, 0.0], 0.0, 0, 0.0])
                for k in range(3):
                    acc[0][k] += u[k]
                acc[1] += w
                acc[2] += 1
                acc[3] += t
        else:
            pots = [p for p in m["src"] if (p["x"], p["y"], p["z"]) != (0, 0, 0)]
            if not pots:
                continue
            p = max(pots, key=lambda p: p["E"])
            acc = blocks.setdefault((b, 0), [[0.0, 0.0, 0.0], 0.0, 0, 0.0])
            for k, c in enumerate("xyz"):
                acc[0][k] += p["E"] * p[c]
            acc[1] += p["E"]
            acc[2] += 1
            acc[3] += t
    rows = []
    for (b, key), (v, w, count, t_sum) in sorted(blocks.items()):
        norm = math.sqrt(sum(c * c for c in v))
        if norm < 1e-9 or count == 0:
            continue
        rows.append((t_sum / count, [c / norm for c in v], w / count))
    rows.sort(key=lambda r: r[0])
    with open(dst, "w") as f:
        f.write("t,x,y,z,weight\n")
        for t, u, w in rows:
            f.write(f"{t:.6f},{u[0]:.6f},{u[1]:.6f},{u[2]:.6f},{w:.6f}\n")
    print(f"directions: {src}: {frames} ODAS frames ({kind}) -> {len(rows)} directions in blocks of {block} s -> {dst}")


def main(argv):
    if len(argv) >= 4 and argv[1] == "wav2raw":
        cmd_wav2raw(argv[2], argv[3])
    elif len(argv) >= 4 and argv[1] == "directions":
        kind, block, rest = "sst", 0.5, argv[4:]
        while rest:
            if rest[0] == "--kind" and len(rest) > 1 and rest[1] in ("sst", "ssl"):
                kind, rest = rest[1], rest[2:]
            elif rest[0] == "--block" and len(rest) > 1:
                block, rest = float(rest[1]), rest[2:]
            else:
                sys.exit(f"unknown option {rest[0]}\n{__doc__}")
        cmd_directions(argv[2], argv[3], kind, block)
    else:
        sys.exit(__doc__)


if __name__ == "__main__":
    main(sys.argv)
