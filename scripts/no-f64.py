"""Which soft-double routines a function can reach, from a thumb ELF's disassembly.

    python3 scripts/no-f64.py ELF SYMBOL [--expect-f64]

Builds the static call graph of ELF (arm-none-eabi-objdump -d): an edge for every `bl`, `b`,
`b.w` and conditional branch from one function to another symbol. Walks it from SYMBOL and
lists every reachable function that is a soft-double routine (`__aeabi_d*`, `__aeabi_[fil]2d`,
`__aeabi_d2*`, `__*df3`, `__*df2`, `__extendsfdf2`, `__truncdfsf2`, `__fix*df*`,
`__float*df`, and compiler-builtins' mangled names of the same), or an indirect call (`blx`
to a register), which this analysis cannot follow. Exit status 0 when none is reachable (with
--expect-f64: when some is, the negative control), 1 otherwise.
"""

import re
import subprocess
import sys

SOFT_DOUBLE = re.compile(
    r"^(__aeabi_d|__aeabi_[fil]2d|__aeabi_ul2d|__aeabi_d2|__.*df[23]$|__extendsfdf2|__truncdfsf2|__fix.*df|__float.*df|__unorddf2)"
    r"|(adddf3|subdf3|muldf3|divdf3|extendsfdf2|truncdfsf2)"
)
FUNC = re.compile(r"^([0-9a-f]+) <(.+)>:$")
CALL = re.compile(r"^\s*[0-9a-f]+:\s+(bl|blx|b|b\.w|b\.n|b[a-z]{2}(?:\.[wn])?)\s+([0-9a-f]+) <([^>+]+)(\+0x[0-9a-f]+)?>")
INDIRECT = re.compile(r"^\s*[0-9a-f]+:\s+blx\s+(r\d+|ip|lr)\b")


def graph(elf):
    dis = subprocess.run(
        ["arm-none-eabi-objdump", "-d", "--no-show-raw-insn", elf], capture_output=True, text=True, check=True
    ).stdout
    edges, indirect, cur = {}, set(), None
    for line in dis.splitlines():
        m = FUNC.match(line)
        if m:
            cur = m.group(2)
            edges.setdefault(cur, set())
            continue
        if cur is None:
            continue
        c = CALL.match(line)
        if c and c.group(3) != cur:
            edges[cur].add(c.group(3))
        elif INDIRECT.match(line):
            indirect.add(cur)
    return edges, indirect


def main():
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    expect = "--expect-f64" in sys.argv
    if len(args) != 2:
        sys.exit(__doc__)
    elf, root = args
    edges, indirect = graph(elf)
    if root not in edges:
        print(f"no-f64: {root} is not a function of {elf}")
        return 1
    seen, todo = set(), [root]
    while todo:
        f = todo.pop()
        if f in seen:
            continue
        seen.add(f)
        todo.extend(edges.get(f, ()))
    soft = sorted(f for f in seen if SOFT_DOUBLE.search(f))
    blind = sorted(f for f in seen if f in indirect)
    print(f"no-f64: {root}: {len(seen)} functions reachable; soft-double: {len(soft)}"
          + (f" ({', '.join(soft[:8])}{' …' if len(soft) > 8 else ''})" if soft else "")
          + (f"; indirect calls in: {', '.join(blind)}" if blind else ""))
    bad = bool(soft or blind)
    if expect:
        return 0 if soft else 1
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
