"""The cycle weighting of bench/m4/cycles.py on a fixed program whose cycles are counted by hand
(scripts/test.sh runs this; it never runs the benchmark). python -m pytest bench/m4/test_cycles.py"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import cycles  # noqa: E402

# llvm-objdump -d --mcpu=cortex-m4 lines of a made-up function, with the cycles of each by the
# TRM's table (cycles.py's docstring), P = 2, and the reason.
PROGRAM = """
     100: 90 ed 00 0a  	vldr	s0, [r0]
     104: d0 ed 01 0a  	vldr	s1, [r0, #4]
     108: 80 ee 20 1a  	vdiv.f32	s2, s0, s1
     10c: 00 ee 20 1a  	vmla.f32	s2, s0, s1
     110: a0 ee 20 1a  	vfma.f32	s2, s0, s1
     114: 01 68        	ldr	r1, [r0]
     116: 0a 68        	ldr	r2, [r1]
     118: 00 29        	cmp	r1, #0
     11a: 01 d1        	bne	0x120 <f+0x20>
     11c: 00 bf        	nop
     11e: 00 bf        	nop
     120: 30 b5        	push	{r4, r5, lr}
     122: 2d ed 04 8b  	vpush	{d8, d9}
     126: 03 d0        	beq	0x130 <f+0x30>
     128: 02 60        	str	r2, [r0]
     12a: 41 60        	str	r1, [r0, #4]
     12c: 30 bd        	pop	{r4, r5, pc}
     12e: 00 bf        	.short	0xbf00
"""
EXECUTED = [0x100, 0x104, 0x108, 0x10C, 0x110, 0x114, 0x116, 0x118, 0x11A, 0x120, 0x122, 0x126, 0x128, 0x12A, 0x12C]
RETURN_TO = 0x200
BY_HAND = [
    2,  # vldr: a load
    1,  # vldr: follows a load that did not load its address register (s0 vs r0): pipelined
    14,  # vdiv
    3,  # vmla (chained)
    3,  # vfma (fused), 3 by the TRM
    2,  # ldr: the previous is not a load/store
    2,  # ldr r2, [r1]: its address is the previous load's result, no pipelining
    1,  # cmp
    3,  # bne taken (to 0x120): 1 + P
    4,  # push of 3 words: 1 + 3
    5,  # vpush of two D registers, 4 words: 1 + 4
    1,  # beq not taken
    2,  # str
    1,  # str after a store: pipelined
    6,  # pop {r4, r5, pc}: 1 + 3, + P for the PC
]


def trace():
    prog = cycles.parse_objdump(PROGRAM)
    nxt = EXECUTED[1:] + [RETURN_TO]
    return [(prog[a], n) for a, n in zip(EXECUTED, nxt)]


def test_objdump_parse():
    prog = cycles.parse_objdump(PROGRAM)
    assert prog[0x100] == cycles.Insn(0x100, 4, "vldr", "s0, [r0]")
    assert prog[0x11A] == cycles.Insn(0x11A, 2, "bne", "0x120 <f+0x20>")
    assert 0x12E not in prog  # data, not an instruction


def test_exec_line_parse():
    assert cycles.parse_exec_line("Trace 0: 0x7f6f1c000100 [00000000/0000012c/00000000/ff200000] f") == 0x12C
    assert cycles.parse_exec_line("IN: f") is None


def test_hand_counted_program():
    total, per_class, each = cycles.weigh(trace())
    assert each == BY_HAND
    assert total == 50
    assert per_class == {
        cycles.DIV: 14,
        cycles.MAC: 6,
        cycles.FPLS: 2 + 1 + 5,
        cycles.INTLS: 2 + 2 + 2 + 1,
        cycles.ALU: 1,
        cycles.BRANCH: 3 + 1,
        cycles.MULTI: 4 + 6,
        cycles.FP: 0,
    }


def test_assumptions_move_the_right_instructions():
    # VFMA forwarding (1 cycle): only the fused MAC changes.
    assert cycles.weigh(trace(), cycles.Model(mac_fused=1))[0] == 48
    # P = 1: the taken bne and the pop to pc, one cycle each.
    assert cycles.weigh(trace(), cycles.Model(refill=1))[0] == 48
    # No load/store pipelining: the second vldr and the second str cost 2.
    assert cycles.weigh(trace(), cycles.Model(pipeline_loads=False))[0] == 52
