"""The sweep report: a Markdown + self-contained HTML document with the run table, the
paper-style figures of WC2 and RGK side by side, and the convergence of the decay-rate error
with H/dx.

* `collect`      the manifest and one `Row` per run, with its cached summary
* `format`       how values are spelled (kernels, Re, figures, percentages, durations)
* `table`        the run table's columns and cells, the fit's description, the legend
* `figures`      the side-by-side figures and the convergence plot
* `convergence`  the convergence series and their fitted order
* `document`     the document model, `build_report`, rendered by templates/report.{md,html}.j2

Reads only run directories and the sweep's output directory (sphcli.rundir); never the solver
nor the sweep. Each run's figures come from its summary (sphcli.analysis.summary), cached in
RUN_DIR/summary.json, which the sweep's workers fill right after a run finishes.
"""
