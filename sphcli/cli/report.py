"""`sphwave report`: the Markdown and HTML report of a sweep, and its table on the terminal."""
from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from ._common import STATUS_STYLE, fail, stdout_console


def report(
    sweep_dir: Path = typer.Argument(..., metavar="SWEEP_DIR", help="a sweep's output directory"),
    out: Optional[Path] = typer.Option(None, "--out", "-o", help="report directory "
                                       "(default: SWEEP_DIR/report)"),
    fit: str = typer.Option("ek_maxima", "--fit", help="decay fit for β: ek_maxima (docs/method.md "
                            "§9.3 method 1) or em_ripple (method 2)"),
    no_figures: bool = typer.Option(False, "--no-figures", help="table only"),
    refresh: bool = typer.Option(False, "--refresh", help="recompute every run's summary"),
):
    """Markdown and self-contained HTML report of a sweep: run table, WC2 and RGK figures side by
    side, convergence of the decay-rate error with H/dx."""
    from rich import box
    from rich.table import Table

    from ..report.collect import ReportError
    from ..report.document import build_report
    from ..report.table import TABLE_COLUMNS, table_rows

    console = stdout_console()
    if out is not None and out.exists() and not out.is_dir():
        fail(f"--out {out}: exists and is not a directory")
    try:
        with console.status("analysing runs") as status:
            rep = build_report(sweep_dir, out, fit=fit, figures=not no_figures,
                               progress=lambda what: status.update(f"analysing {what}"),
                               refresh=refresh)
    except ReportError as exc:
        fail(str(exc))
    except OSError as exc:
        fail(f"cannot write the report ({exc.strerror or exc})")
    tab = Table(title=f"sweep report (β from the {fit} fit)", title_style="bold",
                box=box.SIMPLE_HEAD)
    short = {"viscous W_ν/E_m(0)": "W_ν", "numerical/E_m(0)": "numerical",
             "vorticity noise N_ω": "N_ω", "particles": "N"}
    keep = [i for i, c in enumerate(TABLE_COLUMNS) if c not in ("kernel", "Re", "H/dx", "dx/h")]
    for i in keep:
        col = TABLE_COLUMNS[i]
        tab.add_column(short.get(col, col), justify="left" if i < 2 else "right", no_wrap=i == 0)
    for r, row in zip(rep.rows, table_rows(rep.rows, fit)):
        row[1] = f"[{STATUS_STYLE.get(r.status, '')}]{row[1]}[/]"
        tab.add_row(*[row[i] for i in keep])
    console.print(tab)
    for s in rep.convergence:
        if s["order"] is not None:
            console.print(f"convergence {s['kernel']} Re {s['Re']:g} dx/h {s['dx_h']:.3g}: "
                          f"|β/β_exact - 1| ~ (H/dx)^-{s['order']:.2f} over H/dx {s['H_dx']}",
                          highlight=False)
    console.print(f"markdown: {rep.markdown}", highlight=False, soft_wrap=True)
    console.print(f"html: {rep.html} ({len(rep.figures)} figures embedded)", highlight=False,
                  soft_wrap=True)


def register(app: typer.Typer) -> None:
    """Add `report` to the sphwave app."""
    app.command("report")(report)
