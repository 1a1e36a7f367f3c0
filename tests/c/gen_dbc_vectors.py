"""Test vectors for the generated C codec, made with cantools' own Python encode/decode (build step).

Each line: name, number of signals n, n physical inputs, the bytes cantools encodes them to (hex), and the
n physical values cantools decodes from those bytes. test_dbc_codec.c packs the inputs with the C codec
and must produce the same bytes, and unpacks the bytes and must produce the same values.
Per message: every signal at its minimum, at its maximum, and seeded random values on and off the grid.
"""

import random
import sys

import cantools


def raw_limits(s):
    if s.is_signed:
        return -(1 << (s.length - 1)), (1 << (s.length - 1)) - 1
    return 0, (1 << s.length) - 1


def vectors(m, rng, n_random):
    def on_grid(pick):
        vals = {}
        for s in m.signals:
            lo, hi = raw_limits(s)
            raw = pick(s, lo, hi)
            vals[s.name] = raw * s.scale + s.offset
        return vals

    yield on_grid(lambda s, lo, hi: max(lo, round((s.minimum - s.offset) / s.scale)))
    yield on_grid(lambda s, lo, hi: min(hi, round((s.maximum - s.offset) / s.scale)))
    for i in range(n_random):
        if i % 2 == 0:
            yield on_grid(
                lambda s, lo, hi: rng.randint(
                    max(lo, round((s.minimum - s.offset) / s.scale)), min(hi, round((s.maximum - s.offset) / s.scale))
                )
            )
        else:  # off the grid: the codec has to round like cantools does
            vals = {}
            for s in m.signals:
                if s.scale == 1 and s.offset == 0:
                    vals[s.name] = rng.randint(int(s.minimum), int(s.maximum))
                else:
                    vals[s.name] = rng.uniform(s.minimum, s.maximum)
            yield vals


def main():
    if len(sys.argv) != 3:
        print("usage: gen_dbc_vectors.py DBC OUTPUT", file=sys.stderr)
        return 2
    db = cantools.database.load_file(sys.argv[1])
    rng = random.Random(20261213)
    lines = []
    for m in db.messages:
        for vals in vectors(m, rng, 40):
            data = m.encode(vals, scaling=True, strict=True)
            back = m.decode(data, decode_choices=False, scaling=True)
            ins = " ".join(repr(float(vals[s.name])) for s in m.signals)
            outs = " ".join(repr(float(back[s.name])) for s in m.signals)
            lines.append(f"{m.name} {len(m.signals)} {ins} {data.hex()} {outs}")
    with open(sys.argv[2], "w") as f:
        f.write("\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
