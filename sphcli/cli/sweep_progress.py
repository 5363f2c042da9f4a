"""The progress of a sweep on the terminal (rich): `RichReporter`, the reporter `run_sweep` calls."""
from __future__ import annotations

from rich.markup import escape

from ..report.format import format_seconds
from ._common import stdout_console


class RichReporter:
    """Progress over the whole sweep (weighted by each run's estimated cost): runs done, running,
    failed, elapsed and ETA; one line per run that ends or is retried."""

    def __init__(self, quiet: bool = False, console=None):
        self.quiet = quiet
        self.console = console or stdout_console()
        self.bar = None

    def begin(self, todo, entries, executor):
        from rich.progress import (BarColumn, Progress, TextColumn, TimeElapsedColumn,
                                   TimeRemainingColumn)

        self.total = len(entries)
        self.done = sum(1 for e in entries if e["status"] == "finished")
        self.failed = sum(1 for e in entries if e["status"] == "failed")
        self.weight = {r["name"]: max(r["seconds"], 1e-3) for r in todo}
        self.frac = {n: 0.0 for n in self.weight}
        self.running: set[str] = set()
        skipped = self.done
        self.console.print(f"{len(todo)} run(s) to do, {skipped} finished already"
                      + (f", {self.failed} cannot run" if self.failed else "")
                      + f"; {executor.describe()}", highlight=False)
        for e in entries:
            if e["status"] == "failed":
                self.console.print(f"[red]✗[/] {escape(e['name'])}: {escape(str(e['error']))}",
                              highlight=False, soft_wrap=True, emoji=False)
        if self.quiet or not todo:
            return
        self.bar = Progress(TextColumn("[bold]sweep"), BarColumn(),
                            TextColumn("{task.fields[done]}/{task.fields[nruns]} done"),
                            TextColumn("[cyan]{task.fields[running]} running"),
                            TextColumn("[red]{task.fields[failed]} failed"),
                            TimeElapsedColumn(), TextColumn("ETA"), TimeRemainingColumn(),
                            console=self.console, transient=False)
        self.task = self.bar.add_task("sweep", total=sum(self.weight.values()), done=self.done,
                                      nruns=self.total, running=0, failed=self.failed)
        self.bar.start()

    def _refresh(self):
        if self.bar is None:
            return
        done = sum(self.weight[n] * min(max(f, 0.0), 1.0) for n, f in self.frac.items())
        self.bar.update(self.task, completed=done, done=self.done, running=len(self.running),
                        failed=self.failed)

    def _print(self, text: str):
        (self.bar.console if self.bar is not None else self.console).print(text, highlight=False,
                                                                      soft_wrap=True)

    def event(self, kind, name, data):
        if kind == "start":
            self.running.add(name)
        elif kind == "progress":
            self.frac[name] = float(data.get("fraction") or 0.0)
        elif kind == "retry":
            self.running.discard(name)
            self._print(f"[yellow]↻[/] {escape(name)}: {escape(str(data.get('reason')))}; retrying "
                        f"(attempt {data.get('attempt')})")
        elif kind == "cluster":   # the batch jobs (sphcli.sweep.cluster): replaced, given back
            self._print(f"[yellow]•[/] {escape(str(data.get('message')))}")
        elif kind == "done":
            self.running.discard(name)
            st = data.get("status")
            if name in self.frac:
                self.frac[name] = 1.0
            if st == "finished":
                self.done += 1
                wall = data.get("wall_time")
                extra = " (already finished)" if data.get("skipped") else \
                    (f" in {format_seconds(wall)}" if wall is not None else "")
                self._print(f"[green]✓[/] {escape(name)} finished{extra}")
            elif st in ("failed", "unstable", "lost"):
                self.failed += 1
                self._print(f"[red]✗[/] {escape(name)} {st}: {escape(str(data.get('error')))}")
            else:
                self._print(f"[yellow]•[/] {escape(name)} {st}: {escape(str(data.get('error') or ''))}")
        self._refresh()

    def end(self, result):
        if self.bar is not None:
            self._refresh()
            self.bar.stop()
