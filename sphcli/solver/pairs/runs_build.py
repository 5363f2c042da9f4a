"""The runs of consecutive particle indices that the fast traversal takes
(sphcli.solver.pairs.runs; docs/method.md §5.5): for each group of GROUP consecutive fluid
particles, the fluid partners of its half Verlet list merged into runs [ja, jb), built in one
pass into per-chunk segments sized from the last build (count + fill at the first build or on
overflow)."""
import math

import numba as nb
import numpy as np

from ..neighbours import close_segment_gaps

GROUP = 4

_ONE = np.uint64(1)


@nb.njit(cache=True, inline="always")
def group_span(g, n):
    """Group g's first particle and its size (GROUP, or fewer for the last group of n)."""
    i0 = g * GROUP
    return i0, min(GROUP, n - i0)


@nb.njit(cache=True, inline="always")
def _bit_position(b):
    """The position of the single set bit of the uint64 b (exact: a power of two is a float)."""
    return int(math.log2(float(b)))


@nb.njit(cache=True, inline="always")
def _merged_runs(g, n, nbr_start, nbr, bits, words, runs, pos, limit):
    """The fluid partners of group g's particles merged into runs [ja, jb) of consecutive
    indices, in ascending order, written to runs[pos:limit] (as many as fit); returns (number of runs,
    whether the group has ghost partners). The partners are set as bits of `bits` (one per
    fluid particle, all zero between calls), the words touched listed in `words` and sorted
    (a dozen), and the runs read off those words: no sort of the partners themselves."""
    nw = 0
    ghosts = False
    for i in range(g * GROUP, min(g * GROUP + GROUP, n)):
        for k in range(nbr_start[i], nbr_start[i + 1]):
            j = nbr[k]
            if j >= n:
                ghosts = True
                continue
            w = j >> 6
            if bits[w] == 0:
                words[nw] = w
                nw += 1
            bits[w] |= _ONE << np.uint64(j & 63)
    for t in range(1, nw):                     # insertion sort of the few words
        v = words[t]
        u = t - 1
        while u >= 0 and words[u] > v:
            words[u + 1] = words[u]
            u -= 1
        words[u + 1] = v
    count = 0
    end = -2                                   # one past the last run
    for t in range(nw):
        w = words[t]
        x = bits[w]
        bits[w] = np.uint64(0)
        base = w << 6
        while x != 0:
            low = x & (~x + _ONE)              # the lowest set bit: a run starts there
            y = x + low                        # the run cleared, the bit after it set
            after = y & (~y + _ONE)            # 0 if the run reaches the word's top bit
            ja = base + _bit_position(low)
            jb = base + (64 if after == 0 else _bit_position(after))
            if ja != end:                      # not the continuation from the word before
                count += 1
                if pos + count - 1 < limit:
                    runs[pos + count - 1, 0] = ja
            end = jb
            if pos + count - 1 < limit:
                runs[pos + count - 1, 1] = jb
            x = y & ~after
    return count, ghosts


@nb.njit(cache=True, parallel=True)
def count_runs(n, nbr_start, nbr, gbounds, bits, words, run_start, has_ghosts):
    """run_start[g + 1] = the number of runs of group g (the caller takes the prefix sums);
    has_ghosts[g] = 1 if any particle of group g has ghost partners. Chunk c (a range of
    groups, gbounds) works in bits[c] (zero) and words[c]."""
    for c in nb.prange(gbounds.size - 1):
        nowhere = np.empty((0, 2), np.int32)     # counted only: nothing written
        for g in range(gbounds[c], gbounds[c + 1]):
            count, ghosts = _merged_runs(g, n, nbr_start, nbr, bits[c], words[c], nowhere, 0, 0)
            run_start[g + 1] = count
            has_ghosts[g] = 1 if ghosts else 0


@nb.njit(cache=True, parallel=True)
def fill_runs(n, nbr_start, nbr, gbounds, bits, words, run_start, runs, reach):
    """runs[run_start[g]:run_start[g + 1]] = group g's runs; reach[c] = one past the largest
    particle index chunk c reaches (its own particles' end at least)."""
    for c in nb.prange(gbounds.size - 1):
        hi = min(gbounds[c + 1] * GROUP, n)
        for g in range(gbounds[c], gbounds[c + 1]):
            _merged_runs(g, n, nbr_start, nbr, bits[c], words[c], runs, run_start[g],
                         run_start[g + 1])
            if run_start[g + 1] > run_start[g]:
                hi = max(hi, runs[run_start[g + 1] - 1, 1])
        reach[c] = hi


@nb.njit(cache=True, parallel=True)
def fill_runs_in_segments(n, nbr_start, nbr, gbounds, bits, words, seg_start, run_start, runs,
                          has_ghosts, reach):
    """One-pass build when the run counts are roughly known (every rebuild after the first):
    chunk c writes its groups' runs one after the other into runs[seg_start[c]:seg_start[c+1]],
    then the segments are closed up into one CSR (what `count_runs` + `fill_runs` give).
    Returns False, leaving the caller to build in two passes, if a chunk did not fit."""
    chunks = gbounds.size - 1
    seg_end = np.empty(chunks, np.int64)
    for c in nb.prange(chunks):
        pos = seg_start[c]
        hi = min(gbounds[c + 1] * GROUP, n)
        for g in range(gbounds[c], gbounds[c + 1]):
            run_start[g] = pos
            count, ghosts = _merged_runs(g, n, nbr_start, nbr, bits[c], words[c], runs, pos,
                                         seg_start[c + 1])
            has_ghosts[g] = 1 if ghosts else 0
            pos += count
            if count > 0 and pos <= seg_start[c + 1]:
                hi = max(hi, runs[pos - 1, 1])
        seg_end[c] = pos
        reach[c] = hi
    for c in range(chunks):
        if seg_end[c] > seg_start[c + 1]:
            return False
    whole_runs = runs.view(np.int64).reshape(runs.shape[0])   # a run (ja, jb) as one entry
    run_start[gbounds[chunks]] = close_segment_gaps(whole_runs, run_start, gbounds, seg_start,
                                                    seg_end)
    return True
