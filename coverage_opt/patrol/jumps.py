"""Jump and return paths of the walk: searches over the graph from a dead end.

When the greedy spiral (:mod:`~coverage_opt.patrol.walk`) reaches a dead end with centres still
unvisited, :func:`jump` finds the path to the nearest unvisited centre through visited ones
(arriving forward whenever any such path exists, in reverse only out of a straight corridor
behind a leaf); for a closed patrol, :func:`return_to_start` finds the path back to the start,
arriving with a heading compatible with the first leg. No leg turns by more than
:data:`~coverage_opt.patrol.common.MAX_TURN`. Both use a node-level search
(:func:`_node_search`: a vectorised breadth-first sweep bounding a scipy Dijkstra) and, where
it cannot serve, an exact Dijkstra over (directed leg, gear) states (:func:`_state_search`).
A path is given as :data:`Legs`.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Callable

import numpy as np
from scipy import sparse

from coverage_opt.patrol.common import MAX_TURN, wrap, wrap_arr
from coverage_opt.patrol.graph import Graph
from coverage_opt.types import FloatArray, IntArray

__all__ = ["Legs", "jump", "return_to_start"]

Legs = list[tuple[int, int]]
"""A path as ``[(node, gear), ...]`` after its first node."""


def _turns_ok(phi: float | None, headings: list[float]) -> bool:
    """Whether no turn between consecutive heading directions exceeds :data:`MAX_TURN`."""
    prev = phi
    for h in headings:
        if prev is not None and abs(wrap(h - prev)) > MAX_TURN:
            return False
        prev = h
    return True


def _leg_headings(pts: FloatArray, u: int, legs: Legs) -> list[float]:
    out = []
    prev = u
    for w, g in legs:
        d = pts[w] - pts[prev]
        a = math.atan2(d[1], d[0])
        out.append(a if g == 1 else wrap(a + math.pi))
        prev = w
    return out


def _node_search(
    graph: Graph,
    pts: FloatArray,
    u: int,
    phi: float | None,
    through: np.ndarray,
    target: np.ndarray,
    bd: FloatArray,
    banned: IntArray | None = None,
) -> tuple[Legs, float] | None:
    """Shortest forward path from ``u`` to the nearest ``target`` node, through ``through`` nodes.

    A node-level search (a shortest path is simple, so on the lattice it never turns back on
    itself); only the first leg is restricted, to turns of at most :data:`MAX_TURN` from ``phi``,
    and the directed edges ``banned`` (encoded ``src * N + dst``) are not used.
    A breadth-first sweep (vectorised) finds a first target and bounds the search ball; scipy's
    Dijkstra then finds the shortest path inside it. Ties: smaller boundary distance, then index.
    Returns ``(legs, length)`` or ``None``.
    """
    seen, parent, loc = graph.scratch_seen, graph.scratch_parent, graph.scratch_loc
    reached = [np.array([u])]
    try:
        return _node_search_in(
            graph, pts, u, phi, through, target, bd, banned, seen, parent, loc, reached
        )
    finally:  # leave the scratch arrays as found: False / -1 everywhere
        ball = np.concatenate(reached)
        seen[ball] = False
        parent[ball] = -1
        loc[ball] = -1


def _node_search_in(
    graph: Graph,
    pts: FloatArray,
    u: int,
    phi: float | None,
    through: np.ndarray,
    target: np.ndarray,
    bd: FloatArray,
    banned: IntArray | None,
    seen: np.ndarray,
    parent: IntArray,
    loc: IntArray,
    reached: list[IntArray],
) -> tuple[Legs, float] | None:
    """The body of :func:`_node_search` on its scratch arrays (``reached`` lists the touched
    nodes, for the caller to reset)."""
    from scipy.sparse.csgraph import dijkstra

    n = graph.n
    seen[u] = True
    src, eid = graph.gather(np.array([u]))
    if phi is not None:
        ok = np.abs(wrap_arr(graph.angle[eid] - phi)) <= MAX_TURN
        src, eid = src[ok], eid[ok]
    first_edges = eid
    horizon = -1
    level = 0
    while src.size:
        level += 1
        dst = graph.indices[eid]
        if banned is not None:
            keep = ~np.isin(src * n + dst, banned)
            src, dst = src[keep], dst[keep]
        new = ~seen[dst]
        src, dst = src[new], dst[new]
        dst, first = np.unique(dst, return_index=True)
        parent[dst] = src[first]
        seen[dst] = True
        reached.append(dst)
        if horizon < 0:
            hits = dst[target[dst]]
            if hits.size:
                node, bound = int(hits[0]), 0.0
                while node != u:
                    p = int(parent[node])
                    bound += math.hypot(*(pts[node] - pts[p]))
                    node = p
                horizon = int(math.floor(bound / graph.min_length * (1 + 1e-9) + 1e-9))
        if horizon >= 0 and level >= horizon:
            break
        frontier = dst[through[dst] & ~target[dst]]
        src, eid = graph.gather(frontier)
    if horizon < 0:
        return None
    ball = np.concatenate(reached)
    loc[ball] = np.arange(ball.size)
    inner = ball[(through[ball] & ~target[ball]) & (ball != u)]
    src, eid = graph.gather(inner)
    src = np.concatenate([np.full(first_edges.size, u, dtype=np.int64), src])
    eid = np.concatenate([first_edges, eid])
    dst = graph.indices[eid]
    keep = loc[dst] >= 0
    if banned is not None:
        keep &= ~np.isin(src * n + dst, banned)
    src, dst, w = src[keep], dst[keep], graph.length[eid[keep]]
    sub = sparse.csr_matrix((w, (loc[src], loc[dst])), shape=(ball.size, ball.size))
    dist, pred = dijkstra(sub, directed=True, indices=int(loc[u]), return_predecessors=True)
    cand = np.flatnonzero(target[ball] & np.isfinite(dist))
    if cand.size == 0:  # pragma: no cover - the sweep found one
        return None
    dmin = dist[cand].min()
    cand = cand[dist[cand] <= dmin * (1 + 1e-9) + 1e-12]
    best = cand[np.lexsort((ball[cand], bd[ball[cand]]))[0]]
    legs: Legs = []
    node = int(best)
    while node != loc[u]:
        legs.append((int(ball[node]), 1))
        node = int(pred[node])
    legs.reverse()
    return legs, float(dist[best])


def _state_search(
    graph: Graph,
    u: int,
    phi: float | None,
    through: np.ndarray,
    is_target: Callable[[int, float, int], bool],
    bd: FloatArray,
) -> Legs | None:
    """Exact fallback: Dijkstra over (directed leg, gear) states, never turning by pi.

    Cost: first the number of reverse legs, then the length. Slow (pure Python), used only when
    the node-level search cannot serve (leaves inside corridors, collinear off-lattice centres).
    """
    counter = 0
    start_key = (-1, u, 0)
    heap: list[tuple[int, float, float, int, int, float, tuple[int, int, int]]] = [
        (0, 0.0, 0.0, counter, u, math.nan if phi is None else phi, start_key)
    ]
    best: dict[tuple[int, int, int], tuple[int, float]] = {start_key: (0, 0.0)}
    parent: dict[tuple[int, int, int], tuple[int, int, int]] = {}
    settled: set[tuple[int, int, int]] = set()
    ptr, idx, ang, lng = graph.ptr_l, graph.idx_l, graph.ang_l, graph.len_l
    while heap:
        rev, length, _, _, x, ph, key = heapq.heappop(heap)
        if key in settled:
            continue
        settled.add(key)
        if key[0] != -1:
            if is_target(x, ph, key[2]):
                legs: Legs = []
                k = key
                while k[0] != -1:
                    legs.append((k[1], k[2]))
                    k = parent[k]
                legs.reverse()
                return legs
            if not through[x]:
                continue
        for e in range(ptr[x], ptr[x + 1]):
            w = idx[e]
            for gear in (1, -1):
                h = ang[e] if gear == 1 else wrap(ang[e] + math.pi)
                if ph == ph and abs(wrap(h - ph)) > MAX_TURN:  # ph == ph: not nan
                    continue
                k2 = (x, w, gear)
                if k2 in settled:
                    continue
                cost = (rev + (gear == -1), length + lng[e])
                old = best.get(k2)
                if old is not None and old <= cost:
                    continue
                best[k2] = cost
                parent[k2] = key
                counter += 1
                heapq.heappush(heap, (cost[0], cost[1], float(bd[w]), counter, w, h, k2))
    return None


def jump(
    graph: Graph,
    pts: FloatArray,
    u: int,
    phi: float | None,
    visited: np.ndarray,
    bd: FloatArray,
) -> Legs | None:
    """Path from the dead end ``u`` to the nearest unvisited centre through visited ones.

    Arrives driving forward when any such path exists (fewest reverse legs, then shortest);
    otherwise, as a last resort, the arrival may be a reverse leg (backing out of a straight
    corridor that ends in a leaf, where turning round would need a turn of pi).
    """
    through = visited
    target = ~visited
    found = _node_search(graph, pts, u, phi, through, target, bd)
    legs = found[0] if found is not None else None
    if legs is None and phi is not None:
        # Probably a leaf: back out of it in reverse, then search forward again.
        best: tuple[float, Legs] | None = None
        for e in range(graph.ptr_l[u], graph.ptr_l[u + 1]):
            p = graph.idx_l[e]
            h = wrap(graph.ang_l[e] + math.pi)
            if not visited[p] or abs(wrap(h - phi)) > MAX_TURN:
                continue
            rest = _node_search(graph, pts, p, h, through, target, bd)
            if rest is not None and (best is None or graph.len_l[e] + rest[1] < best[0]):
                best = (graph.len_l[e] + rest[1], [(p, -1), *rest[0]])
        legs = best[1] if best is not None else None
    if legs is not None and _turns_ok(phi, _leg_headings(pts, u, legs)):
        return legs
    legs = _state_search(
        graph, u, phi, through, lambda x, _h, g: bool(target[x]) and g == 1, bd
    )
    if legs is None and phi is not None:
        # Last resort: a straight corridor behind a leaf (e.g. collinear bridges on a thin
        # region) cannot be left forward; back out along it and reach the target in reverse.
        legs = _state_search(graph, u, phi, through, lambda x, _h, _g: bool(target[x]), bd)
    return legs


def _arrivals_against(graph: Graph, node: int, heading: float) -> IntArray:
    """Directed edges into ``node`` whose direction turns by more than MAX_TURN into ``heading``."""
    lo, hi = graph.ptr_l[node], graph.ptr_l[node + 1]
    src = graph.indices[lo:hi]
    into = wrap_arr(graph.angle[lo:hi] + np.pi)  # direction of src -> node
    bad = np.abs(wrap_arr(heading - into)) > MAX_TURN
    return src[bad] * graph.n + node


def return_to_start(
    graph: Graph,
    pts: FloatArray,
    u: int,
    phi: float,
    start: int,
    phi_first: float,
    bd: FloatArray,
    visited: np.ndarray,
) -> Legs | None:
    """Path back to ``start`` through visited centres, arriving with a heading compatible with
    the first leg.

    Forward arrival if possible; otherwise (the start is a leaf) back into the start from a
    neighbour, facing along the first leg.
    """
    n = graph.n
    through = visited
    target = np.zeros(n, dtype=bool)
    target[start] = True
    found = _node_search(
        graph, pts, u, phi, through, target, bd, _arrivals_against(graph, start, phi_first)
    )
    if found is not None and _turns_ok(phi, [*_leg_headings(pts, u, found[0]), phi_first]):
        return found[0]
    best: tuple[float, Legs] | None = None
    for e in range(graph.ptr_l[start], graph.ptr_l[start + 1]):
        p, a = graph.idx_l[e], graph.ang_l[e]  # reverse leg p -> start keeps heading a
        if not visited[p] or abs(wrap(phi_first - a)) > MAX_TURN:
            continue
        if p == u:
            legs: Legs = [(start, -1)]
            if _turns_ok(phi, [*_leg_headings(pts, u, legs), phi_first]):
                best = (graph.len_l[e], legs)
            continue
        tgt = np.zeros(n, dtype=bool)
        tgt[p] = True
        got = _node_search(graph, pts, u, phi, through, tgt, bd, _arrivals_against(graph, p, a))
        if got is None:
            continue
        legs = [*got[0], (start, -1)]
        total = got[1] + graph.len_l[e]
        if _turns_ok(phi, [*_leg_headings(pts, u, legs), phi_first]) and (
            best is None or total < best[0]
        ):
            best = (total, legs)
    if best is not None:
        return best[1]

    def at_start(x: int, h: float, _g: int) -> bool:
        return x == start and abs(wrap(phi_first - h)) <= MAX_TURN

    return _state_search(graph, u, phi, through, at_start, bd)
