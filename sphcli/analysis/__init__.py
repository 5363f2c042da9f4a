"""Post-processing of run files: energy decay and budget, vorticity, radial particle density,
kernel properties and figures (docs/method.md §4, §7, §8, §9).

Everything here reads only a run directory (`sphcli.rundir.runfile.open_run`) and never the solver's
memory. Modules:

* `energy`     decay-rate fits (§9.3, both methods) and the energy budget (§9.2)
* `vorticity`  first-order corrected velocity gradients and vorticity (§7)
* `rdf`        radial particle density function and clustering index (§8.1)
* `kernelprops` kernel property table and Fourier spectra (§4)
* `plots`      matplotlib figures (Agg backend, imported lazily)
* `pairs`, `geometry`  neighbour pairs (cKDTree) and free-surface depth helpers
"""


class AnalysisError(Exception):
    """An analysis that cannot be done as asked; the message is one line."""
