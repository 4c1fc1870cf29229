"""The executed trace of one bench/m4 binary, weighted by the Cortex-M4 cycle table (cycles.py).

    python3 bench/m4/trace.py ELF OUT.json

Runs the binary once in QEMU's mps2-an386 in its trace mode (QEMU's `loader` device writes the
magic word the harness looks for, bench/m4/src/lib.rs): every one of the 1024 states once,
with a call of `m4_trace_mark` before each step and after the last. `-singlestep -d
exec,nochain` logs every executed instruction's address (one instruction per translation
block, no chaining); repeated lines (a re-executed I/O instruction) are dropped. The trace is
cut at the mark's entry, and each state's instructions are looked up in `llvm-objdump -d` of
the same ELF and weighted (cycles.weigh) under the table's assumptions (MODELS). The step's
cost is this minus the bare binary's, state by state (report.py).

Writes OUT.json: per state the instruction count and the cycles under each model, the cycles
per op class (default model), the VDIV/VSQRT/MAC counts; over all states the executed count
and cycles of every address (for the breakdown by function and the llvm-mca blocks).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import threading
from collections import Counter
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import cycles  # noqa: E402

MODELS = {
    "trm": cycles.Model(),  # VMLA and VFMA 3, P = 2, pipelined loads
    "fused1": cycles.Model(mac_fused=1),  # VFMA forwards in 1 cycle (least favourable to us)
    "p1": cycles.Model(refill=1),
    "p3": cycles.Model(refill=3),
    "nopipe": cycles.Model(pipeline_loads=False),
}
MAGIC = "0x7ace0001"
MODE_ADDR = "0x20200000"


def objdump(elf: Path) -> str:
    return subprocess.run(
        ["llvm-objdump", "-d", "--mcpu=cortex-m4", "--triple=thumbv7em-none-eabihf", str(elf)],
        capture_output=True, text=True, check=True,
    ).stdout


def symbol(elf: Path, name: str) -> int:
    out = subprocess.run(["arm-none-eabi-nm", str(elf)], capture_output=True, text=True, check=True).stdout
    for line in out.splitlines():
        f = line.split()
        if len(f) == 3 and f[2] == name:
            return int(f[0], 16) & ~1
    sys.exit(f"{elf}: no symbol {name}")


def pcs_of_run(elf: Path):
    """The executed addresses, in order, from QEMU (streamed through a FIFO)."""
    with tempfile.TemporaryDirectory() as tmp:
        fifo = Path(tmp) / "exec.log"
        os.mkfifo(fifo)
        cmd = [
            "qemu-system-arm", "-machine", "mps2-an386", "-cpu", "cortex-m4", "-nodefaults",
            "-display", "none", "-nic", "none", "-semihosting-config", "enable=on,target=native",
            "-singlestep", "-d", "exec,nochain", "-D", str(fifo),
            "-device", f"loader,addr={MODE_ADDR},data={MAGIC},data-len=4", "-kernel", str(elf),
        ]
        qemu = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
        out = []
        reader = threading.Thread(target=lambda: out.append(qemu.stdout.read()))
        reader.start()
        prev = None
        with open(fifo) as f:
            for line in f:
                pc = cycles.parse_exec_line(line)
                if pc is None or pc == prev:
                    continue
                prev = pc
                yield pc
        qemu.wait()
        reader.join()
        text = out[0] if out else ""
        if qemu.returncode != 0 or "end" not in text.split():
            sys.exit(f"{elf}: the trace run failed (rc {qemu.returncode}): {text[:200]}")


def main():
    elf, out_path = Path(sys.argv[1]), Path(sys.argv[2])
    prog = cycles.parse_objdump(objdump(elf))
    mark = symbol(elf, "m4_trace_mark")
    states = []
    per_pc_count: Counter = Counter()
    per_pc_cycles: Counter = Counter()
    seg: list[int] | None = None

    def close(seg, nxt):
        trace = [(prog[a], n) for a, n in zip(seg, seg[1:] + [nxt])]
        row = {"insns": len(seg)}
        for name, model in MODELS.items():
            total, per_class, each = cycles.weigh(trace, model)
            row[name] = total
            if name == "trm":
                row["classes"] = per_class
                for a, c in zip(seg, each):
                    per_pc_count[a] += 1
                    per_pc_cycles[a] += c
        mn = Counter(prog[a].mnem.split(".")[0] for a in seg)
        row["vdiv"] = mn["vdiv"]
        row["vsqrt"] = mn["vsqrt"]
        row["vmla"] = sum(mn[m] for m in ("vmla", "vmls", "vnmla", "vnmls"))
        row["vfma"] = sum(mn[m] for m in ("vfma", "vfms", "vfnma", "vfnms"))
        states.append(row)

    for pc in pcs_of_run(elf):
        if pc == mark:
            if seg is not None:
                close(seg, pc)
            seg = []
        if seg is not None:
            if pc not in prog:
                sys.exit(f"{elf}: executed 0x{pc:x}, which llvm-objdump does not list")
            seg.append(pc)
    # The segment after the last mark is the harness's exit, not a step.
    if len(states) != 1024:
        sys.exit(f"{elf}: {len(states)} traced steps, expected 1024")
    out = {
        "states": states,
        "pcs": {f"{a:x}": [per_pc_count[a], per_pc_cycles[a]] for a in sorted(per_pc_count)},
    }
    out_path.write_text(json.dumps(out), encoding="utf-8")


if __name__ == "__main__":
    main()
