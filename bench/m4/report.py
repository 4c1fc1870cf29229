"""The Cortex-M4F table from bench/m4/run.sh's outputs: python3 bench/m4/report.py OUT_DIR.

Per binary: ticks per step = (ticks of REPS steps of state k − the bare loop's for state k)
/ REPS, median and worst over the 1024 states; flash = the .text + .rodata + .data the step
adds to the bare harness (arm-none-eabi-size), and the functions it adds (nm); RAM = the
stack the step used at most (painted stack, minus the bare loop's) + its .data/.bss, and the
model's state the caller keeps (Model struct or CasADi's parameter array).
Also checks that both CasADi variants and ours agree (relative 1e-2 on v, ζ̇, u1, H_d).

Cycles (from trace.py's OUT/<binary>.trace.json): per state, the weighted trace of the step
minus the bare binary's, min/median/max over the 1024 states, under the table's assumptions
(cycles.py: "trm", VMLA and VFMA 3 cycles, P = 2; "fused1", VFMA 1; P from 1 to 3), in µs at
CLOCK_MHZ and as a share of each rig's control period; cycles per op class and per function
(the inlined kernels by the debug info, arm-none-eabi-addr2line); VDIV and VSQRT per step.
"""

import json
import struct
import subprocess
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

ROWS = [
    ("ours", "generated Rust, f32, float-only kernels (the product)"),
    ("ours_libm", "generated Rust, f32, libm crate (before)"),
    ("casadi_double", "CasADi's float C as CasADi writes it (sin, cos, log: double)"),
    ("casadi_float", "CasADi's float C with sinf, cosf, logf"),
]
# (system, ours, CasADi's float C) of every shipped system.
SYSTEMS = [
    ("uips", "ours", "casadi_float"),
    ("iwp", "ours_iwp", "casadi_float_iwp"),
    ("furuta", "ours_furuta", "casadi_float_furuta"),
    ("nxt", "ours_nxt", "casadi_float_nxt"),
]
# (system, ours with the opt-in reciprocals pass): the measured proposal (build.rs).
RECIP = [
    ("uips", "ours_recip"),
    ("iwp", "ours_recip_iwp"),
    ("furuta", "ours_recip_furuta"),
    ("nxt", "ours_recip_nxt"),
]
ROOT = Path(__file__).resolve().parents[2]
CLOCK_MHZ = 168.0
PERIODS_US = {"1 kHz": 1000.0, "250 Hz": 4000.0}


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


def trace(out, name):
    return json.loads((out / f"{name}.trace.json").read_text())


def step_cycles(out, name, bare, key):
    """Per state: the step's `key` (cycles under a model, or instructions) minus the bare loop's."""
    return [r[key] - b[key] for r, b in zip(trace(out, name)["states"], bare)]


HARNESS = ("idapbc_bench_m4::", "m4_trace_mark", "__cortex_m_rt_main")


def harness_ranges(elf):
    """[start, end) of the harness's own functions (the loop, the mark, main)."""
    text = subprocess.run(["arm-none-eabi-nm", "-S", "-C", str(elf)], capture_output=True, text=True, check=True).stdout
    res = []
    for line in text.splitlines():
        f = line.split(maxsplit=3)
        if len(f) == 4 and f[2] in "tT" and any(h in f[3] for h in HARNESS):
            a = int(f[0], 16) & ~1
            res.append((a, a + int(f[1], 16)))
    return res


def step_pcs(out, name):
    """{address: (executions, cycles)} over the 1024 traced states, outside the harness."""
    skip = harness_ranges(out / f"{name}.elf")
    pcs = {int(a, 16): v for a, v in trace(out, name)["pcs"].items()}
    return {a: v for a, v in pcs.items() if not any(lo <= a < hi for lo, hi in skip)}


