#!/usr/bin/env bash
# Same-run throughput of two checkouts, alternating: OLD and NEW are directories holding a
# checkout of this repository (e.g. made with `git worktree add --detach DIR COMMIT`).
#   bash benchmarks/compare_commits.sh OLD NEW [rounds] [throughput.py options...]
# Prints each round's particle-evaluations/s of both and the median ratio NEW/OLD per set-up,
# then the time of one wave period at each side's default step (medians).
# Both sides run NEW's benchmarks/throughput.py (so its options, e.g. --cpu-time, apply to both)
# on their own sphcli (PYTHONPATH).
set -euo pipefail
old=$(cd "$1" && pwd); new=$(cd "$2" && pwd); rounds=${3:-5}; shift 3 || shift $#
opts=("$@"); [ ${#opts[@]} -eq 0 ] && opts=(--H-dx 50 100 --dx-h 0.5 --threads 2 --repeats 3)
py=${PYTHON:-python3}
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
for r in $(seq "$rounds"); do
  for side in old new; do
    dir=$old; [ "$side" = new ] && dir=$new
    (cd "$dir" && PYTHONPATH="$dir" "$py" "$new/benchmarks/throughput.py" "${opts[@]}") > "$tmp/$side.$r.md"
  done
done
"$py" - "$tmp" "$rounds" <<'PY'
import re, statistics, sys
from pathlib import Path
tmp, rounds = Path(sys.argv[1]), int(sys.argv[2])
def rates(path, name):
    """{set-up: value of column `name`} of one throughput.py table (set-up: the columns before
    'particles')."""
    out, cols = {}, None
    for line in path.read_text().splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if cells and cells[0] == "H/dx":
            cols = cells
        elif cols and len(cells) == len(cols) and re.fullmatch(r"\d+", cells[0] or ""):
            key = tuple(cells[:cols.index("particles")])
            out[key] = float(cells[cols.index(name)].replace(" ", ""))
    return out
def table(name, header, ratio, fmt):
    runs = [(rates(tmp / f"old.{r}.md", name), rates(tmp / f"new.{r}.md", name))
            for r in range(1, rounds + 1)]
    print(header)
    print("|" + "---|" * (header.count("|") - 1))
    for key in runs[0][0]:
        o = [a[key] for a, _ in runs]; n = [b[key] for _, b in runs]
        ratios = [ratio(a, b) for a, b in zip(o, n)]
        print(f"| {' | '.join(key)} | {statistics.median(o):{fmt}} | {statistics.median(n):{fmt}} | "
              f"{', '.join(f'{x:.3f}' for x in ratios)} | {statistics.median(ratios):.3f} |")
setup = "| H/dx | dx/h | integrator @ CFL | threads |"
table("particle-evaluations/s", setup + " old evaluations/s (median) | new (median) | new/old "
      "per round | median ratio |", lambda a, b: b / a, ".3g")
print()
table("one period (s)", setup + " one period (s), old | new | old/new per round "
      "| median speed-up |", lambda a, b: a / b, ".4g")
PY
