"""Coefficients of the f32 math kernels in `f32.rs`.

    python3 codegen/src/kernels/fit.py                 print the fits and constants
    python3 codegen/src/kernels/fit.py --check FILE    FILE's constants == a fresh fit (exit 1 if not)

Needs only mpmath (`scripts/test.sh` runs `--check` when it is importable). Each kernel approximates a smooth, reduced function g on a small interval
by a polynomial fitted at Chebyshev nodes (`mpmath.chebyfit`, near-minimax), printed as f32
literals. The bound that matters is not this fit's but the exhaustive f32 test of the kernel
(`codegen/kernel-tests`), which includes every rounding of the f32 evaluation.
"""

import mpmath as mp

mp.mp.prec = 200


def f32(v):
    """The f32 nearest to v, as the shortest decimal that reads back to it."""
    import struct

    b = struct.pack("<f", float(v))
    x = struct.unpack("<f", b)[0]
    for digits in range(6, 12):
        s = f"{x:.{digits}e}"
        if struct.unpack("<f", struct.pack("<f", float(s)))[0] == x:
            return s
    return repr(x)


def fit(name, g, a, b, degree):
    coeffs, err = mp.chebyfit(g, [a, b], degree + 1, error=True)
    # chebyfit gives the highest power first.
    coeffs = list(reversed(coeffs))
    print(f"{name}: degree {degree} on [{mp.nstr(a, 6)}, {mp.nstr(b, 6)}], max |err| {mp.nstr(err, 3)}")
    for k, c in enumerate(coeffs):
        print(f"  c{k} = {f32(c)}")
    return coeffs


def split(value, bits, parts):
    """value as a sum of f32s, all but the last with at most `bits` significant bits."""
    out = []
    rest = mp.mpf(value)
    for _ in range(parts - 1):
        e = mp.floor(mp.log(abs(rest), 2))
        q = mp.mpf(2) ** (e - bits + 1)
        hi = mp.nint(rest / q) * q
        out.append(hi)
        rest -= hi
    out.append(rest)
    return out


def constants():
    """Name -> value of every fitted or split constant of f32.rs."""
    pio4 = mp.pi / 4
    zmax = (pio4 * mp.mpf("1.0001")) ** 2
    out = {}
    # sin r = r + r z S(z), cos r = 1 - z/2 + z^2 C(z), z = r^2, |r| <= pi/4 (+ a margin for
    # the rounding of the quadrant).
    s = fit("sin S(z)", lambda z: (mp.sin(mp.sqrt(z)) - mp.sqrt(z)) / mp.sqrt(z) ** 3 if z else mp.mpf(-1) / 6, 0, zmax, 2)
    c = fit("cos C(z)", lambda z: (mp.cos(mp.sqrt(z)) - 1 + z / 2) / z**2 if z else mp.mpf(1) / 24, 0, zmax, 2)
    out.update({f"S{k + 1}": v for k, v in enumerate(s)})
    out.update({f"C{k + 1}": v for k, v in enumerate(c)})
    # log(1+f) = f - s (f - z L(z)), s = f/(2+f), z = s^2, m = 1+f in [sqrt(1/2), sqrt(2)).
    smax = (mp.sqrt(2) - 1) / (mp.sqrt(2) + 1) * mp.mpf("1.0001")

    def log_l(z):
        if not z:
            return mp.mpf(2) / 3
        r = mp.sqrt(z)
        return (2 * mp.atanh(r) - 2 * r) / (r * z)

    out.update({f"L{k + 1}": v for k, v in enumerate(fit("log L(z)", log_l, 0, smax**2, 2))})
    # atan t = t + t z A(z), z = t^2, 0 <= t <= tan(pi/8).
    tmax = mp.tan(mp.pi / 8) * mp.mpf("1.0001")
    atan_a = lambda z: (mp.atan(mp.sqrt(z)) - mp.sqrt(z)) / mp.sqrt(z) ** 3 if z else mp.mpf(-1) / 3
    out.update({f"A{k + 1}": v for k, v in enumerate(fit("atan A(z)", atan_a, 0, tmax**2, 4))})
    for k, v in enumerate(split(mp.pi / 2, 11, 4)):
        out[f"PIO2_{k + 1}"] = v
    for name, v in zip(("LN2_HI", "LN2_LO"), split(mp.log(2), 12, 2)):
        out[name] = v
    for name, v in zip(("PIO2_HI", "PIO2_LO", "PIO2_LO2"), split(mp.pi / 2, 24, 3)):
        out[name] = v
    for name, v in zip(("PIO4_HI", "PIO4_LO"), split(mp.pi / 4, 24, 2)):
        out[name] = v
    out["FRAC_2_PI"] = 2 / mp.pi
    out["TAN_PI_8"] = mp.tan(mp.pi / 8)
    out["TAN_3PI_8"] = mp.tan(3 * mp.pi / 8)
    return out


def bits(v):
    import struct

    return struct.unpack("<I", struct.pack("<f", float(v)))[0]


def check(path):
    import re

    text = open(path, encoding="utf-8").read()
    found = {m.group(1): m.group(2) for m in re.finditer(r"const (\w+): f32 = ([^;]+);", text)}
    want = constants()
    bad = []
    for name, v in want.items():
        if name not in found:
            bad.append(f"{name}: missing")
        elif bits(float(found[name].replace("_", ""))) != bits(v):
            bad.append(f"{name}: {found[name]} in the file, {f32(v)} fitted")
    for line in bad:
        print("kernels fit:", line)
    print(f"kernels fit: {len(want) - len(bad)} of {len(want)} constants of {path} equal a fresh fit")
    return 1 if bad else 0


def main():
    import sys

    if len(sys.argv) == 3 and sys.argv[1] == "--check":
        sys.exit(check(sys.argv[2]))
    for name, v in constants().items():
        print(f"  {name} = {f32(v)}")


if __name__ == "__main__":
    main()