def function_of(out, name):
    """{address: the step's function it belongs to} over the traced addresses outside the
    harness (inlined kernels named by the debug info)."""
    pcs = trace(out, name)["pcs"]
    addrs = sorted(pcs, key=lambda a: int(a, 16))
    text = subprocess.run(
        ["arm-none-eabi-addr2line", "-f", "-i", "-C", "-a", "-e", str(out / f"{name}.elf")] + ["0x" + a for a in addrs],
        capture_output=True, text=True, check=True,
    ).stdout.splitlines()
    chains, cur = {}, None
    for line in text:
        if line.startswith("0x"):
            cur = int(line, 16)
            chains[cur] = []
        elif not line.startswith("/") and not line.startswith("??:"):
            chains[cur].append(line)
    res = {}
    for a in addrs:
        chain = chains.get(int(a, 16), ["?"])
        if any(h in chain[-1] for h in HARNESS):
            continue
        kern = [f for f in reversed(chain) if "::kernels::" in f]
        if kern:
            key = "kernels::" + kern[0].split("::kernels::")[1]
        elif any("iida_step" in f for f in chain[:-1]):
            key = LAW
        else:
            key = chain[-1].split("::")[-1] if "::" in chain[-1] else chain[-1]
        res[int(a, 16)] = key
    return res


LAW = "the law (iida_step outside the kernels)"


def by_function(out, name):
    """Cycles per step of each function of the step (inlined kernels named by the debug info)."""
    pcs = trace(out, name)["pcs"]
    res = {}
    for a, key in function_of(out, name).items():
        res[key] = res.get(key, 0) + pcs[f"{a:x}"][1] / 1024
    return sorted(res.items(), key=lambda kv: -kv[1])


def law_divisions(system):
    """(divisions, distinct divisors, parameter-only divisors) of `iida_step` in the firmware's
    file `firmware/src/systems/<system>.rs` (after the passes and hoisting: `self.params.*` and
    `self.h.*` are the parameters and the hoisted values)."""
    import re

    text = (ROOT / "firmware" / "src" / "systems" / f"{system}.rs").read_text()
    i = text.index("    pub fn iida_step(")
    body = text[i : text.index("\n    }\n", i)]
    divisors = re.findall(r"let t\d+: f32 = \S+ / (\S+);", body)
    if body.count(" / ") != len(divisors):
        sys.exit(f"{system}: a division of another form in iida_step")
    distinct = set(divisors)
    return len(divisors), len(distinct), len({d for d in distinct if d.startswith("self.")})


def law_ops(system):
    """(arithmetic ops other than divisions, divisions, state-dependent distinct divisors,
    distinct parameters and hoisted values read) of `iida_step` in the firmware's file."""
    import re

    text = (ROOT / "firmware" / "src" / "systems" / f"{system}.rs").read_text()
    i = text.index("    pub fn iida_step(")
    body = text[i : text.index("\n    }\n", i)]
    arith = 0
    for e in re.findall(r"let (?:t\d+|\([^)]*\)): [^=]+= (.+);", body):
        if "kernels::" in e or re.fullmatch(r"\S+ / \S+", e):
            continue
        if not (re.fullmatch(r"\S+ [-+*] \S+", e) or re.fullmatch(r"-\S+", e)):
            sys.exit(f"{system}: an expression of another form in iida_step: {e}")
        arith += 1
    n, dist, par = law_divisions(system)
    loads = len(set(re.findall(r"self\.(?:params|h)\.\w+", body)))
    return arith, n, dist - par, loads


