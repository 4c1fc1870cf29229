"""Coefficients of the f32 math kernels in `f32.rs` (run: `python3 codegen/src/kernels/fit.py`).

Needs only mpmath. Each kernel approximates a smooth, reduced function g on a small interval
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


def main():
    pio4 = mp.pi / 4
    zmax = (pio4 * mp.mpf("1.0001")) ** 2
    # sin r = r + r z S(z), cos r = 1 - z/2 + z^2 C(z), z = r^2, |r| <= pi/4 (+ a margin for
    # the rounding of the quadrant).
    fit("sin S(z)", lambda z: (mp.sin(mp.sqrt(z)) - mp.sqrt(z)) / mp.sqrt(z) ** 3 if z else mp.mpf(-1) / 6, 0, zmax, 2)
    fit("cos C(z)", lambda z: (mp.cos(mp.sqrt(z)) - 1 + z / 2) / z**2 if z else mp.mpf(1) / 24, 0, zmax, 2)
    # log(1+f) = f - s (f - T), s = f/(2+f), T = s^2 L(s^2), m = 1+f in [sqrt(1/2), sqrt(2)).
    smax = (mp.sqrt(2) - 1) / (mp.sqrt(2) + 1) * mp.mpf("1.0001")

    def log_l(z):
        if not z:
            return mp.mpf(2) / 3
        s = mp.sqrt(z)
        return (2 * mp.atanh(s) - 2 * s) / (s * z)

    fit("log L(z)", log_l, 0, smax**2, 2)
    fit("log L(z)", log_l, 0, smax**2, 3)
    # atan t = t + t z A(z), z = t^2, 0 <= t <= tan(pi/8).
    tmax = mp.tan(mp.pi / 8) * mp.mpf("1.0001")
    atan_a = lambda z: (mp.atan(mp.sqrt(z)) - mp.sqrt(z)) / mp.sqrt(z) ** 3 if z else mp.mpf(-1) / 3
    fit("atan A(z)", atan_a, 0, tmax**2, 4)
    fit("atan A(z)", atan_a, 0, tmax**2, 5)
    print("pi/2 in four parts of 11 bits (the last full f32):", [f32(v) for v in split(mp.pi / 2, 11, 4)])
    print("   exact:", [mp.nstr(v, 30) for v in split(mp.pi / 2, 11, 4)])
    print("pi/2 in three parts of 12 bits:", [mp.nstr(v, 30) for v in split(mp.pi / 2, 12, 3)])
    print("ln 2 hi (12 bits), lo:", [mp.nstr(v, 30) for v in split(mp.log(2), 12, 2)], [f32(v) for v in split(mp.log(2), 12, 2)])
    print("pi/2 hi, lo (f32):", [f32(v) for v in split(mp.pi / 2, 24, 2)])
    print("pi/4 hi, lo (f32):", [f32(v) for v in split(mp.pi / 4, 24, 2)])
    print("2/pi:", f32(2 / mp.pi))


if __name__ == "__main__":
    main()
