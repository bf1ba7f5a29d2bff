"""The compiler's call graph (gcc -fcallgraph-info .ci files) and its cycles: a cycle is
recursion, which the firmware's code rules forbid. Shared by the portable code's rules
(tests/firmware) and the STM32 port's (tests/stm32)."""
from __future__ import annotations

import re
from collections import defaultdict
from collections.abc import Iterable

_EDGE = re.compile(r'edge: \{ sourcename: "([^"]+)" targetname: "([^"]+)"')


def call_edges(ci_texts: Iterable[str]) -> dict[str, set[str]]:
    """caller -> callees; static functions are named file:function, extern ones by name."""
    edges: dict[str, set[str]] = defaultdict(set)
    for text in ci_texts:
        for src, dst in _EDGE.findall(text):
            edges[src].add(dst)
    return edges


def cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    """Every cycle met by an iterative DFS (grey = on the current path), each as a path."""
    colour: dict[str, int] = {}
    found = []
    for root in list(edges):
        if colour.get(root):
            continue
        stack = [(root, iter(sorted(edges[root])))]
        colour[root] = 1
        path = [root]
        while stack:
            node, it = stack[-1]
            nxt = next(it, None)
            if nxt is None:
                colour[node] = 2
                stack.pop()
                path.pop()
                continue
            if colour.get(nxt) == 1:
                found.append(path[path.index(nxt):] + [nxt])
            elif not colour.get(nxt):
                colour[nxt] = 1
                path.append(nxt)
                stack.append((nxt, iter(sorted(edges.get(nxt, ())))))
    return found