def floor_report(out, med):
    """The step's floor under the cycle table: the law's arithmetic after hoisting at one cycle
    an op, every division a multiplication but one per distinct state-dependent divisor (14),
    one pipelined load (1) per parameter or hoisted value read; plus the kernels and the call
    as measured (the reciprocals variant's trace; the call less the bare loop's, as in the
    measured rows)."""
    print()
    print(
        "The floor of the step under the cycle table (the law after hoisting: 1 cycle per arithmetic op, every division a "
        "multiplication but one VDIV (14) per distinct state-dependent divisor, 1 cycle per parameter or hoisted value read; "
        "the kernels and the call as measured in the reciprocals variant, the call less the bare loop's; mean cycles per step):"
    )
    print()
    print("| system | arithmetic ops | divisions | VDIV left | values read | the law's floor | kernels (measured) | the call (measured) | step floor | ours, reciprocals (measured median) | 0.4 × CasADi, VFMA at 1 | floor / CasADi, VFMA at 1 |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    bare_call = sum(v for k, v in by_function(out, "bare") if k.startswith("m4_step_"))
    for (sysname, o, c), (_, r) in zip(SYSTEMS, RECIP):
        arith, n, f, loads = law_ops(sysname)
        law = arith + (n - f) + 14 * f + loads
        fun = by_function(out, r)
        kern = sum(v for k, v in fun if k.startswith("kernels::"))
        # The step function's call, prologue and epilogue, beyond the bare loop's (subtracted
        # from the measured rows too).
        call = sum(v for k, v in fun if k.startswith("m4_step_")) - bare_call
        step = law + kern + call
        print(
            f"| {sysname} | {arith} | {n} | {f} | {loads} | {law} | {kern:.0f} | {call:.0f} | {step:.0f} | {med[r]['trm']:.0f} | "
            f"{0.4 * med[c]['fused1']:.0f} | {step / med[c]['fused1']:.3f} |"
        )


def gap_report(out, med):
    """The step's cycles by component (mean per step, cycle table, our MACs at 3): the kernels,
    the step function's call (its wrapper less the bare loop's), and the law outside the kernels
    by op class; beside each, the fewest the floor allows, and the 0.4 × CasADi budget."""
    from cycles import classify, parse_objdump
    from trace import objdump

    print()
    print(
        "Where the cycles go, against the target (mean cycles per step under the cycle table; the law is iida_step outside "
        "the kernels; fewest: one VDIV per distinct state-dependent divisor, one cycle per arithmetic op and per value read, "
        "as in the floor above; the kernels and the call have no floor of their own here, they are as measured):"
    )
    print()
    print(
        "| code | kernels | the call | law: VDIV | law: fp arithmetic | law: loads, stores | law: other | total | "
        "fewest law: VDIV | fewest law: arithmetic | fewest law: values read | 0.4 × CasADi, VFMA at 1 | over it |"
    )
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    bare_call = sum(v for k, v in by_function(out, "bare") if k.startswith("m4_step_"))
    for (sysname, o, c), (_, r) in zip(SYSTEMS, RECIP):
        arith, n, f, loads = law_ops(sysname)
        for name, label in ((o, sysname), (r, f"{sysname}, reciprocals")):
            fun = function_of(out, name)
            prog = parse_objdump(objdump(out / f"{name}.elf"))
            row = dict(kern=0.0, call=0.0, div=0.0, arith=0.0, mem=0.0, other=0.0)
            for a, (cnt, cyc) in step_pcs(out, name).items():
                key, cls = fun.get(a, "?"), classify(prog[a])[1]
                if key.startswith("kernels::"):
                    row["kern"] += cyc / 1024
                elif key != LAW:
                    row["call"] += cyc / 1024
                elif cls == "div/sqrt":
                    row["div"] += cyc / 1024
                elif cls in ("fp arith/move", "fp mac"):
                    row["arith"] += cyc / 1024
                elif cls in ("fp load/store", "int load/store"):
                    row["mem"] += cyc / 1024
                else:
                    row["other"] += cyc / 1024
            row["call"] -= bare_call
            total = sum(row.values())
            budget = 0.4 * med[c]["fused1"]
            print(
                f"| {label} | {row['kern']:.0f} | {row['call']:.0f} | {row['div']:.0f} | {row['arith']:.0f} | {row['mem']:.0f} | "
                f"{row['other']:.0f} | {total:.0f} | {14 * f} | {arith + n - f} | {loads} | {budget:.0f} | {total - budget:.0f} |"
            )


def cycles_report(out):
    bare = trace(out, "bare")["states"]
    names = [n for n, _ in ROWS] + [x for _, o, c in SYSTEMS[1:] for x in (o, c)] + [r for _, r in RECIP]
    labels = dict(ROWS)
    for sysname, o, c in SYSTEMS[1:]:
        labels[o] = f"{sysname}: ours"
        labels[c] = f"{sysname}: CasADi's float C, float math"
    for sysname, r in RECIP:
        labels[r] = f"{sysname}: ours with the reciprocals pass (proposal)"
    ours_of = {s: o for s, o, _ in SYSTEMS}
    bs = [r["insns"] for r in bare]
    bc = {k: [r[k] for r in bare] for k in ("trm", "fused1")}
    _, bt, _, _ = parse(out / "bare.txt")
    print()
    print(
        "The bare loop itself (subtracted from every row below, state by state): per iteration "
        f"{median(bs):.0f} instructions in the trace (min {min(bs)}, max {max(bs)}), "
        f"{median(bt) / 64 * 40:.0f} by icount (ticks×40 per repetition), cycles min {min(bc['trm'])}, "
        f"median {median(bc['trm']):.0f}, max {max(bc['trm'])} (VFMA at 1: {median(bc['fused1']):.0f})."
    )
    print()
    print(f"Cycles per step (the executed trace weighted by bench/m4/cycles.py, minus the bare loop; {CLOCK_MHZ:.0f} MHz, zero wait states):")
    print()
    print("| code | instructions (trace) | ticks×40 | cycles min | median | max | median, VFMA at 1 | median, P = 1…3 | µs median (max) | % of 1 kHz | % of 250 Hz | VDIV | VSQRT | VMLA-family | VFMA-family |")
    print("|---|---:|---:|---:|---:|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|")
    med = {}
    for n in names:
        ins = step_cycles(out, n, bare, "insns")
        c = step_cycles(out, n, bare, "trm")
        f1 = step_cycles(out, n, bare, "fused1")
        p1 = step_cycles(out, n, bare, "p1")
        p3 = step_cycles(out, n, bare, "p3")
        st = trace(out, n)["states"]
        reps, ticks, _, _ = parse(out / f"{n}.txt")
        _, bt, _, _ = parse(out / "bare.txt")
        t40 = median([(t - b) / reps * 40 for t, b in zip(ticks, bt)])
        med[n] = dict(trm=median(c), fused1=median(f1), max=max(c))
        us, usmax = median(c) / CLOCK_MHZ, max(c) / CLOCK_MHZ
        cnt = lambda k: median([r[k] for r in st])  # noqa: E731
        print(
            f"| {labels[n]} | {median(ins):.0f} | {t40:.0f} | {min(c)} | {median(c):.0f} | {max(c)} | {median(f1):.0f} | {median(p1):.0f}…{median(p3):.0f} | "
            f"{us:.2f} ({usmax:.2f}) | {100 * usmax / PERIODS_US['1 kHz']:.2f} | {100 * usmax / PERIODS_US['250 Hz']:.3f} | "
            f"{cnt('vdiv'):.0f} | {cnt('vsqrt'):.0f} | {cnt('vmla'):.0f} | {cnt('vfma'):.0f} |"
        )
    for sysname, o, c in SYSTEMS[1:]:
        a, b = parse(out / f"{o}.txt")[2], parse(out / f"{c}.txt")[2]
        worst = max(abs(x - y) / max(abs(y), 1e-3) for ra, rb in zip(a, b) for x, y in zip(ra, rb))
        print(f"{sysname}: max rel. diff of CasADi's float C to ours (v, zeta_dot, u1, H_d; 1024 states): {worst:.1e}")
    print()
    print("Ours against CasADi's float C with float math, in cycles (median over the states):")
    print()
    print("| system | ours | CasADi | ratio, VMLA = VFMA = 3 | ratio, least favourable (our MACs 3, GCC's VFMA 1) | ratio of the worst states |")
    print("|---|---:|---:|---:|---:|---:|")
    for sysname, o, c in SYSTEMS:
        print(
            f"| {sysname} | {med[o]['trm']:.0f} | {med[c]['trm']:.0f} | {med[o]['trm'] / med[c]['trm']:.3f} | "
            f"{med[o]['trm'] / med[c]['fused1']:.3f} | {med[o]['max'] / med[c]['max']:.3f} |"
        )
    print()
    print("The measured proposal, the reciprocals pass (median cycles; the same CasADi rows):")
    print()
    print("| system | ours | ours, reciprocals | ratio, VMLA = VFMA = 3 | ratio, least favourable | ratio of the worst states |")
    print("|---|---:|---:|---:|---:|---:|")
    for (sysname, o, c), (_, r) in zip(SYSTEMS, RECIP):
        print(
            f"| {sysname} | {med[o]['trm']:.0f} | {med[r]['trm']:.0f} | {med[r]['trm'] / med[c]['trm']:.3f} | "
            f"{med[r]['trm'] / med[c]['fused1']:.3f} | {med[r]['max'] / med[c]['max']:.3f} |"
        )
    for sysname, r in RECIP:
        a, b = parse(out / f"{r}.txt")[2], parse(out / f"{ours_of[sysname]}.txt")[2]
        worst = max(abs(x - y) / max(abs(y), 1e-3) for ra, rb in zip(a, b) for x, y in zip(ra, rb))
        print(f"{sysname}: max rel. diff of the reciprocals variant to ours (v, zeta_dot, u1, H_d; 1024 states): {worst:.1e}")
    print()
    print("Divisions per step (VDIV, VSQRT: executed, median (max) over the states; the law's: static, in iida_step of firmware/src/systems/<system>.rs):")
    print()
    print("| system | VDIV ours | VSQRT ours | the law's divisions | distinct divisors | of them parameter-only | kernels' VDIV | fewest VDIV: state-dependent divisors + kernels' | VDIV with reciprocals |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for (sysname, o, c), (_, r) in zip(SYSTEMS, RECIP):
        so, sr = trace(out, o)["states"], trace(out, r)["states"]
        vd = [s["vdiv"] for s in so]
        vs = [s["vsqrt"] for s in so]
        vr = [s["vdiv"] for s in sr]
        n, dist, par = law_divisions(sysname)
        kern = [v - n for v in vd]
        print(
            f"| {sysname} | {median(vd):.0f} ({max(vd)}) | {median(vs):.0f} ({max(vs)}) | {n} | {dist} | {par} | "
            f"{median(kern):.0f} ({max(kern)}) | {dist - par + median(kern):.0f} ({dist - par + max(kern)}) | {median(vr):.0f} ({max(vr)}) |"
        )
    floor_report(out, med)
    gap_report(out, med)
    print()
    print("Cycles per step by op class (mean over the states; the step's own code, the harness's functions left out, so the step's wrapper, its call and return are in):")
    print()
    from cycles import CLASSES, classify, parse_objdump
    from trace import objdump

    print("| code | " + " | ".join(CLASSES) + " | total |")
    print("|---|" + "---:|" * (len(CLASSES) + 1))
    for n in names:
        prog = parse_objdump(objdump(out / f"{n}.elf"))
        row = dict.fromkeys(CLASSES, 0.0)
        for a, (cnt, cyc) in step_pcs(out, n).items():
            row[classify(prog[a])[1]] += cyc / 1024
        print(f"| {labels[n]} | " + " | ".join(f"{row[k]:.1f}" for k in CLASSES) + f" | {sum(row.values()):.0f} |")
    print()
    print("Cycles per step by function (mean; the harness's own functions left out; the step's wrapper is its call, prologue and epilogue):")
    for n in [o for _, o, _ in SYSTEMS] + [c for _, _, c in SYSTEMS] + [r for _, r in RECIP] + ["ours_libm", "casadi_double"]:
        top = ", ".join(f"{k} {v:.0f}" for k, v in by_function(out, n)[:8])
        print(f"* {n}: {top}")


if __name__ == "__main__":
    main()
    cycles_report(Path(sys.argv[1]))
