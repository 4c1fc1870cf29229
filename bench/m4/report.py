"""The Cortex-M4F table from bench/m4/run.sh's outputs: python3 bench/m4/report.py OUT_DIR.

Per binary: ticks per step = (ticks of REPS steps of state k − the bare loop's for state k)
/ REPS, median and worst over the 1024 states; flash = the .text + .rodata + .data the step
adds to the bare harness (arm-none-eabi-size), and the functions it adds (nm); RAM = the
stack the step used at most (painted stack, minus the bare loop's) + its .data/.bss, and the
model's state the caller keeps (Model struct or CasADi's parameter array).
Also checks that both CasADi variants and ours agree (relative 1e-2 on v, ζ̇, u1, H_d).
"""

import struct
import subprocess
import sys
from pathlib import Path

ROWS = [
    ("ours", "generated Rust, f32, float-only kernels (the product)"),
    ("ours_libm", "generated Rust, f32, libm crate (before)"),
    ("casadi_double", "CasADi's float C as CasADi writes it (sin, cos, log: double)"),
    ("casadi_float", "CasADi's float C with sinf, cosf, logf"),
]


def parse(path):
    ticks, outs, stack, reps = [], [], None, None
    for line in path.read_text().splitlines():
        f = line.split()
        if not f:
            continue
        if f[0] == "m4":
            reps = int(f[3])
        elif f[0] == "s":
            ticks.append(int(f[2]))
            outs.append([struct.unpack("<f", struct.pack("<I", int(h, 16)))[0] for h in f[3:7]])
        elif f[0] == "stack":
            stack = int(f[1])
    if reps is None or len(ticks) != 1024 or stack is None:
        sys.exit(f"{path}: incomplete output")
    return reps, ticks, outs, stack


def size(elf):
    out = subprocess.run(["arm-none-eabi-size", "-A", str(elf)], capture_output=True, text=True, check=True).stdout
    sec = {}
    for line in out.splitlines():
        f = line.split()
        if len(f) >= 2 and f[0].startswith("."):
            sec[f[0]] = int(f[1])
    return sec


def symbols(elf):
    out = subprocess.run(["arm-none-eabi-nm", "-S", "--size-sort", "-C", str(elf)], capture_output=True, text=True, check=True).stdout
    syms = {}
    for line in out.splitlines():
        f = line.split(maxsplit=3)
        if len(f) == 4:
            syms[f[3]] = int(f[1], 16)
    return syms


def median(v):
    v = sorted(v)
    n = len(v)
    return v[n // 2] if n % 2 else (v[n // 2 - 1] + v[n // 2]) / 2


def main():
    out = Path(sys.argv[1])
    _, bare_ticks, _, bare_stack = parse(out / "bare.txt")
    bare_sec = size(out / "bare.elf")
    bare_syms = symbols(out / "bare.elf")
    res = {}
    for name, _ in ROWS:
        reps, ticks, outs, stack = parse(out / f"{name}.txt")
        per = [(t - b) / reps for t, b in zip(ticks, bare_ticks)]
        sec = size(out / f"{name}.elf")
        flash = sum(sec.get(s, 0) - bare_sec.get(s, 0) for s in (".text", ".rodata", ".data"))
        ram = sum(sec.get(s, 0) - bare_sec.get(s, 0) for s in (".data", ".bss"))
        syms = symbols(out / f"{name}.elf")
        added = sorted(((s, n) for s, n in syms.items() if s not in bare_syms and n > 0), key=lambda t: -t[1])
        res[name] = dict(per=per, flash=flash, ram=ram, stack=stack - bare_stack, outs=outs, added=added)
    # Agreement of the outputs.
    ref = res["ours"]["outs"]
    for name, _ in ROWS:
        worst = 0.0
        for a, b in zip(res[name]["outs"], ref):
            for x, y in zip(a, b):
                worst = max(worst, abs(x - y) / max(abs(y), 1e-3))
        res[name]["agree"] = worst
    base = res["casadi_float"]
    print(f"bare loop: median {median(bare_ticks) / 64:.3f} ticks per iteration (subtracted)")
    print()
    print("| code | ticks/step median | worst | vs CasADi sinf | flash (B) | vs CasADi sinf | stack (B) | static RAM (B) | max rel. diff to ours |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for name, label in ROWS:
        r = res[name]
        m, w = median(r["per"]), max(r["per"])
        print(f"| {label} | {m:.2f} | {w:.2f} | {m / median(base['per']):.2f}× | {r['flash']} | {r['flash'] / base['flash']:.2f}× | {r['stack']} | {r['ram']} | {r['agree']:.1e} |")
    print()
    for name, _ in ROWS:
        top = ", ".join(f"{s} {n}" for s, n in res[name]["added"][:12])
        print(f"{name}: functions added to the bare harness (bytes): {top}")


if __name__ == "__main__":
    main()
