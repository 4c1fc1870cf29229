"""A Cortex-M4F cycle estimate of an executed instruction trace (bench/m4).

The input is the executed instructions in order, each with its address, size, mnemonic and
operands (as `llvm-objdump` prints them), and the address of the instruction executed next
(which tells a taken branch from a fall-through). The weights are the timings of the Cortex-M4
Technical Reference Manual (ARM DDI 0439, r0p1: table 3-1, the processor instructions, and
table 7-1, the FPU instructions), with these choices, all in `Model`:

* 1 cycle: integer data processing, MUL/MLA/MLS and the long multiplies (the M4's single-cycle
  MAC), IT, NOP, and the FPU's VADD, VSUB, VMUL, VNMUL, VABS, VNEG, VCMP(E), VCVT, VMRS, VMSR,
  VMOV (2 for a VMOV of two core registers);
* VDIV.F32 and VSQRT.F32: 14; SDIV/UDIV: 12 (the TRM's worst case, 2–12);
* the chained multiply-accumulates VMLA, VMLS, VNMLA, VNMLS (what LLVM emits): `mac_chained`,
  3; the fused ones VFMA, VFMS, VFNMA, VFNMS (what GCC emits): `mac_fused`, 3 (the TRM) or 1
  (the assumption that they forward their accumulator, least favourable to our side);
* a single load or store (LDR*, STR*, VLDR, VSTR): 2, and 1 when it directly follows another
  single load or store whose loaded register is not its address register (the TRM's
  pipelining of neighbouring loads and stores); LDRD/STRD 3; LDM, STM, PUSH, POP, VLDM, VSTM,
  VPUSH, VPOP: 1 + N, N the 32-bit words moved (a D register is two);
* a branch: 1 when not taken, 1 + P when taken (B, BL, BX, CBZ/CBNZ), TBB/TBH 2 + P, and
  + P for any other instruction that writes the PC (POP {…, pc}, LDR pc); P, the pipeline
  refill, is 1 to 3 in the TRM: `refill`, 2 by default.

Not modelled (the estimate is a weighted count, not a pipeline simulation): a conditional
instruction skipped in an IT block is charged as executed; a literal-pool load is not charged
the fetch contention the TRM allows for; IT is not folded; the FPU is not stalled by a
dependence (VDIV's 14 cycles are charged in full, never overlapped); flash wait states and
caches are none (zero-wait-state memory).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from functools import lru_cache

COND = {"eq", "ne", "cs", "hs", "cc", "lo", "mi", "pl", "vs", "vc", "hi", "ls", "ge", "lt", "gt", "le", "al"}

# Op classes of the breakdown (where the cycles go).
DIV = "div/sqrt"
MAC = "fp mac"
FP = "fp arith/move"
FPLS = "fp load/store"
INTLS = "int load/store"
MULTI = "push/pop/ldm/stm"
BRANCH = "branch"
ALU = "int alu"
CLASSES = (DIV, MAC, FP, FPLS, INTLS, MULTI, BRANCH, ALU)


@dataclass(frozen=True)
class Model:
    """The free choices of the cycle table (module docstring)."""

    mac_chained: int = 3
    mac_fused: int = 3
    refill: int = 2
    div: int = 14
    idiv: int = 12
    pipeline_loads: bool = True


@dataclass(frozen=True)
class Insn:
    """One instruction of the image: address, size in bytes, mnemonic, operands."""

    addr: int
    size: int
    mnem: str
    ops: str


def _strip_cond(m: str, known) -> str | None:
    """The mnemonic without a condition suffix, if that is in `known`."""
    if m in known:
        return m
    if len(m) > 2 and m[-2:] in COND and m[:-2] in known:
        return m[:-2]
    return None


FP_DIV = {"vdiv", "vsqrt"}
FP_CHAINED = {"vmla", "vmls", "vnmla", "vnmls"}
FP_FUSED = {"vfma", "vfms", "vfnma", "vfnms"}
FP_LS = {"vldr", "vstr"}
FP_MULTI = {"vldmia", "vldmdb", "vstmia", "vstmdb", "vldm", "vstm", "vpush", "vpop"}
LOADS = {"ldr", "ldrb", "ldrh", "ldrsb", "ldrsh", "ldrex", "ldrt", "ldrbt", "ldrht"}
STORES = {"str", "strb", "strh", "strex", "strt", "strbt", "strht"}
INT_MULTI = {"ldm", "ldmia", "ldmdb", "ldmfd", "stm", "stmia", "stmdb", "stmea", "push", "pop"}
IDIV = {"sdiv", "udiv"}


def reglist_words(ops: str) -> int:
    """32-bit words moved by a register list `{r4, r5, lr}`, `{d8, d9}`, `{s16-s19}`."""
    m = re.search(r"\{([^}]*)\}", ops)
    if not m:
        return 0
    n = 0
    for item in m.group(1).split(","):
        item = item.strip()
        if not item:
            continue
        width = 2 if item.startswith("d") else 1
        r = re.fullmatch(r"([a-z]+)(\d+)-[a-z]+(\d+)", item)
        n += width * (int(r.group(3)) - int(r.group(2)) + 1) if r else width
    return n


def _writes_pc(ops: str) -> bool:
    first = ops.split(",")[0].strip()
    return first == "pc"


@lru_cache(maxsize=None)
def _base_reg(ops: str) -> str | None:
    m = re.search(r"\[\s*(\w+)", ops)
    return m.group(1) if m else None


@lru_cache(maxsize=None)
def _dest_reg(ops: str) -> str:
    return ops.split(",")[0].strip()


@lru_cache(maxsize=None)
def classify(insn: Insn, model: Model = Model()) -> tuple[str, str, int]:
    """(kind, op class, cycles before the dynamic adjustments) of one instruction.

    kind: "ls" (a single load or store, may pipeline), "load" (single load, for the dependence
    test), "branch" (costs refill when taken), "pcw" (writes the PC when it executes: +refill
    when control leaves the fall-through), or "" (fixed cost)."""
    m = insn.mnem.lower().split(".")[0]
    ops = insn.ops.lower()
    if m.startswith("v"):
        if _strip_cond(m, FP_DIV):
            return "", DIV, model.div
        if _strip_cond(m, FP_CHAINED):
            return "", MAC, model.mac_chained
        if _strip_cond(m, FP_FUSED):
            return "", MAC, model.mac_fused
        if _strip_cond(m, FP_LS):
            return ("load" if m.startswith("vldr") else "ls"), FPLS, 2
        if _strip_cond(m, FP_MULTI):
            return "", FPLS, 1 + reglist_words(ops)
        if _strip_cond(m, {"vmov"}):
            cores = len(re.findall(r"\b(r\d+|lr|ip|sl|fp|sb)\b", ops))
            return "", FP, 2 if cores >= 2 else 1
        return "", FP, 1
    if m in ("b", "bl", "blx", "bx", "cbz", "cbnz") or (len(m) == 3 and m[0] == "b" and m[1:] in COND) or (
        len(m) == 4 and m[:2] == "bx" and m[2:] in COND
    ):
        if m in ("bl", "blx"):
            return "", BRANCH, 1 + model.refill  # always taken
        return "branch", BRANCH, 1
    if _strip_cond(m, {"tbb", "tbh"}):
        return "", BRANCH, 2 + model.refill
    b = _strip_cond(m, LOADS) or _strip_cond(m, STORES)
    if b:
        kind = "load" if b in LOADS else "ls"
        if _writes_pc(ops):
            return "pcw", INTLS, 2
        return kind, INTLS, 2
    if _strip_cond(m, {"ldrd", "strd"}):
        return "", INTLS, 3
    b = _strip_cond(m, INT_MULTI)
    if b:
        pc = "pc" in re.findall(r"\w+", ops.split("{")[-1])
        return ("pcw" if pc else ""), MULTI, 1 + reglist_words(ops)
    if _strip_cond(m, IDIV):
        return "", DIV, model.idiv
    if _writes_pc(ops):
        return "pcw", BRANCH, 1
    return "", ALU, 1


def weigh(trace: list[tuple[Insn, int]], model: Model = Model()) -> tuple[int, dict[str, int], list[int]]:
    """Cycles of an executed trace: [(instruction, address executed next)] in order.

    Returns (total, cycles per op class, cycles of each instruction)."""
    per_class = {c: 0 for c in CLASSES}
    each = []
    prev_kind, prev_dest = "", None
    for insn, nxt in trace:
        kind, cls, c = classify(insn, model)
        taken = nxt != insn.addr + insn.size
        if kind == "branch" and taken:
            c += model.refill
        elif kind == "pcw" and taken:
            c += model.refill
        elif kind in ("ls", "load") and model.pipeline_loads and prev_kind in ("ls", "load"):
            if not (prev_kind == "load" and prev_dest == _base_reg(insn.ops.lower())):
                c -= 1
        per_class[cls] += c
        each.append(c)
        prev_kind = kind
        prev_dest = _dest_reg(insn.ops.lower()) if kind == "load" else None
    return sum(each), per_class, each


_OBJDUMP = re.compile(r"^\s*([0-9a-f]+):\s+((?:[0-9a-f]{2} )+)\s*(\S+)\s*(.*)$")


def parse_objdump(text: str) -> dict[int, Insn]:
    """The instructions of `llvm-objdump -d --mcpu=cortex-m4` output, by address."""
    out = {}
    for line in text.splitlines():
        m = _OBJDUMP.match(line.replace("\t", " "))
        if not m:
            continue
        addr = int(m.group(1), 16)
        size = len(m.group(2).split())
        mnem = m.group(3)
        ops = m.group(4).split("@")[0].strip()
        if mnem.startswith("."):  # literal pool data
            continue
        out[addr] = Insn(addr, size, mnem, ops)
    return out


_EXEC = re.compile(r"^Trace \d+: \S+ \[[0-9a-f]+/([0-9a-f]+)/")


def parse_exec_line(line: str) -> int | None:
    """The guest PC of a `qemu -d exec` line (`Trace 0: 0x… [cs_base/pc/flags/cflags] sym`)."""
    m = _EXEC.match(line)
    return int(m.group(1), 16) if m else None
