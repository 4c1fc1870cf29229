"""The static cross-check of the trace's cycle estimate: llvm-mca's Cortex-M4 model on the
step's straight-line blocks. python3 bench/m4/mca.py OUT_DIR (after run.sh's traces).

For each of ours and CasADi's float C, per system: the executed addresses of the trace
(trace.py's `pcs`) cut into straight-line blocks (consecutive instructions with the same
execution count, cut after every branch or PC write), the branch at a block's end left out.
Each block goes through `llvm-mca -mtriple=thumbv7em-none-eabihf -mcpu=cortex-m4
-iterations=1`; its "Total Cycles", times the block's executions per step, against
cycles.py's weights of the same instructions (the default model, pipelining within the block,
nothing taken). Also per mnemonic: llvm-mca's latency against the table's cycles.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
from collections import defaultdict
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import cycles  # noqa: E402
import trace as tr  # noqa: E402

PAIRS = [("uips", "ours", "casadi_float"), ("iwp", "ours_iwp", "casadi_float_iwp"),
         ("furuta", "ours_furuta", "casadi_float_furuta"), ("nxt", "ours_nxt", "casadi_float_nxt")]
HARNESS = ("m4_trace_mark", "idapbc_bench_m4::", "__cortex_m_rt_main")


def harness_ranges(elf):
    """[start, end) of the harness's functions (the loop, the mark), left out of the blocks."""
    text = subprocess.run(["arm-none-eabi-nm", "-S", "-C", str(elf)], capture_output=True, text=True, check=True).stdout
    out = []
    for line in text.splitlines():
        f = line.split(maxsplit=3)
        if len(f) == 4 and f[2] in "tT" and any(h in f[3] for h in HARNESS):
            a = int(f[0], 16) & ~1
            out.append((a, a + int(f[1], 16)))
    return out


def ends_block(insn: cycles.Insn) -> bool:
    kind, cls, _ = cycles.classify(insn)
    return cls == cycles.BRANCH or kind == "pcw"


def blocks(prog, pcs):
    """[(executions over the run, [Insn])] of the straight-line blocks of the executed code."""
    out, cur, cur_n = [], [], None
    for a in sorted(pcs):
        insn, n = prog[a], pcs[a][0]
        if cur and (n != cur_n or cur[-1].addr + cur[-1].size != a):
            out.append((cur_n, cur))
            cur = []
        cur.append(insn)
        cur_n = n
        if ends_block(insn):
            out.append((cur_n, cur))
            cur = []
    if cur:
        out.append((cur_n, cur))
    return out


def mca(insns):
    """(total cycles, [latency of each instruction]) by llvm-mca, or None if it refuses the text."""
    src = ".syntax unified\n.thumb\n" + "\n".join(f"{i.mnem} {i.ops}" for i in insns) + "\n"
    r = subprocess.run(
        ["llvm-mca", "-mtriple=thumbv7em-none-eabihf", "-mcpu=cortex-m4", "-iterations=1", "-instruction-info"],
        input=src, capture_output=True, text=True,
    )
    if r.returncode != 0:
        return None
    total = int(re.search(r"Total Cycles:\s+(\d+)", r.stdout).group(1))
    lat = []
    info = r.stdout.split("Instruction Info:")[1]
    for line in info.splitlines():
        m = re.match(r"^\s*(\d+)\s+(\d+)\s+([\d.]+)\s", line)
        if m:
            lat.append(int(m.group(2)))
    return total, lat


def main():
    out = Path(sys.argv[1])
    print()
    print("llvm-mca (LLVM 14, -mcpu=cortex-m4) on the step's straight-line blocks, against the trace's weights of the same instructions (per step, mean over the states):")
    print()
    print("| code | blocks | instructions covered | not accepted by llvm-mca | cycles.py | llvm-mca total cycles | ratio | sum of llvm-mca latencies | ratio |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    per_mnem = defaultdict(lambda: [0, set(), set()])  # executions, table cycles, mca latencies
    for sysname, *names in PAIRS:
        for name in names:
            elf = out / f"{name}.elf"
            prog = cycles.parse_objdump(tr.objdump(elf))
            skip = harness_ranges(elf)
            d = json.loads((out / f"{name}.trace.json").read_text())
            pcs = {int(a, 16): v for a, v in d["pcs"].items()}
            pcs = {a: v for a, v in pcs.items() if not any(lo <= a < hi for lo, hi in skip)}
            nb = ncov = nrej = 0
            ours = theirs = lsum = 0.0
            for n, blk in blocks(prog, pcs):
                body = [i for i in blk if not ends_block(i)]
                if not body:
                    continue
                r = mca(body)
                per = n / 1024
                if r is None:
                    nrej += len(body) * per
                    continue
                total, lat = r
                trace = [(i, i.addr + i.size) for i in body]
                mine, _, each = cycles.weigh(trace)
                nb += 1
                ncov += len(body) * per
                ours += mine * per
                theirs += total * per
                lsum += sum(lat) * per
                for i, c, l in zip(body, each, lat):
                    k = i.mnem.split(".")[0]
                    e = per_mnem[k]
                    e[0] += per
                    e[1].add(cycles.classify(i)[2])
                    e[2].add(l)
            print(f"| {sysname}: {name} | {nb} | {ncov:.0f} | {nrej:.0f} | {ours:.0f} | {theirs:.0f} | {theirs / ours:.3f} | {lsum:.0f} | {lsum / ours:.3f} |")
    print()
    print("Per mnemonic (executions per step over these rows; the table's cycles before pipelining/branch adjustments; llvm-mca's latency):")
    print()
    print("| mnemonic | executions | cycles.py | llvm-mca latency |")
    print("|---|---:|---|---|")
    for k, (n, mine, lat) in sorted(per_mnem.items(), key=lambda kv: -kv[1][0]):
        print(f"| {k} | {n:.0f} | {','.join(map(str, sorted(mine)))} | {','.join(map(str, sorted(lat)))} |")


if __name__ == "__main__":
    main()
