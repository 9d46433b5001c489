# The noise of a Cycles reference: two renders that differ only in their seed, compared as
# kiln's test compares kiln with a reference (crates/kiln-cli/tests/cycles_scenes.rs): 4x4
# blocks of the luminance over pixels the mask marks as fully covered surface (255) with no
# other value in their 3x3 neighbourhood; relative error against the first image, floored at
# 1% of its mean. Plain Python 3, no numpy.
#
#   python3 compare_pfm.py noise A.pfm B.pfm A.mask.pgm
#   python3 compare_pfm.py mean OUT.pfm A.pfm B.pfm      (the reference: the two renders' mean)
#   python3 compare_pfm.py mask OUT.pgm A.pgm B.pgm      (its mask: surface where both say so)
#
# Two independent renders differ by about sqrt(2) times one render's own noise, and their
# mean has 1/sqrt(2) of it: this prints the seed-to-seed figures and those divided by 2,
# the noise of the mean.
import math
import struct
import sys


def header(data, n):
    fields, at = [], 0
    while len(fields) < n:
        end = data.index(b"\n", at)
        fields.append(data[at:end].decode())
        at = end + 1
    return fields, at


def read_rgb(path):
    data = open(path, "rb").read()
    (kind, dims, scale), at = header(data, 3)
    assert kind == "PF" and float(scale) < 0, path
    w, h = map(int, dims.split())
    return w, h, struct.unpack("<%df" % (w * h * 3), data[at:at + w * h * 12])


def read_pfm(path):
    w, h, f = read_rgb(path)
    lum = [0.2126 * f[i] + 0.7152 * f[i + 1] + 0.0722 * f[i + 2] for i in range(0, len(f), 3)]
    rows = [lum[r * w:(r + 1) * w] for r in range(h)][::-1]  # top row first
    return w, h, [v for r in rows for v in r]


def read_pgm(path):
    data = open(path, "rb").read()
    (kind, dims, _), at = header(data, 3)
    assert kind == "P5", path
    w, h = map(int, dims.split())
    return w, h, list(data[at:at + w * h])


def figures(w, h, a, b, use):
    idx = [i for i in range(w * h) if use[i]]
    mean = sum(a[i] for i in idx) / len(idx)
    floor = 0.01 * mean
    errs = []
    for by in range(h // 4):
        for bx in range(w // 4):
            px = [y * w + x for y in range(by * 4, by * 4 + 4) for x in range(bx * 4, bx * 4 + 4) if use[y * w + x]]
            if len(px) >= 8:
                ma = sum(a[i] for i in px) / len(px)
                mb = sum(b[i] for i in px) / len(px)
                errs.append(abs(mb - ma) / max(ma, floor))
    errs.sort()
    at = lambda q: errs[round((len(errs) - 1) * q)]
    total = sum(b[i] for i in idx) / sum(a[i] for i in idx)
    return len(errs), at(0.5), at(0.9), total


def noise(a_path, b_path, mask_path):
    w, h, a = read_pfm(a_path)
    _, _, b = read_pfm(b_path)
    _, _, m = read_pgm(mask_path)
    use = [False] * (w * h)
    for y in range(h):
        for x in range(w):
            use[y * w + x] = all(
                m[ny * w + nx] == 255 for ny in range(max(y - 1, 0), min(y + 2, h)) for nx in range(max(x - 1, 0), min(x + 2, w))
            )
    n, med, p90, total = figures(w, h, a, b, use)
    print(f"{n} blocks: seed to seed median {med * 100:.2f}% p90 {p90 * 100:.2f}% total {total:.4f}; "
          f"noise of their mean about median {med / 2 * 100:.2f}% p90 {p90 / 2 * 100:.2f}% total {abs(total - 1) / 2 * 100:.2f}%")


def mean(out, a_path, b_path):
    w, h, a = read_rgb(a_path)
    w2, h2, b = read_rgb(b_path)
    assert (w, h) == (w2, h2)
    with open(out, "wb") as f:
        f.write(f"PF\n{w} {h}\n-1.0\n".encode())
        f.write(struct.pack("<%df" % len(a), *[(x + y) / 2 for x, y in zip(a, b)]))


def mask(out, a_path, b_path):
    w, h, a = read_pgm(a_path)
    _, _, b = read_pgm(b_path)
    both = bytes(128 if 128 in (x, y) else x if x == y else 64 for x, y in zip(a, b))
    with open(out, "wb") as f:
        f.write(f"P5\n{w} {h}\n255\n".encode() + both)


if sys.argv[1] == "noise":
    noise(*sys.argv[2:5])
elif sys.argv[1] == "mean":
    mean(*sys.argv[2:5])
elif sys.argv[1] == "mask":
    mask(*sys.argv[2:5])
else:
    sys.exit(__doc__ or "usage: compare_pfm.py noise A B MASK | mean OUT A B")
